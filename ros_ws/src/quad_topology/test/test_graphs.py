"""Graph validation: reachability from the leader, shapes, switching sequence."""

import os

import numpy as np
import pytest
import yaml

from quad_core.errors import TopologyError
from quad_topology.graphs import (check_graphs, cut_off_intervals, depth,
                                  graph_index, random_reaching_graph, unreachable_agents)

CONFIG = os.path.join(os.path.dirname(__file__), '..', 'config', 'formation.yaml')


def _cfg():
    with open(CONFIG) as f:
        return yaml.safe_load(f)


def test_default_graphs_reach_everyone_and_differ():
    cfg = _cfg()
    graphs, problems = check_graphs(cfg['graphs'], cfg['n'])
    assert problems == {} and len(graphs) == 2
    assert not np.array_equal(graphs[0], graphs[1])
    assert not np.array_equal(graphs[0][:, 1:], graphs[0][:, 1:].T)   # a digraph


def test_unreachable_agent_is_rejected_by_name():
    g = np.zeros((3, 4))
    g[0, 0] = 1.0      # 1 <- leader
    g[1, 3] = 1.0      # 2 <- 3
    g[2, 2] = 1.0      # 3 <- 2 : {2, 3} form a cycle the leader never reaches
    assert unreachable_agents(g) == [2, 3]
    with pytest.raises(TopologyError, match=r'graph 1: the leader does not reach agent\(s\) 2, 3'):
        check_graphs([g], 3)
    _, problems = check_graphs([g], 3, allow_unreachable=True)
    assert problems == {1: [2, 3]}


@pytest.mark.parametrize('bad,msg', [
    ([[1, 0], [0, 1]], 'must be 2 x 3'),
    ([[1, 0, float('nan')], [1, 0, 0]], 'NaN'),
    ([[1, 1, 0], [1, 0, 0]], 'own neighbour'),
    ([[1, 0, -1], [1, 0, 0]], '>= 0'),
])
def test_malformed_graphs(bad, msg):
    with pytest.raises(TopologyError, match=msg):
        check_graphs([bad], 2)


def test_switching_sequence():
    seq = [graph_index(t, 1.0, 2) for t in (0.0, 0.5, 0.999, 1.0, 1.5, 2.0, 3.2)]
    assert seq == [0, 0, 0, 1, 1, 0, 1]


def test_random_graphs_reach_every_agent_and_are_seeded():
    rng = np.random.default_rng(3)
    graphs = [random_reaching_graph(5, rng) for _ in range(50)]
    assert all(not unreachable_agents(g) for g in graphs)
    assert all(np.all(np.diag(g[:, 1:]) == 0) for g in graphs)
    assert all(np.all(np.isfinite(depth(g))) and depth(g).min() == 1 for g in graphs)
    again = [random_reaching_graph(5, np.random.default_rng(3)) for _ in range(1)]
    assert np.array_equal(again[0], graphs[0])
    assert len({g.tobytes() for g in graphs}) > 40
    chain = np.zeros((3, 4))
    chain[0, 0] = chain[1, 1] = chain[2, 2] = 1
    assert list(depth(chain)) == [1, 2, 3]


def test_cut_off_intervals_take_gone_relays_out_of_the_schedule():
    chain = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])      # leader -> 1 -> 2
    star = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])       # leader -> 1, leader -> 2
    assert cut_off_intervals([chain], 1.0, {}, 5.0) == {}
    assert cut_off_intervals([chain], 1.0, {1: 2.5}, 5.0) == {2: [[2.5, 5.0]]}
    assert cut_off_intervals([chain, star], 1.0, {1: 2.5}, 5.0) == {2: [[2.5, 3.0],
                                                                        [4.0, 5.0]]}
    assert cut_off_intervals([star], 1.0, {0: 1.0}, 3.0) == {1: [[1.0, 3.0]],
                                                             2: [[1.0, 3.0]]}
