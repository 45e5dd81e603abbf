"""
The follower's feed-forward from its estimated reference, against signals of known derivatives.

The signals: a velocity with constant snap (cubic), a sine at the leader's 2 rad/s; each
also with the estimator's chattering (an alternating +-3 mm/s) and with a jump of 0.1 m/s
(a graph switch).
"""

import numpy as np
import pytest

from quad_control.factory import NODE_PARAMS
from quad_control.feedforward import (KalmanDerivatives, ReferenceDerivatives,
                                      make_reference_derivatives)
from quad_core.config import with_defaults
from quad_core.trajectories import RefSample

H = 0.01
Z = np.zeros(3)


def _defaults():
    return with_defaults(NODE_PARAMS, {}, 'controller_node parameters')


def _kalman():
    p = _defaults()
    return KalmanDerivatives(p['reference_kalman_snap_rate_psd'],
                             p['reference_kalman_velocity_noise_mps'],
                             p['reference_kalman_yaw_jerk_psd'],
                             p['reference_kalman_yaw_rate_noise_radps'], H)


def _cubic(t):
    return (np.full(3, 1 + 0.5 * t + 0.3 * t * t / 2 + 0.2 * t ** 3 / 6),
            np.full(3, 0.5 + 0.3 * t + 0.2 * t * t / 2), np.full(3, 0.3 + 0.2 * t),
            np.full(3, 0.2), 0.1 + 0.05 * t, 0.05)


def _sine(t, w=2.0):
    return (np.full(3, np.sin(w * t)), np.full(3, w * np.cos(w * t)),
            np.full(3, -w * w * np.sin(w * t)), np.full(3, -w ** 3 * np.cos(w * t)),
            0.1 * np.sin(0.2 * t), 0.02 * np.cos(0.2 * t))


def _errors(f, signal, chatter=0.0, jump_at=None, t_end=10.0, after=5.0):
    """Return the largest errors of a, j, s and psi'' from ``after`` on."""
    worst = np.zeros(4)
    for k in range(int(round(t_end / H)) + 1):
        t = k * H
        v, a, j, s, y1, y2 = signal(t)
        v = v + chatter * (1 if k % 2 else -1)
        if jump_at is not None and t >= jump_at:
            v = v + 0.1
        r = f.update(t, RefSample(Z, v, Z, Z, Z, 0.0, y1, 0.0))
        if t >= after:
            worst = np.maximum(worst, [np.abs(r.a - a).max(), np.abs(r.j - j).max(),
                                       np.abs(r.s - s).max(), abs(r.psi_d2 - y2)])
    return worst


def test_both_are_exact_on_a_velocity_of_constant_snap():
    assert np.all(_errors(_kalman(), _cubic) < 1e-8)
    assert np.all(_errors(ReferenceDerivatives(40, 3, H), _cubic) < 1e-8)


def test_the_kalman_filter_takes_the_chattering_better_than_the_fit():
    kf = _errors(_kalman(), _cubic, chatter=0.003)
    fit = _errors(ReferenceDerivatives(40, 3, H), _cubic, chatter=0.003)
    assert np.all(kf[:3] < 0.7 * fit[:3]), (kf, fit)
    assert kf[0] < 0.015 and kf[1] < 0.15 and kf[2] < 0.8


def test_on_the_leaders_sine_the_lag_is_bounded():
    a, j, s, yaw = _errors(_kalman(), _sine)
    # (amplitudes: a 4, j 8, s 16 m/s^n; psi'' 0.02 rad/s^2)
    assert a < 0.025 and j < 0.4 and s < 3.5 and yaw < 1e-3
    a, j, s, yaw = _errors(_kalman(), _sine, chatter=0.003)
    assert a < 0.035 and j < 0.5 and s < 4.0


