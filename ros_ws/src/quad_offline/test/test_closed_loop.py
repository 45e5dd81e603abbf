"""
Closed loops offline: the controller cores flying the simulator core in lock-step.

These need the simulator (quad_sim) and a controller (quad_control) together, so they live
here, above both, not in either package.
"""

import math

import numpy as np
import pytest

from quad_control.adaptive import (AdaptiveParams, RobustAdaptiveController,
                                   SaturatedAdaptiveController, SaturatedParams)
from quad_control.lqr import LqrParams, LqrTrackingController
from quad_core.rotations import euler_to_rot, rot_to_quat, yaw_quat
from quad_core.state import QuadState
from quad_core.trajectories import make_trajectory
from quad_offline.lockstep import run_lockstep
from quad_sim.dynamics import QuadSimulator, VehicleParams

TRUE_J = (0.04856, 0.04856, 0.09801)


def _ref_state(t=0.0):
    traj = make_trajectory('chapter3')
    ref = traj.sample(t)
    return traj, ref, QuadState(p=ref.p + np.array([0.3, -0.2, 0.1]), v=ref.v.copy(),
                                q=yaw_quat(ref.psi + 0.1))


def _fly(traj, initial, duration, params=None, vehicle=None):
    sim = QuadSimulator(vehicle or VehicleParams(), initial)
    return run_lockstep(sim, LqrTrackingController(params), traj, duration, 100.0)


def test_tilt_limit_keeps_pitch_away_from_singularity():
    init = QuadState(p=np.array([30.0, 0.0, 1.0]))
    p = LqrParams(max_tilt_rad=0.5)
    tilts = []
    sim = QuadSimulator(VehicleParams(), init)
    run_lockstep(sim, LqrTrackingController(p), make_trajectory('hover'), 30.0, 100.0,
                 on_step=lambda t, s, r, o: tilts.append(
                     (math.acos(np.clip(1 - 2 * (s.q[1] ** 2 + s.q[2] ** 2), -1, 1)),
                      bool(o.limits))))
    tilts = np.array(tilts)
    assert tilts[:, 1].any()                    # the limit was active
    assert tilts[:, 0].max() < 0.5 + 0.1        # and respected (small transient overshoot)
    assert np.linalg.norm(sim.state.p - [0.0, 0.0, 1.0]) < 0.05


def _mu_dot_error(controller):
    traj, _, init = _ref_state()
    sim = QuadSimulator(VehicleParams(0.85, TRUE_J, 1e3, 1e3), init, 10000.0)
    infos = []
    # 0.4 s at 10 kHz (a slow test: 4000 steps of a Chapter 3 core), compared over [0.2, 0.38] s
    run_lockstep(sim, controller, traj, 0.4, 10000.0,
                 on_step=lambda t, s, r, o: infos.append(o.info))
    mu = np.array([i['mu'] for i in infos])
    mu_dot = np.array([i['mu_dot'] for i in infos])
    fd = (mu[2:] - mu[:-2]) / 2e-4
    k = slice(2000, 3800)
    scale = np.abs(mu_dot[1:-1][k]).max()
    assert scale > 1e-3
    return np.abs(fd[k] - mu_dot[1:-1][k]).max() / scale


