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
