"""The cores reproduce their stored reference trajectories (scripts/make_fixtures.sh)."""

import os

import numpy as np
import pytest

from quad_estimator.params import GAIN_NAMES
from quad_offline.fixtures import CASES, run_case

SRC = os.path.join(os.path.dirname(__file__), '..', '..')
FIXTURES = os.path.join(os.path.dirname(__file__), 'fixtures')


@pytest.mark.parametrize('case', CASES)
def test_core_reproduces_its_reference_trajectory(case):
    ref = np.load(os.path.join(FIXTURES, case + '.npz'))
    got = run_case(SRC, case, GAIN_NAMES)
    assert set(ref.files) == set(got)
    assert np.array_equal(ref['t'], got['t'])
    for key in ref.files:
        assert np.abs(ref[key] - got[key]).max() <= 1e-6, key     # 1e-6 m, 1e-6 rad
