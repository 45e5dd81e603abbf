"""
The native model against MuJoCo: the same open-loop wrenches, the same step and integrator.

Ten seconds at 1 kHz of varied wrenches (hover, climbs, torques that tumble the vehicle through
large attitudes, the thrust cut) with disturbances on, through :func:`quad_sim.dynamics.rk4_step`
and through MuJoCo (:mod:`quad_sim.mujoco_engine`): positions within 1e-9 m, attitudes within
1e-9 rad, every step. And the simulator core with ``physics: mujoco`` (held commands, the
failsafe, disturbances) gives the native core's states.
"""

import numpy as np
import pytest

from quad_core.rotations import quat_to_rot
from quad_core.state import QuadState
from quad_sim.dynamics import QuadSimulator, VehicleParams, rk4_step
from quad_sim.mujoco_engine import MujocoEngine, mjcf, physical_inertia
from quad_sim.params import simulator_from_params
from quad_core.config import ConfigError

pytest.importorskip('mujoco')

DT = 0.001
#: the Chapter 2 vehicle, and the Chapter 3/4 one made physical (its Jz above Jx + Jy)
VEHICLES = {'chapter2': (3.5, (0.13, 0.13, 0.13)),
            'chapter3': (0.85, physical_inertia((0.04856, 0.04856, 0.09801))[0])}


