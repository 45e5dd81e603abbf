"""Metrics of a run from its arrays (quad_analysis.metrics), against hand-made logs."""

import numpy as np
import pytest

from quad_analysis.metrics import agents_in_formation

pytestmark = pytest.mark.unit


def test_in_formation_at_the_end_is_judged_on_the_samples_each_agent_has():
    t = np.arange(0.0, 7.001, 0.01)
    err = np.full((len(t), 3), 0.01)
    err[t < 2.0] = 1.0                  # far off before the end's window: does not count
    err[-2:, :] = np.nan                # the last stamps without a leader sample
    err[-50, 1] = 0.06                  # agent 2 out of the bound once in the last second
    err[t > 6.0 - 1e-9, 2] = np.nan     # agent 3 without any sample in the last second
    assert agents_in_formation(t, err) == [1]
    assert agents_in_formation(t, err, tol_m=0.07) == [1, 2]
    assert agents_in_formation(t, err, window_s=6.0) == []


def test_the_smallest_separation_and_the_collisions_of_two_crossing_vehicles():
    """Two vehicles that cross 0.1 m apart at t = 1 s: that separation, then one collision."""
    from quad_analysis.metrics import collisions, min_separation
    t = np.linspace(0.0, 2.0, 201)
    p = np.zeros((t.size, 3, 3))
    p[:, 0, 0] = t - 1.0                    # along x through the origin
    p[:, 1, 0], p[:, 1, 1] = -(t - 1.0), 0.1    # the other way, 0.1 m beside it
    p[:, 2] = [5.0, 5.0, 5.0]               # far away
    p[50, 2] = np.nan                       # (a missing sample is no distance)
    s = min_separation({'t': t, 'p': p})
    assert s['min_separation_m'] == pytest.approx(0.1)
    assert s['min_separation_t_s'] == pytest.approx(1.0)
    assert s['min_separation_agents'] == [1, 2]
    assert collisions({'t': t, 'p': p}, 0.04) == []      # spheres of 8 cm do not meet
    hit, = collisions({'t': t, 'p': p}, 0.1)              # spheres of 20 cm do
    assert hit['agents'] == [1, 2] and hit['t_s'] < 1.0 and hit['separation_m'] < 0.2
    assert min_separation({'t': t, 'p': p[:, :1]})['min_separation_m'] is None