@pytest.mark.slow
@pytest.mark.parametrize('case,bound', [
    ('3.1 exact parameters, no adaptation', 0.02),
    ('3.1 off-nominal inertia, adapting', 0.01),
    ('3.2 unsaturated, adapting, with the auxiliary chain', 1e-3),
])
def test_mu_dot_matches_the_closed_loop_derivative(case, bound):
    """
    The mu' of (3.34), (3.50) is the derivative of mu along the flight (finite differences).

    Slow: 4000 steps of a Chapter 3 core at 10 kHz (finite differences need the fine step).
    """
    off = (0.06, 0.06, 0.08)
    controller = {
        '3.1 exact parameters, no adaptation': lambda: RobustAdaptiveController(
            AdaptiveParams(inertia_kgm2=TRUE_J, gamma1=1e-9, gamma2=1e-9)),
        '3.1 off-nominal inertia, adapting': lambda: RobustAdaptiveController(
            AdaptiveParams(inertia_kgm2=off)),
        # with the torque bound out of reach the deficit tau - tau_d is 0, so the chain's
        # omega_a' = -k4 omega_a is exact (docs/theory.md, Chapter 3: the algebraic loop)
        '3.2 unsaturated, adapting, with the auxiliary chain': lambda: (
            SaturatedAdaptiveController(SaturatedParams(inertia_kgm2=off, torque_max_nm=10.0))),
    }[case]()
    assert _mu_dot_error(controller) < bound


@pytest.mark.slow
@pytest.mark.parametrize('cls', [RobustAdaptiveController, SaturatedAdaptiveController])
def test_closed_loop_converges_with_exact_parameters(cls):
    """
    With exact parameters the tracking error decays exponentially.

    Slow: 30 s of a Chapter 3 core at 100 Hz. (Over 60 s it reaches 1.2 mm and 5.6 mm; the
    decay is what the theorem gives, so 30 s and its rate tell as much.)
    """
    traj, _, init = _ref_state()
    sim = QuadSimulator(VehicleParams(0.85, TRUE_J, 1e3, 1e3), init, 1000.0)
    params = (AdaptiveParams if cls is RobustAdaptiveController else SaturatedParams)(
        mass_kg=0.85, inertia_kgm2=TRUE_J)
    log = run_lockstep(sim, cls(params), traj, 30.0, 100.0)
    err = np.linalg.norm(log['p'] - log['pd'], axis=1)
    e10, e20, e30 = err[1000], err[2000], err[-1]
    assert err[0] > 0.3 and e30 < err[0] / 6.0        # (measured: / 17 and / 8)
    # (measured: 0.39 per 10 s robust adaptive, 0.49 saturated)
    assert e20 < 0.6 * e10 and e30 < 0.6 * e20
    assert err[1000:].max() <= e10 * 1.05
    assert np.all(log['thrust'] > 0.0)


def test_closed_loop_converges_to_hover():
    init = QuadState(p=np.array([1.0, -1.0, 0.0]), q=rot_to_quat(euler_to_rot(0.2, -0.1, 0.5)))
    log = _fly(make_trajectory('hover'), init, 15.0)
    err = np.linalg.norm(log['p'] - log['pd'], axis=1)
    assert err[0] > 1.0 and err[-1] < 1e-4
    assert abs(log['psi'][-1]) < 1e-4


def test_lqr_feed_forward_derivatives_match_finite_differences_along_a_flight():
    """The analytic alpha' and alpha'' of the Chapter 2 law are the flight's derivatives."""
    traj = make_trajectory('chapter2')
    sim = QuadSimulator(VehicleParams(), QuadState(p=np.array([0.3, -0.2, 0.4])), 10000.0)
    infos = []
    run_lockstep(sim, LqrTrackingController(), traj, 2.0, 10000.0,
                 on_step=lambda t, s, r, o: infos.append(o.info))
    a = np.array([i['alpha'] for i in infos])
    a1 = np.array([i['alpha_d1'] for i in infos])
    a2 = np.array([i['alpha_d2'] for i in infos])
    h = 1e-4
    k = slice(5000, 19000)                      # after the first transient, no limit active
    fd1 = (a[2:] - a[:-2]) / (2 * h)
    fd2 = (a1[2:] - a1[:-2]) / (2 * h)
    assert np.abs(fd1[k] - a1[1:-1][k]).max() < 1e-3 * np.abs(a1[1:-1][k]).max()
    assert np.abs(fd2[k] - a2[1:-1][k]).max() < 1e-2 * np.abs(a2[1:-1][k]).max()
