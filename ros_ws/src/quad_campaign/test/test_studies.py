"""
Today's studies as campaigns give today's numbers (``quad_campaign.studies``, small grids).

The convergence maps, the disturbance study and the digraph sweep.

The reference of each is the study's own flight as its command flew it before it became a
campaign (one flight after another here, where its pool gave each to a worker).
"""

import dataclasses
import itertools
import json
import math
import os
import textwrap

import numpy as np
import pytest

from quad_analysis.metrics import formation_metrics
from quad_bringup import maps
from quad_bringup.chapter3 import disturbance_metrics, run_offline
from quad_bringup.chapter3_scenario import scenario_for
from quad_bringup.scenario import formation_config
from quad_bringup.single import fly_offline
from quad_campaign import studies, table
from quad_campaign.campaign import load_campaign
from quad_campaign.cli import run_campaign
from quad_campaign.report import bound_violations
from quad_core.config import ConfigError
from quad_offline.lockstep import run_formation
from quad_topology.graphs import depth, random_reaching_graph


def test_the_shipped_maps_file_is_the_4_by_4_grid():
    shipped = load_campaign(studies.shipped(studies.MAPS_FILE))
    made = studies.maps_campaign(4)
    assert [(a.name, a.key, list(a.spec)) for a in shipped.axes] == \
        [(a.name, a.key, list(a.spec)) for a in made.axes]
    assert len(studies.maps_campaign(3).axes[1].spec) == 3


def test_the_maps_campaign_gives_the_maps_numbers(tmp_path):
    """Twelve 6 s Chapter 3 flights on a 2 x 2 grid, on a local cluster, and again."""
    out = str(tmp_path / 'maps')
    rows = studies.run_maps(2, 6.0, out, workers=2, progress=False)
    pos, att = maps.grid(2)
    want = []
    for kind, a, p in itertools.product(maps.KINDS, att, pos):
        s = scenario_for(kind, 'flying').with_params(sim=maps.start_params(float(p), float(a)))
        cell = maps.cell_result(fly_offline(s, 6.0)[0])
        want.append({'kind': kind, 'position_error_m': float(p),
                     'attitude_error_deg': float(a), **cell})
    assert rows == want
    assert {r['class'] for r in rows} <= set(maps.CLASSES)
    origin = [r for r in rows if r['position_error_m'] == 0.0 and r['attitude_error_deg'] == 0]
    assert all(r['class'] != 'diverged' for r in origin)
    with open(tmp_path / 'maps' / 'maps.json') as f:
        assert json.load(f) == rows
    assert (tmp_path / 'maps' / 'maps.png').stat().st_size > 10000
    assert 'robust_adaptive' in maps.format_maps(rows)
    # the same folder again: every cell from the cache
    assert studies.run_maps(2, 6.0, out, workers=2, progress=False, resume=True) == rows


def test_the_maps_classes():
    assert maps.classify([0, 5, 10, 20], [1.0, 0.5, 0.2, 0.01]) == 'converged'
    assert maps.classify([0, 5, 10, 20], [1.0, 0.5, 0.2, 0.5]) == 'bounded'
    assert maps.classify([0, 5, 10, 20], [1.0, 2.0, 3.0, 50.0]) == 'diverged'
    assert maps.classify([0, 5], [1.0, float('nan')]) == 'diverged'


#: three of the study's cases as its command wrote them: (label, sim_node, controller_node)
TODAYS_CASES = (
    ('white (default)', {}, {}),
    ('constant', {'disturbance_profile': 'constant'}, {}),
    ('none, delta_floor 0.01', {'d1_bound_mps2': 0.0, 'd2_bound_nm': 0.0},
     {'robust_adaptive.delta_floor': 0.01, 'saturated.delta_floor': 0.01}),
)


def test_the_disturbance_campaign_gives_the_studys_numbers(tmp_path, monkeypatch):
    """Six 61 s Chapter 3 flights: three of the shipped cases, two controllers."""
    c = load_campaign(studies.shipped(studies.DISTURBANCES_FILE))
    case, controller = c.axes
    labels = [t[0] for t in TODAYS_CASES]
    small = dataclasses.replace(c, axes=(
        dataclasses.replace(case, spec=tuple(x for x in case.spec if x[0] in labels)),
        dataclasses.replace(controller, spec=['lqr', 'robust_adaptive'])))
    monkeypatch.setattr(studies, 'load_campaign', lambda path: small)
    rows = studies.run_disturbances(61.0, str(tmp_path / 'd'), workers=2, progress=False)
    want = []
    for label, sim, ctrl in TODAYS_CASES:
        for kind in ('lqr', 'robust_adaptive'):
            a, _, _ = run_offline(kind, 61.0, sim=sim, controller=ctrl)
            want.append(dict(case=label, controller=kind, **disturbance_metrics(a)))
    keys = ('case', 'controller', 'error_at_60s_m', 'error_at_120s_m', 'peak_abs_torque_nm')
    assert [{k: r[k] for k in keys} for r in rows] == want
    assert all(r['error_at_120s_m'] is None and math.isfinite(r['error_at_60s_m'])
               for r in rows)