def test_after_a_jump_it_settles_again_within_two_seconds():
    calm = _errors(_kalman(), _sine, after=7.0)
    jumped = _errors(_kalman(), _sine, jump_at=5.0, after=7.0)
    assert np.all(jumped[:2] < 1.2 * calm[:2] + 1e-3), (jumped, calm)
    just_after = _errors(_kalman(), _sine, jump_at=5.0, after=5.0, t_end=5.3)
    assert just_after[0] > 0.1                      # (the jump shows at first: not a no-op)


def test_a_gap_in_the_samples_restarts_the_filter():
    f = _kalman()
    for k in range(200):
        r = f.update(k * H, RefSample(Z, np.full(3, 0.3 * k * H), Z, Z, Z, 0.0, 0.0, 0.0))
    assert r.a == pytest.approx([0.3] * 3, abs=1e-3)
    r = f.update(2.5, RefSample(Z, np.full(3, 0.75), Z, Z, Z, 0.0, 0.0, 0.0))
    assert np.all(r.a == 0.0) and np.all(r.j == 0.0)


def test_bad_parameters_are_named():
    with pytest.raises(ValueError, match='reference_kalman_velocity_noise_mps'):
        KalmanDerivatives(100.0, 0.0, 1e-4, 1e-3, H)
    with pytest.raises(ValueError, match='reference_kalman_snap_rate_psd'):
        KalmanDerivatives(float('nan'), 0.003, 1e-4, 1e-3, H)


def test_the_parameters_choose_the_filter():
    p = _defaults()
    assert make_reference_derivatives(dict(p, reference_derivatives='given'), H) is None
    assert isinstance(make_reference_derivatives(dict(p, reference_derivatives='fit'), H),
                      ReferenceDerivatives)
    assert isinstance(make_reference_derivatives(dict(p, reference_derivatives='kalman'), H),
                      KalmanDerivatives)
    with pytest.raises(ValueError, match="given, fit, kalman"):
        make_reference_derivatives(dict(p, reference_derivatives='magic'), H)


def test_kalman_on_values_equals_on_samples_to_the_bit():
    """update_values (the LQR node's floats) and update: the same derivatives, restarts too."""
    from quad_core.msgs import reference_values
    rng = np.random.default_rng(8)
    a, b = _kalman(), _kalman()
    t = 0.0
    for k in range(1500):
        t = t + H if k % 400 != 399 else t + 3 * H      # (a gap restarts the filter)
        ref = RefSample(rng.normal(size=3), rng.normal(size=3), rng.normal(size=3),
                        rng.normal(size=3), rng.normal(size=3), float(rng.normal()),
                        float(rng.normal()), float(rng.normal()))
        flat = reference_values(ref)
        got = b.update_values(t, flat)
        want = reference_values(a.update(t, ref))
        assert got == want and all(isinstance(e, float) for e in got)
        if k % 5 == 0:                                  # (the same stamp again: no step)
            assert b.update_values(t, flat) == reference_values(a.update(t, ref))


def test_the_filter_kernel_compiled_equals_its_interpreted_source_to_the_bit():
    """The filter's step on C doubles (numpy's BLAS for its products) and as numpy code."""
    import os

    from quad_core import kernels
    c = kernels.load('quad_control.kalman_kernel', 'compiled')
    p = kernels.load('quad_control.kalman_kernel', 'python')
    assert not p.COMPILED
    assert c.COMPILED or os.environ.get(kernels.ENV) == 'python', \
        'quad_control.kalman_kernel was not compiled (colcon build)'
    k = _kalman()
    fc, fp = (m.Filter(k.F, k.K, k.Fy, k.Ky) for m in (c, p))
    rng = np.random.default_rng(9)
    for n in range(3000):
        f = rng.normal(size=4).tolist()
        for filt in (fc, fp):
            (filt.start if n % 700 == 0 else filt.step)(*f)
        got, want = fc.derived(), fp.derived()
        assert got == want and len(got) == 10 and all(isinstance(e, float) for e in got)
