"""The Chapter 3 cores: projection, saturation, desired rotation, derivatives, closed loop."""

import math

import numpy as np
import pytest

from quad_control.adaptive import (AdaptiveParams, RobustAdaptiveController,
                                   SaturatedAdaptiveController, SaturatedParams,
                                   body_rate_jet, desired_rotation, heading_jets, projection,
                                   project_step, quat_exp_step, quat_rate_matrix, saturation,
                                   smooth_sign)
from quad_control.factory import build_from_dict
from quad_core.jets import ArrayJet, anorm
from quad_core.rotations import quat_conj, quat_mul, rot_to_quat, yaw_quat
from quad_core.state import QuadState
from quad_core.trajectories import make_trajectory

TRUE_J = (0.04856, 0.04856, 0.09801)


@pytest.mark.parametrize('bound,slope', [(4.0, None), (0.05, 1.0), (0.4, None)])
def test_saturation_meets_conditions_a_to_c(bound, slope):
    s = np.linspace(-50.0, 50.0, 20001)
    s = s[s != 0.0]
    y = saturation(s, bound, slope)
    assert np.all(s * y > 0.0)                        # (a)
    assert np.all(np.abs(y) <= bound)                 # (b)
    assert np.all(np.diff(y) >= 0.0)                  # (c), and strictly near zero
    assert np.all(np.diff(saturation(np.linspace(-bound, bound, 101), bound, slope)) > 0.0)
    jet = saturation(ArrayJet([0.3], [2.0], [0.5]), bound, slope)
    h = 1e-6
    fd = (saturation(0.3 + 2.0 * h, bound, slope) - saturation(0.3 - 2.0 * h, bound, slope))
    assert jet.d1[0] == pytest.approx(fd / (2 * h), rel=1e-6)


def test_smooth_sign_tends_to_sign():
    g = np.array([-2.0, -1e-3, 0.0, 1e-3, 3.0])
    assert np.allclose(smooth_sign(g, 1e-9), np.sign(g))
    assert np.all(np.abs(smooth_sign(g, 1.0)) < 1.0)


def test_desired_rotation_is_proper_with_third_column_along_alpha():
    rng = np.random.default_rng(5)
    traj = make_trajectory('chapter3')
    for k in range(50):
        ref = traj.sample(rng.uniform(0, 200))
        alpha = np.array([rng.normal(0, 3), rng.normal(0, 3), rng.uniform(2, 15)])
        b2d, b3d = heading_jets(ref)
        a = ArrayJet(alpha)
        R = desired_rotation(a / anorm(a), b2d, b3d).v
        assert np.allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)
        assert np.allclose(R[:, 2], alpha / np.linalg.norm(alpha), atol=1e-12)
        # the heading column lies in the plane of b2d and b3d, as (3.22) builds it
        assert abs(np.linalg.det(np.column_stack([R[:, 1], b2d.v, b3d.v]))) < 1e-12


def test_omega_d_matches_the_quaternion_form_and_finite_differences():
    traj = make_trajectory('chapter3')

    def rot(t):
        alpha = ArrayJet([math.sin(t), 0.5 * math.cos(2 * t), 9.0 + math.sin(3 * t)],
                         [math.cos(t), -math.sin(2 * t), 3 * math.cos(3 * t)],
                         [-math.sin(t), -2 * math.cos(2 * t), -9 * math.sin(3 * t)])
        b2d, b3d = heading_jets(traj.sample(t))
        return desired_rotation(alpha / anorm(alpha), b2d, b3d)
    t, h = 1.3, 1e-5
    Rj = rot(t)
    wd, wd1 = body_rate_jet(Rj)
    q0 = rot_to_quat(Rj.v)
    qp, qm = rot_to_quat(rot(t + h).v, q0), rot_to_quat(rot(t - h).v, q0)
    qdot = (qp - qm) / (2 * h)
    assert np.allclose(wd, 2.0 * quat_rate_matrix(q0).T @ qdot, atol=1e-7)   # (3.25)
    wp, _ = body_rate_jet(rot(t + h))
    wm, _ = body_rate_jet(rot(t - h))
    assert np.allclose(wd1, (wp - wm) / (2 * h), atol=1e-6)


def test_quaternion_exponential_step_is_exact_for_constant_rate():
    q = yaw_quat(0.3)
    nu = np.array([0.0, 0.0, 2.0])
    q1 = quat_exp_step(q, nu, 0.25)
    assert np.allclose(q1, yaw_quat(0.8), atol=1e-12)
    assert np.linalg.norm(q1) == pytest.approx(1.0, abs=1e-15)


