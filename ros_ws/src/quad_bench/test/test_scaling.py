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
