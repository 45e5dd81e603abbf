"""Integration: a formation over delayed, lossy links flown as real processes equals offline."""

import numpy as np
import pytest
import yaml

from quad_analysis.formation_report import read_bag
from quad_bringup.graph import formation_graph
from quad_bringup.harness import Harness
from quad_bringup.observers import FormationObserver
from quad_bringup.scenario import default_formation_file, formation_config
from quad_offline.lockstep import run_formation

pytestmark = pytest.mark.integration


def test_a_lock_step_graph_over_impaired_links_equals_the_offline_run(domain_id, tmp_path):
    """
    Every estimator takes what the seeded link model delivers, as the offline twin does.

    Slow: a 3 s formation flight of 9 processes (per agent), then the offline run.

    Edges delayed by 2 periods, the leader's to agent 1 by 4, and 20 % of every edge's samples
    lost (30 % of agent 3's from agent 2): the graph's positions and estimates equal the
    offline run's on every sample, and they differ from the unimpaired run (the model acts).
    """
    doc = yaml.safe_load(open(default_formation_file()))
    doc['links'] = {'seed': 11, 'delay_periods': 2, 'dropout': 0.2,
                    'edges': [{'from': 0, 'to': 1, 'delay_periods': 4},
                              {'from': 2, 'to': 3, 'dropout': 0.3}]}
    path = tmp_path / 'lossy.yaml'
    path.write_text(yaml.safe_dump(doc))
    graph = formation_graph(str(path), 3.0, 0.0, bag_dir=str(tmp_path / 'bag'),
                            layout='per-agent')
    cfg = graph.config['cfg']
    assert cfg.links.active
    with Harness(graph, str(tmp_path), domain_id, FormationObserver(cfg.n, cfg.offsets),
                 progress=False, check_domain=False) as h:
        run = h.run(timeout_s=180.0)
    assert run.clock_status == 0 and not run.faults, run.faults
    log = read_bag(str(tmp_path / 'bag'), cfg.n)
    assert log['t'][-1] == pytest.approx(3.0)
    off = run_formation(cfg, 3.0)
    idx = np.searchsorted(off['t'], log['t'] - 1e-9)
    assert np.abs(off['est_p'][idx] - log['est_p']).max() == 0.0
    assert np.abs(off['p'][idx] - log['p']).max() == 0.0
    plain = run_formation(formation_config(default_formation_file()), 3.0)
    assert np.abs(plain['est_p'] - off['est_p']).max() > 1e-3
    # no neighbour was left out for want of a sample the model delivered (the estimators'
    # last words, once stopped)
    for i in range(1, cfg.n + 1):
        text = (tmp_path / 'logs' / ('agent%d.log' % i)).read_text()
        assert 'left-out neighbour periods 0' in text, (i, text[-2000:])