def _ref_state(t=0.0):
    traj = make_trajectory('chapter3')
    ref = traj.sample(t)
    return traj, ref, QuadState(p=ref.p + np.array([0.3, -0.2, 0.1]), v=ref.v.copy(),
                                q=yaw_quat(ref.psi + 0.1))


def test_thrust_condition_and_lemma_1_are_enforced():
    with pytest.raises(ValueError, match=r'm1 \+ m2 = 8 cannot keep f <= thrust_max_n = 12'):
        SaturatedAdaptiveController(SaturatedParams(m1=4.0, m2=4.0))
    SaturatedAdaptiveController(SaturatedParams(m1=0.45, m2=0.45))       # 0.9 < 0.964
    with pytest.raises(ValueError, match='Lemma 1'):
        RobustAdaptiveController(AdaptiveParams(m1=5.0, m2=5.0))
    with pytest.raises(ValueError, match='mass_min_kg must be below'):
        RobustAdaptiveController(AdaptiveParams(mass_min_kg=1.2))
    with pytest.raises(ValueError, match='controller must be one of'):
        build_from_dict({'controller': 'pid'})


def test_factory_reads_the_namespaced_gains():
    c = build_from_dict({'controller': 'saturated_robust_adaptive', 'saturated.k5': 2.5,
                         'torque_max_nm': 0.04, 'mass_kg': 0.9})
    assert isinstance(c, SaturatedAdaptiveController)
    assert c.params.k5 == 2.5 and c.params.torque_max_nm == 0.04
    assert c.beta == pytest.approx(1 / 0.9)
    r = build_from_dict({'controller': 'robust_adaptive', 'robust_adaptive.k3': 3.0})
    assert r.params.k3 == 3.0 and isinstance(r, RobustAdaptiveController)


def test_projection_never_increases_the_estimation_error_term():
    """Property of (3.14) that the proofs use: (x* - x)(Proj(rate) - rate) >= 0 on the set."""
    rng = np.random.default_rng(3)
    lo, hi = 1.0, 1.0 / 0.7
    x = np.concatenate([rng.uniform(lo, hi, 2000), np.full(500, lo), np.full(500, hi)])
    rate = rng.normal(0.0, 10.0, x.shape)
    true = rng.uniform(lo, hi, x.shape)
    pr = projection(x, rate, lo, hi)
    assert np.all((true - x) * (pr - rate) >= 0.0)
    assert np.all(np.abs(pr) <= np.abs(rate))                  # never amplifies
    inside = (x > lo) & (x < hi)
    assert np.array_equal(pr[inside], rate[inside])            # the law itself inside
    out = ((x <= lo) & (rate < 0)) | ((x >= hi) & (rate > 0))
    assert out.any() and np.all(pr[out] == 0.0)                # cut only when leaving
    # one Euler step of a projected law stays in the set
    assert np.all((project_step(x, pr, 0.05, lo, hi) >= lo)
                  & (project_step(x, pr, 0.05, lo, hi) <= hi))


@pytest.mark.parametrize('cls', [RobustAdaptiveController, SaturatedAdaptiveController])
def test_quaternion_error_follows_a_known_attitude_offset(cls):
    """q~ = q_d^-1 (x) q: an attitude rotated by a about body x from q_d gives [cos, sin, 0, 0]."""
    _, ref, state = _ref_state(5.0)
    c = cls()
    c.compute(5.0, state, ref)
    qd = c.qd_prev.copy()
    if cls is SaturatedAdaptiveController:
        qd = quat_mul(c.q_a, qd)                 # the vehicle tracks R_a R_d
    for a in (0.0, 0.3, -1.1):
        c.reset()
        off = np.array([math.cos(a / 2), math.sin(a / 2), 0.0, 0.0])
        out = c.compute(5.0, QuadState(state.p, state.v, quat_mul(qd, off), np.zeros(3)), ref)
        assert np.allclose(out.info['q_err'], off, atol=1e-9), (a, out.info['q_err'])


def test_saturated_thrust_stays_below_its_corrected_bound_without_the_clamp():
    """The thrust |alpha| <= (3.20) corrected for any state: the clamp never has to act."""
    traj, ref, state = _ref_state(2.0)
    c = SaturatedAdaptiveController()
    bound = c.params.bound()
    assert bound <= c.params.thrust_max_n
    rng = np.random.default_rng(1)
    for k in range(300):
        s = QuadState(state.p + rng.normal(0, 20, 3), state.v + rng.normal(0, 10, 3),
                      quat_mul(state.q, quat_conj(yaw_quat(rng.normal(0, 0.5)))),
                      rng.normal(0, 1, 3))
        out = c.compute(2.0 + 0.01 * k, s, traj.sample(2.0 + 0.01 * k))
        assert 0.0 < out.thrust <= bound + 1e-9 and 'thrust_max' not in out.limits
