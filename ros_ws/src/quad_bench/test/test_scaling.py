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
    assert cfg['n'] == n and len(cfg['graphs']) == 2
    for a in cfg['graphs']:
        assert unreachable_agents(a) == []
        assert depth(a).max() <= n.bit_length()   # trees: about log2(n) hops from the leader
    radii = np.linalg.norm(np.asarray(cfg['offsets'])[:, :2], axis=1)
    assert np.allclose(radii, 1.5, atol=1e-3)