def test_the_sweep_campaign_gives_the_sweeps_numbers_and_reports(tmp_path):
    """Two 12 s formation flights through the campaign, and as the sweep flew them."""
    out = tmp_path / 'sweep'
    summary, rows = studies.run_sweep(2, 5, 12.0, str(out), workers=2, progress=False)
    want = todays_sweep(formation_config(), 2, seed=5, duration_s=12.0)
    assert [r['formation_rms_m'] for r in rows] == [max(w['rms_m']) for w in want]
    assert [r['settle_s'] for r in rows] == [max(w['settle_s']) for w in want]
    assert [r['max_depth'] for r in rows] == [max(w['max_depth']) for w in want]
    assert summary['pairs'] == 2 and 0.0 < summary['worst_agent_settle_s']['max'] < 6.0
    assert (out / 'sweep.png').stat().st_size > 10000
    with open(out / 'sweep.json') as f:
        assert json.load(f)['summary'] == summary


@pytest.mark.parametrize('argv', [['--grid', '4'], ['--maps', '--grid', '1'],
                                  ['--scenario', 'chapter2', '--sweep-graphs', '2']])
def test_the_studies_command_refuses_what_it_cannot_fly(argv, capsys):
    assert studies.main(argv) == 2
    assert 'error:' in capsys.readouterr().err


def todays_sweep(cfg, count, seed, duration_s=20.0):
    """
    Fly the digraph sweep as ``offline.sh --sweep-graphs`` did before it was a campaign.

    One pair after another (its pool gave each flight to a worker): ``count`` pairs drawn
    from one generator, each flown offline with the file's graphs replaced.
    """
    rng = np.random.default_rng(seed)
    pairs = [[random_reaching_graph(cfg.n, rng), random_reaching_graph(cfg.n, rng)]
             for _ in range(count)]
    out = []
    for pair in pairs:
        c = cfg.replace(graphs=pair)
        m = formation_metrics(run_formation(c, duration_s), c.offsets)
        out.append({'rms_m': m['formation_error_rms_10_20s_m'],
                    'settle_s': m['estimate_settle_time_5cm_s'],
                    'max_depth': [int(max(depth(g))) for g in pair]})
    return out


def test_the_digraph_campaign_gives_the_sweeps_numbers_and_resumes(tmp_path):
    """
    Three digraph pairs through the campaign equal the digraph sweep of the same seed.

    Slow: six 20 s offline formation flights (three as the sweep flew them, three on a local
    Dask cluster of two workers), then the resume, which flies nothing.
    """
    path = tmp_path / 'pairs.yaml'
    path.write_text(textwrap.dedent('''
        name: pairs
        seed: 4
        repeat: 3
        axes: [{name: depths, generator: digraph_pair}]
        metrics: [formation_rms_m, settle_s, max_depth, bound_s]
        '''))
    path = str(path)
    sweep = todays_sweep(formation_config(), 3, seed=4)
    out = str(tmp_path / 'out')
    rows, _ = run_campaign(path, out, workers=2, progress=False)
    assert [r['status'] for r in rows] == ['ok'] * 3
    assert [r['formation_rms_m'] for r in rows] == [max(s['rms_m']) for s in sweep]
    assert [r['settle_s'] for r in rows] == [max(s['settle_s']) for s in sweep]
    assert [r['max_depth'] for r in rows] == [max(s['max_depth']) for s in sweep]
    # the network bound's assumptions hold (beta1 above the leader's acceleration bound, the
    # leader reaching every agent): every run's estimates settled within it
    assert all(0.0 < r['bound_s'] < 20.0 for r in rows) and bound_violations(rows) == []
    assert table.read(os.path.join(out, 'results.parquet')) == rows
    assert os.path.exists(os.path.join(out, 'campaign.html'))
    # the same folder again: refused without --resume; with it, nothing is flown again and
    # the table is the same bit for bit
    with pytest.raises(ConfigError):
        run_campaign(path, out, workers=2, progress=False)
    before = open(os.path.join(out, 'results.parquet'), 'rb').read()
    stamps = {f: os.path.getmtime(os.path.join(out, 'cache', f))
              for f in os.listdir(os.path.join(out, 'cache'))}
    again, _ = run_campaign(path, out, resume=True, progress=False)
    assert again == rows
    assert open(os.path.join(out, 'results.parquet'), 'rb').read() == before
    assert stamps == {f: os.path.getmtime(os.path.join(out, 'cache', f))
                      for f in os.listdir(os.path.join(out, 'cache'))}
