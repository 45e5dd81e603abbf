"""
The Chapter 2 controller core: gains against closed forms, desired attitude, bad params.

Closed loops with the simulator are tested in quad_offline.
"""

import math
import os

import numpy as np
import pytest

from quad_core import kernels
from quad_control.lqr import LqrParams, LqrTrackingController, double_integrator, lqr_gain
from quad_core.rotations import euler_rate_matrix, euler_to_rot
from quad_core.trajectories import make_trajectory


@pytest.mark.parametrize('q1,q2,r', [(10.0, 1.0, 1.0), (400.0, 10.0, 2.0), (1.0, 0.0, 0.1)])
def test_lqr_gain_double_integrator_closed_form(q1, q2, r):
    A, B = double_integrator(1)
    K, P = lqr_gain(A, B, np.diag([q1, q2]), np.array([[r]]))
    k1 = math.sqrt(q1 / r)
    k2 = math.sqrt(q2 / r + 2.0 * k1)
    assert np.allclose(K, [[k1, k2]], rtol=1e-9)
    assert np.all(np.linalg.eigvals(A - B @ K).real < 0)


def test_gains_are_blockwise():
    c = LqrTrackingController()
    assert np.allclose(c.K1[:, :3], np.eye(3) * math.sqrt(10.0))
    assert np.allclose(c.K2[:, :3], np.eye(3) * 20.0)


def test_desired_attitude_aligns_thrust():
    c = LqrTrackingController()
    ref = make_trajectory('chapter2').sample(3.0)
    for alpha in ([1.0, 2.0, 30.0], [-5.0, 3.0, 20.0], [0.0, 0.0, 34.0]):
        alpha = np.array(alpha)
        th, _, _ = c.desired_attitude(alpha, np.zeros(3), np.zeros(3), ref)
        R = euler_to_rot(*th)
        assert np.allclose(R[:, 2] * np.linalg.norm(alpha), alpha, atol=1e-9)
        assert th[2] == pytest.approx(ref.psi)


def test_desired_attitude_derivatives_match_finite_differences():
    c = LqrTrackingController()
    tr = make_trajectory('chapter2')

    def alpha(t):
        return np.array([3.0 * math.sin(t), -2.0 * math.cos(0.7 * t), 35.0 + math.sin(2 * t)])

    def dalpha(t, h=1e-4):
        return ((alpha(t + h) - alpha(t - h)) / (2 * h),
                (alpha(t + h) - 2 * alpha(t) + alpha(t - h)) / h ** 2)

    t0, h = 1.3, 1e-4
    d1, d2 = dalpha(t0)
    _, th1, th2 = c.desired_attitude(alpha(t0), d1, d2, tr.sample(t0))
    f = [c.desired_attitude(alpha(t), *dalpha(t), tr.sample(t))[0] for t in (t0 - h, t0, t0 + h)]
    assert np.allclose(th1, (f[2] - f[0]) / (2 * h), atol=1e-6)
    assert np.allclose(th2, (f[2] - 2 * f[1] + f[0]) / h ** 2, atol=1e-3)


def test_bad_params_are_named():
    with pytest.raises(ValueError, match='max_tilt_rad'):
        LqrTrackingController(LqrParams(max_tilt_rad=2.0))
    with pytest.raises(ValueError, match='mass_kg'):
        LqrTrackingController(LqrParams(mass_kg=0.0))


def test_law_kernel_is_built_and_equals_its_interpreted_source_to_the_bit():
    """The compiled law (and jets) and the same files interpreted: the same command."""
    compiled = kernels.load('quad_control.lqr_kernel', 'compiled')
    source = kernels.load('quad_control.lqr_kernel', 'python')
    assert (compiled.COMPILED and kernels.load('quad_core.jets').COMPILED) or \
        os.environ.get(kernels.ENV) == 'python', \
        'the kernels quad_control.lqr_kernel, quad_core.jets were not compiled (colcon build)'
    assert not source.COMPILED
    rng = np.random.default_rng(11)
    limited = set()
    for params in (LqrParams(), LqrParams(q_pos=100.0, q_att=1e4, max_virtual_accel_mps2=6.0,
                                          thrust_min_n=20.0, thrust_max_n=45.0)):
        k = LqrTrackingController(params).k
        for _ in range(3000):
            q = rng.normal(size=4)
            q = 0.3 * q / np.linalg.norm(q) + np.array([1.0, 0.0, 0.0, 0.0])
            s = np.concatenate([rng.normal(size=6), q / np.linalg.norm(q),
                                rng.normal(size=3)]).tolist()
            r = (rng.normal(size=15) * 3.0).tolist() + [rng.uniform(-7.0, 7.0),
                                                        rng.normal(), rng.normal()]
            ref, ker = source.law(s, r, k), compiled.law(s, r, k)
            assert ref == ker
            limited.add(ref[4])
    # no limit, and each limit: every branch of the kernel is exercised
    assert 0 in limited
    for bit in (1, 2, 4, 8):
        assert any(f & bit for f in limited), bit


def test_law_on_floats_is_compute_to_the_bit():
    """law_values on law_reference (the LQR node's floats path) and compute: one command."""
    from quad_core.msgs import reference_values
    from quad_core.state import QuadState
    from quad_core.trajectories import RefSample
    from quad_control.lqr import attitude_error_of, limits_of
    rng = np.random.default_rng(12)
    c = LqrTrackingController(LqrParams(q_pos=100.0, q_att=1e4, max_virtual_accel_mps2=6.0,
                                        thrust_min_n=20.0, thrust_max_n=45.0))
    for _ in range(1000):
        q = rng.normal(size=4)
        q = 0.3 * q / np.linalg.norm(q) + np.array([1.0, 0.0, 0.0, 0.0])
        st = QuadState(rng.normal(size=3), rng.normal(size=3), q / np.linalg.norm(q),
                       rng.normal(size=3))
        ref = RefSample(*(rng.normal(size=3) * 3.0 for _ in range(5)),
                        float(rng.uniform(-7.0, 7.0)), float(rng.normal()), float(rng.normal()))
        out = c.compute(0.0, st, ref)
        o = c.law_values(np.concatenate([st.p, st.v, st.q, st.w]).tolist(),
                         c.law_reference(reference_values(ref)))
        assert o[0] == out.thrust and list(o[1:4]) == out.torque.tolist()
        assert limits_of(o) == out.limits
        assert list(attitude_error_of(o)) == out.info['theta_err'].tolist()


def test_closed_form_inverse_of_w():
    for phi, theta in ((0.3, -0.4), (-1.0, 1.2), (2.0, 0.1)):
        sf, cf, st, ct = math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta)
        inv = np.array([[1.0, 0.0, -st], [0.0, cf, sf * ct], [0.0, -sf, cf * ct]])
        assert np.allclose(inv @ euler_rate_matrix(phi, theta), np.eye(3), atol=1e-12)
