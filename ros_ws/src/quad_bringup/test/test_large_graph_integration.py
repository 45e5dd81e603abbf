"""
Integration: 16 agents one process per node fly equal to the offline run.

52 node processes and the harness, on a chain through all 16 agents and a depth-3 tree; no
process of the graph maps Fast DDS shared memory (UDP on 127.0.0.1 alone: quad_bringup.procs
says why).
"""

import os

import numpy as np
import pytest
import yaml

from quad_analysis.formation_report import read_bag
from quad_bringup.graph import LARGE_GRAPH_PROCESSES, formation_graph
from quad_bringup.harness import Harness
from quad_bringup.observers import FormationObserver
from quad_bringup.scenario import share_file
from quad_offline.lockstep import run_formation

pytestmark = pytest.mark.integration

N = 16
#: past the first switch (1 s: the chain, then the tree)
DURATION_S = 1.5


def chain_and_tree(n):
    """
    Return the default formation file grown to ``n`` agents.

    Digraphs: a chain (agent i hears agent i - 1, agent 1 the leader) and a tree (agent i
    hears agent i // 4, agents 1-3 the leader); agents on a 4-wide grid.

    :param n: number of agents.
    :returns: dict (the YAML document).
    """
    doc = yaml.safe_load(open(share_file('quad_topology', 'config', 'formation.yaml')))
    chain = [[1 if j == i else 0 for j in range(n + 1)] for i in range(n)]
    tree = [[1 if j == i // 4 else 0 for j in range(n + 1)] for i in range(1, n + 1)]
    p = [[float(i % 4), float(i // 4), 1.0] for i in range(n)]
    doc.update(n=n, graphs=[chain, tree],
               agents={'initial_position_m': p, 'initial_yaw_rad': [0.0] * n,
                       'offsets_m': [[0.5 * (i % 4), 0.5 * (i // 4), 0.0] for i in range(n)]},
               initial_estimates={'position_m': p, 'yaw_rad': [0.0] * n})
    return doc


def _maps_shared_memory(pid):
    """Return whether process ``pid`` maps a Fast DDS shared-memory file (None: gone)."""
    try:
        with open('/proc/%d/maps' % pid) as f:
            return '/dev/shm/fastrtps' in f.read()
    except OSError:
        return None


def test_sixteen_agents_per_node_fly_equal_to_offline(domain_id, tmp_path):
    """Slow: a 1.5 s flight of 53 processes (about 30 s of it the start)."""
    path = tmp_path / 'formation_16.yaml'
    path.write_text(yaml.safe_dump(chain_and_tree(N)))
    graph = formation_graph(str(path), DURATION_S, 0.0, bag_dir=str(tmp_path / 'bag'))
    cfg = graph.config['cfg']
    assert len(graph.nodes) == 3 * N + 4 and len(graph.nodes) + 1 > LARGE_GRAPH_PROCESSES
    obs = FormationObserver(cfg.n, cfg.offsets)
    mapped = {}

    def look(h):
        if not mapped and (obs.t_ns or 0) > 0:
            mapped.update({n: _maps_shared_memory(p.pid) for n, p in h.procs.items()})
    with Harness(graph, str(tmp_path), domain_id, obs, progress=False, check_domain=False) as h:
        assert h.ready
        run = h.run(timeout_s=600.0, on_spin=look)
    assert run.clock_status == 0 and not run.faults, run.faults
    assert set(mapped) == set(graph.names) and not any(mapped.values()), mapped
    log = read_bag(str(tmp_path / 'bag'), cfg.n)
    assert log['t'][-1] == pytest.approx(DURATION_S)
    off = run_formation(cfg, DURATION_S)
    idx = np.searchsorted(off['t'], log['t'] - 1e-9)
    assert np.abs(off['p'][idx] - log['p']).max() == 0.0
    assert np.abs(off['est_p'][idx] - log['est_p']).max() == 0.0
    assert os.path.getsize(os.path.join(str(tmp_path), 'logs', 'clock.log')) > 0
