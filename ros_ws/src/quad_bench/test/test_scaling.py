"""The scaling benchmark's formation files."""

import numpy as np
import pytest

from quad_bench.scaling import scaling_config
from quad_bringup.scenario import formation_config
from quad_topology.graphs import depth, unreachable_agents

pytestmark = pytest.mark.unit


@pytest.mark.parametrize('n', [1, 2, 5, 8, 12, 16])
def test_scaling_configs_load_and_the_leader_reaches_everyone(tmp_path, n):
    path = scaling_config(n, str(tmp_path / 'f.yaml'))
    cfg = formation_config(path)          # the one formation parser: every key checked
    assert cfg.n == n and len(cfg.graphs) == 2
    for a in cfg.graphs:
        assert unreachable_agents(a) == []
        assert depth(a).max() <= n.bit_length()   # trees: about log2(n) hops from the leader
    radii = np.linalg.norm(np.asarray(cfg.offsets)[:, :2], axis=1)
    assert np.allclose(radii, 1.5, atol=1e-3)


def test_a_flight_without_a_complete_instant_is_a_row_not_the_end(tmp_path, monkeypatch):
    """The bag of an interrupted large flight holds no complete instant: recorded, not raised."""
    import quad_bench.scaling as scaling
    from quad_bringup.run_loop import RunResult

    class FakeHarness:
        def __init__(self, *a, **kw):
            pass

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def run(self, timeout_s=None, on_spin=None):
            return RunResult(2.0, 1.0, 0)

    def incomplete(path, n):
        raise ValueError('%s: no instant with leader, odometry, estimate and command' % path)

    monkeypatch.setattr(scaling, 'Harness', FakeHarness)
    monkeypatch.setattr(scaling, 'bag_topics', lambda path: {})
    monkeypatch.setattr(scaling, 'read_bag', incomplete)
    graph = scaling.formation_graph(None, 1.0, 0.0, bag_dir=str(tmp_path / 'bag'))
    row = scaling.fly(graph, str(tmp_path), 0, offline={'t': np.zeros(1), 'p': np.zeros(1)})
    assert row['max_graph_vs_offline_position_m'] is None
    assert 'no instant' in row['error'] and row['real_time_factor'] == 1.0 / 2.0


@pytest.mark.parametrize('layout', ['per-node', 'per-agent'])
def test_the_relays_take_the_names_of_the_nodes_they_stand_in_for(tmp_path, layout):
    """
    Every node the graph's start protocol names is still there once relays stand in.

    The leader's and the estimators' first samples wait for ``/quadN/estimator_node``: under
    a name of their own (``relay_node``) the relays left the leader holding its first sample,
    the relay graph flew on silence (31 of the graph's 72 deliveries per tick, 2026-12-18).
    """
    from quad_bench.scaling import relay_graph
    from quad_bringup.graph import formation_graph
    path = scaling_config(5, str(tmp_path / 'f.yaml'))
    graph = formation_graph(path, 2.0, 0.0, bag_dir=str(tmp_path / 'bag'), layout=layout)
    before = [n for spec in graph.nodes for n in spec.ros_names()]
    relay_graph(graph)
    after = [n for spec in graph.nodes for n in spec.ros_names()]
    assert after == before
    members = [m for spec in graph.nodes for m in (spec.members or [spec])]
    assert {m.executable for m in members if m.role in ('sim', 'controller', 'estimator')} \
        == {'bench_agent_relay'}
    for m in members:
        for reader in m.params.get('first_sample_readers', []):
            assert reader in after, (m.name, reader)
    assert any('__node:=estimator_node' in a for m in members for a in m.ros_args())
