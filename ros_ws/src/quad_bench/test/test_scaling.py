"""The scaling benchmark's formation files."""

import os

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


def test_rounds_alternate_their_order_and_the_table_takes_the_median_ratio(tmp_path,
                                                                           monkeypatch):
    """
    ``repeat`` rounds: every other one reversed, each ratio from its own round, the medians.

    The flights are faked: each returns a real-time factor that depends on the kind and on
    its place in the whole sequence (a machine getting slower), so a ratio taken across
    rounds, or a median of the wrong numbers, would differ.
    """
    import quad_bench.scaling as scaling
    order = []
    speed = {'graph': 1.0, 'relay': 1.25, 'frozen': 0.5}

    def fake_fly(graph, run_dir, domain_id, offline=None):
        order.append((os.path.basename(run_dir), offline is not None))
        kind = os.path.basename(run_dir).split('-')[0]
        slow = 1.0 + 0.1 * len(order)
        return {'real_time_factor': speed[kind] / slow, 'completed': True,
                'max_graph_vs_offline_position_m': 0.0, 'error': None, 'faults': [],
                'cpu_pct_total': 100.0, 'cpu_pct_by_kind': {}, 'deliveries_per_tick': 1.0,
                'deliveries_per_wall_s': 1.0, 'dds_participants': 1, 'discovery_wall_s': 1.0}

    monkeypatch.setattr(scaling, 'fly', fake_fly)
    monkeypatch.setattr(scaling, 'run_formation', lambda cfg, d: {})
    rows = scaling.run_scaling([5], ['per-node'], 1.0, str(tmp_path), 0, repeat=3)
    assert [name for name, _ in order] == [
        'graph-per-node-5-r1', 'relay-per-node-5-r1', 'frozen-per-node-5-r1',
        'frozen-per-node-5-r2', 'relay-per-node-5-r2', 'graph-per-node-5-r2',
        'graph-per-node-5-r3', 'relay-per-node-5-r3', 'frozen-per-node-5-r3']
    assert [kind_is_graph for _, kind_is_graph in order] == [
        name.startswith('graph') for name, _ in order]     # graphs only: checked on offline
    slow = {name: 1.0 + 0.1 * (k + 1) for k, (name, _) in enumerate(order)}
    flights = [r for r in rows if isinstance(r.get('round'), int)]
    assert len(flights) == 9
    for r in flights:
        if r['kind'] == 'graph':
            assert 'graph_over_relay' not in r
            continue
        g, me = ('%s-per-node-5-r%d' % (k, r['round']) for k in ('graph', r['kind']))
        expected = round((1.0 / slow[g]) / (speed[r['kind']] / slow[me]), 3)
        assert r['graph_over_relay'] == expected
    medians = {r['kind']: r for r in rows if r.get('round') == 'median'}
    assert set(medians) == {'graph', 'relay', 'frozen'}
    for kind in ('relay', 'frozen'):
        ratios = [r['graph_over_relay'] for r in flights if r['kind'] == kind]
        assert medians[kind]['ratios'] == ratios
        assert medians[kind]['graph_over_relay'] == sorted(ratios)[1]
        assert len(set(ratios)) == 3        # (so the median is one of three different ones)
    assert medians['graph']['real_time_factor'] == sorted(
        r['real_time_factor'] for r in flights if r['kind'] == 'graph')[1]
    with pytest.raises(ValueError):
        scaling.run_scaling([5], ['per-node'], 1.0, str(tmp_path), 0, repeat=0)
