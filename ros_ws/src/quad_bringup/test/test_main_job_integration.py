"""
The README's main job exactly as written: ``./scripts/fly.sh`` from the repository root.

Default arguments (20 s, real time, lock-step, the relative run folder
``runs/formation-<time>``), in a ROS domain of its own; every artefact the README promises is
checked: the bag (one MCAP file and metadata.yaml), ``metrics.json``, each figure, and
``report.html`` with every figure inline (so it can be mailed). Slow by design (20 s of real
time): it is the one test of the command a newcomer runs first.
"""

import base64
import json
import os
import re
import shutil
import subprocess

import pytest

from quad_bringup.domains import DOMAIN_CHECK_ENV
from quad_bringup.graph import formation_snapshot_topics
from quad_bringup.procs import isolated_env
from quad_core.msgs import stamp_to_ns
from quad_recorder.bag import read_messages

pytestmark = pytest.mark.integration

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..', '..', '..'))
FIGURES = ['fig4_3_position_estimates.png', 'fig4_4_yaw_estimates.png',
           'fig4_5_position_tracking_errors.png', 'fig4_6_attitude_tracking_errors.png',
           'top_view.png', 'fault_timeline.png']


def _last_stamps(bag_dir):
    """Return topic -> the newest header stamp (s) of each stream the bag's reader joins."""
    last = {}
    for topic, _, msg in read_messages(bag_dir, formation_snapshot_topics(5)):
        last[topic] = max(last.get(topic, 0.0), stamp_to_ns(msg.header.stamp) * 1e-9)
    return last


def test_fly_sh_as_the_readme_runs_it_leaves_every_artefact(domain_id):
    """
    Run ``./scripts/fly.sh`` with no arguments, as the README's first command.

    Slow by design: 20 s of sim time at real time (the default), 19 processes, the report.
    """
    assert os.path.isfile(os.path.join(ROOT, 'scripts', 'fly.sh')), ROOT
    env = isolated_env(domain_id)
    env.pop(DOMAIN_CHECK_ENV)                   # as a user has the check (src/conftest.py)
    r = subprocess.run(['./scripts/fly.sh'], cwd=ROOT, env=env, capture_output=True,
                       text=True, timeout=400)
    found = re.findall(r'^run folder: (\S+)$', r.stdout, re.M)
    run_dir = os.path.join(ROOT, found[-1]) if found else None
    try:
        assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-3000:]
        assert found and not os.path.isabs(found[-1]) and found[-1].startswith('runs/formation-')
        assert 'PASS' in r.stdout
        assert sorted(os.listdir(os.path.join(run_dir, 'bag'))) == ['bag_0.mcap',
                                                                    'metadata.yaml']
        with open(os.path.join(run_dir, 'metrics.json')) as f:
            m = json.load(f)
        assert m['passed'] and m['faults'] == [] and m['completed']
        # (which stream ended early, if one did)
        assert m['graph']['t_end_s'] == pytest.approx(20.0), _last_stamps(
            os.path.join(run_dir, 'bag'))
        assert m['max_graph_vs_offline_position_m'] == 0.0
        # (the start: processes, discovery, the clock's start protocol, before the first tick)
        assert 0.0 < m['graph']['start_to_first_tick_s'] < 600.0
        assert sorted(m['figures']) == sorted(FIGURES)
        with open(os.path.join(run_dir, 'report.html')) as f:
            page = f.read()
        assert 'missing' not in page
        for name in FIGURES:
            with open(os.path.join(run_dir, name), 'rb') as f:
                data = f.read()
            assert len(data) > 10000, name
            # inline, byte for byte: the page stands alone
            assert ('<img alt="%s" src="data:image/png;base64,%s">'
                    % (name, base64.b64encode(data).decode('ascii'))) in page, name
        assert os.path.isfile(os.path.join(run_dir, 'formation.yaml'))
        assert os.path.isdir(os.path.join(run_dir, 'logs'))
    finally:
        if run_dir and os.path.isdir(run_dir):
            shutil.rmtree(run_dir)
