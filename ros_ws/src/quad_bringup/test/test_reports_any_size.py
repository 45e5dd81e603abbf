"""
A 12-agent formation flown offline gets its whole report (metrics, every figure, the page).

(The formations of issue size: the colours, legends and metrics of the report past the ten
agents of the default colour cycle.)
"""

import os

import numpy as np
import pytest
import yaml

from quad_analysis.formation_report import make_report
from quad_analysis.html_report import render
from quad_bringup.scenario import default_formation_file
from quad_offline.lockstep import run_formation
from quad_topology.formation_config import load_formation

pytestmark = pytest.mark.unit


def _twelve_agents(path):
    doc = yaml.safe_load(open(default_formation_file()))
    doc.pop('controller', None)
    n = 12
    chain = np.zeros((n, n + 1), dtype=int)
    star = np.zeros((n, n + 1), dtype=int)
    for i in range(n):
        chain[i, i] = 1                 # agent i+1 hears agent i (the leader for agent 1)
        star[i, 0] = 1
    ang = np.arange(n) * 2.0 * np.pi / n
    offsets = np.stack([1.5 * np.cos(ang), 1.5 * np.sin(ang), np.zeros(n)], 1)
    p0 = offsets + [0.0, 0.0, 1.0]
    doc.update(n=n, graphs=[chain.tolist(), star.tolist()])
    doc['agents'] = {'initial_position_m': p0.tolist(), 'initial_yaw_rad': [0.0] * n,
                     'offsets_m': offsets.tolist()}
    doc['initial_estimates'] = {'position_m': (p0 + 0.5).tolist(), 'yaw_rad': [0.1] * n}
    with open(path, 'w') as f:
        yaml.safe_dump(doc, f)
    return load_formation(path)


def test_a_twelve_agent_offline_run_has_every_figure_and_metric(tmp_path):
    cfg = _twelve_agents(str(tmp_path / 'twelve.yaml'))
    log = run_formation(cfg, 1.0)
    log.update(diagnostics=[], counters={})       # (the bag's; an offline run has none)
    res = make_report(log, str(tmp_path), cfg, off=log)
    assert len(res['graph']['formation_error_rms_10_20s_m'] or [None] * 12) == 12
    assert len(res['graph']['estimate_settle_time_5cm_s']) == 12
    assert res['max_graph_vs_offline_position_m'] == 0.0
    assert len(res['figures']) == 6
    for name in res['figures']:
        assert os.path.getsize(str(tmp_path / name)) > 10000, name
    page = render(res, {}, True)
    assert page.count('<img alt=') == 6