def _wrenches(mass, rng, n):
    """Piecewise-constant inputs, 50 ms each: hover, climb, fall, and torques that tumble."""
    out = []
    for k in range(n):
        phase = (k // 50) % 5
        f = mass * 9.81 * (0.0 if phase == 4 else 1.0 + 0.5 * rng.uniform(-1, 1))
        scale = 0.5 if phase == 3 else 0.02
        out.append((f, scale * rng.uniform(-1, 1, 3)))
    return out


def _angle(q1, q2):
    """Rotation angle between two attitudes (rad; from the quaternions, exact near 0)."""
    w1, v1, w2, v2 = q1[0], np.asarray(q1[1:]), q2[0], np.asarray(q2[1:])
    v = w1 * v2 - w2 * v1 - np.cross(v1, v2)       # the vector part of conj(q1) q2
    return float(2.0 * np.arcsin(min(1.0, np.linalg.norm(v))))


@pytest.mark.parametrize('vehicle', sorted(VEHICLES))
def test_open_loop_wrenches_agree_with_mujoco(vehicle):
    mass, inertia = VEHICLES[vehicle]
    rng = np.random.default_rng(7)
    engine = MujocoEngine(mass, inertia, DT)
    x_nat = QuadState(p=[0.0, 0.0, 1.0]).to_vector()
    x_mj = x_nat.copy()
    worst_p = worst_q = 0.0
    tilt = 0.0
    inputs = _wrenches(mass, rng, 200)
    for k in range(10000):
        f, tau = inputs[k // 50]
        d1, d2 = 0.05 * rng.uniform(-1, 1, 3), 0.01 * rng.uniform(-1, 1, 3)
        x_nat = rk4_step(x_nat, DT, f, tau, mass, inertia, d1, d2)
        x_mj = engine.step(x_mj, f, tau, d1, d2)
        worst_p = max(worst_p, float(np.abs(x_nat[0:3] - x_mj[0:3]).max()))
        worst_q = max(worst_q, _angle(x_nat[6:10], x_mj[6:10]))
        tilt = max(tilt, float(np.arccos(np.clip(quat_to_rot(x_nat[6:10])[2, 2], -1, 1))))
    assert tilt > np.radians(60.0)            # the inputs tumbled it: large attitudes
    assert worst_p < 1e-9 and worst_q < 1e-9, (worst_p, worst_q)
    assert np.abs(x_nat[10:13] - x_mj[10:13]).max() < 1e-9


def test_the_simulator_flies_the_same_states_on_mujoco():
    """Held commands, a gap that brings the failsafe, white disturbances: native == MuJoCo."""
    mass, inertia = VEHICLES['chapter3']
    sims = [QuadSimulator(VehicleParams(mass, inertia, 30.0, 2.0), QuadState(p=[0, 0, 1]),
                          d1_bound=0.05, d2_bound=0.01, seed=3, physics=physics)
            for physics in ('native', 'mujoco')]
    for k in range(300):
        t_ns = k * 10_000_000
        if k < 150 or k > 250:            # (no commands in between: the failsafe holds)
            for s in sims:
                s.set_command(mass * 9.81 + 0.3 * np.sin(0.1 * k), [0.01, -0.005, 0.002],
                              t_ns)
        for s in sims:
            s.advance_to(t_ns + 10_000_000)
        assert sims[0].mode == sims[1].mode
        assert np.abs(sims[0].x - sims[1].x).max() < 1e-9, k


def test_an_unphysical_inertia_is_made_physical_and_the_rest_is_refused():
    j, changed = physical_inertia((0.04856, 0.04856, 0.09801))
    assert changed and abs(j[0] + j[1] - j[2]) < 1e-15 and j[2] == 0.09801
    assert physical_inertia((0.13, 0.13, 0.13)) == ((0.13, 0.13, 0.13), False)
    assert 'diaginertia="0.049005' in mjcf(0.85, j, 0.001)
    # the Chapter 3/4 vehicle as a sim_node is accepted on MuJoCo, with J made physical
    sim = simulator_from_params({'physics': 'mujoco', 'mass_kg': 0.85,
                                 'inertia_kgm2': [0.04856, 0.04856, 0.09801]})
    assert sim.engine.inertia_changed and sim.engine.inertia == j
    with pytest.raises(ConfigError) as e:
        simulator_from_params({'physics': 'bullet'})
    assert 'physics' in str(e.value)


def test_a_vehicle_that_falls_lands_on_the_ground_plane_and_the_native_one_does_not():
    """
    With a ground at z = 0 MuJoCo stops a vehicle dropped from 2 m; no ground, no change.

    Motors off from 2 m (a Crazyflie's sphere, 6.3 cm): after 3 s it rests with its centre at
    the ground's z (within MuJoCo's contact softness, a few mm), not moving; without a ground
    it falls as the native model does, 1/2 g t^2 below its start.
    """
    x0 = QuadState(p=[0.0, 0.0, 2.0]).to_vector()
    steps = 3000
    ground = MujocoEngine(0.027, (2.3951e-5, 2.3951e-5, 3.2347e-5), 1e-3, ground_z=0.0,
                          radius=0.063)
    free = MujocoEngine(0.027, (2.3951e-5, 2.3951e-5, 3.2347e-5), 1e-3)
    landed = ground.step(x0, 0.0, np.zeros(3), np.zeros(3), np.zeros(3), steps)
    fell = free.step(x0, 0.0, np.zeros(3), np.zeros(3), np.zeros(3), steps)
    assert abs(landed[2]) < 0.005 and np.linalg.norm(landed[3:6]) < 0.01
    native = rk4_step(x0, 1e-3, 0.0, np.zeros(3), 0.027, np.array([2.3951e-5, 2.3951e-5,
                      3.2347e-5]), np.zeros(3), np.zeros(3), steps)
    assert fell[2] == pytest.approx(2.0 - 0.5 * 9.81 * 3.0 ** 2, abs=1e-6)
    assert np.max(np.abs(fell - native)) < 1e-9
    # (the simulator's parameters: ground only under MuJoCo, the vehicle file's radius)
    sim = simulator_from_params({'physics': 'mujoco', 'vehicle': 'crazyflie2', 'ground': True,
                                 'ground_z_m': -1.0})
    assert 'pos="0 0 -1.063"' in mjcf(0.027, (1, 1, 1), 1e-3, -1.0, 0.063)
    assert sim.engine.model.ngeom == 2
