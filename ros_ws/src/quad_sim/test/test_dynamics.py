"""The simulator core against closed forms and invariants."""

import math
import os

import numpy as np
import pytest

from quad_core import kernels
from quad_core.rotations import quat_to_rot
from quad_core.state import GRAVITY, QuadState
from quad_sim.dynamics import (DisturbanceParams, FailsafeParams, QuadSimulator, VehicleParams,
                               rk4_step)
from quad_sim.params import simulator_from_params

J = np.array([0.13, 0.2, 0.31])


def _sim(**kw):
    return QuadSimulator(VehicleParams(mass_kg=3.5, inertia_kgm2=tuple(J)),
                         QuadState(p=np.array([1.0, 2.0, 3.0])), **kw)


def test_hover_holds_position():
    sim = _sim()
    for k in range(1000):
        sim.set_command(3.5 * GRAVITY, np.zeros(3), sim.t_ns)
        sim.advance_to(sim.t_ns + 10_000_000)
    assert sim.t == pytest.approx(10.0)
    assert np.allclose(sim.state.p, [1.0, 2.0, 3.0], atol=1e-9)
    assert np.allclose(sim.state.v, 0.0, atol=1e-9)


def test_free_fall():
    sim = _sim(failsafe=FailsafeParams(command_timeout_s=100.0, motor_cutoff_s=100.0))
    sim.set_command(0.0, np.zeros(3), 0)
    sim.advance_to(2_000_000_000)
    assert sim.state.p[2] == pytest.approx(3.0 - 0.5 * GRAVITY * 4.0, abs=1e-9)
    assert sim.state.v[2] == pytest.approx(-GRAVITY * 2.0, abs=1e-9)


def _tumble(dt, t_end, w0=(1.0, 0.3, -0.7)):
    x = QuadState(w=np.array(w0)).to_vector()
    z = np.zeros(3)
    for _ in range(int(round(t_end / dt))):
        x = rk4_step(x, dt, 0.0, z, 1.0, J, z, z)
    return x


def _invariants(x):
    R = quat_to_rot(x[6:10])
    w = x[10:13]
    return R @ (J * w), 0.5 * float(w @ (J * w))


def test_torque_free_tumbling_conserves_momentum_and_energy():
    x0 = QuadState(w=np.array([1.0, 0.3, -0.7])).to_vector()
    h0, e0 = _invariants(x0)
    h1, e1 = _invariants(_tumble(1e-3, 10.0))
    assert np.linalg.norm(h1 - h0) / np.linalg.norm(h0) < 1e-6
    assert abs(e1 - e0) / e0 < 1e-6


def test_rk4_fourth_order():
    ref = _tumble(1e-4, 2.0, w0=(3.0, 1.0, -2.0))
    e1 = np.linalg.norm(_tumble(4e-2, 2.0, w0=(3.0, 1.0, -2.0)) - ref)
    e2 = np.linalg.norm(_tumble(2e-2, 2.0, w0=(3.0, 1.0, -2.0)) - ref)
    assert 12.0 < e1 / e2 < 20.0


def test_command_validation_and_counters():
    sim = _sim()
    assert sim.set_command(10.0, [0.0, 0.0, 0.1], 0)
    assert not sim.set_command(float('nan'), [0.0, 0.0, 0.0], 0)
    assert not sim.set_command(1.0, [0.0, float('inf'), 0.0], 0)
    assert sim.cmd_thrust == 10.0  # the held command survives a rejected one
    assert sim.set_command(-5.0, [0.0, 0.0, 0.0], 0)
    assert sim.cmd_thrust == 0.0
    assert sim.set_command(1e6, [0.0, 0.0, 1e3], 0)
    assert sim.cmd_thrust == 200.0 and sim.cmd_tau[2] == 20.0
    s = sim.stats
    assert (s.accepted, s.rejected_nonfinite, s.clamped_negative_thrust, s.clamped_limit) == \
        (3, 2, 1, 1)
    sim.advance_to(1_000_000_000)
    assert np.all(np.isfinite(sim.x))


def test_failsafe_stages():
    sim = _sim(failsafe=FailsafeParams(command_timeout_s=0.5, motor_cutoff_s=2.0))
    sim.set_command(3.5 * GRAVITY + 3.5, np.zeros(3), 0)   # climbs at 1 m/s^2
    sim.advance_to(400_000_000)
    assert sim.mode == 'command'
    sim.advance_to(1_000_000_000)
    assert sim.mode == 'failsafe_hold'
    f, _ = sim.effective_input()
    assert f == pytest.approx(3.5 * GRAVITY)
    v_hold = sim.state.v[2]
    sim.advance_to(2_000_000_000)
    assert sim.state.v[2] == pytest.approx(v_hold, abs=1e-9)   # hold: no more acceleration
    sim.advance_to(3_000_000_000)
    assert sim.mode == 'motors_off'
    assert sim.state.v[2] < v_hold - 0.9 * GRAVITY * 0.9


def test_a_pause_keeps_the_state_and_the_command_age_and_then_flies_on_as_before():
    a = _sim(failsafe=FailsafeParams(command_timeout_s=0.5, motor_cutoff_s=2.0))
    b = _sim(failsafe=FailsafeParams(command_timeout_s=0.5, motor_cutoff_s=2.0))
    for sim in (a, b):
        sim.set_command(3.5 * GRAVITY + 3.5, np.zeros(3), 0)
        sim.advance_to(300_000_000)
    x = b.x.copy()
    assert b.pause(2_500_000_400) == 2_500_000_000       # whole physics steps only
    assert np.array_equal(b.x, x) and b.t_ns == 2_800_000_000
    b.advance_to(3_000_000_000)
    a.advance_to(500_000_000)
    assert b.mode == 'command' and np.allclose(a.x, b.x, rtol=0, atol=1e-12)
    b.advance_to(3_400_000_000)                          # 0.6 s without a command since
    assert b.mode == 'failsafe_hold'


def test_disturbances_bounded_and_seeded():
    a, b = _sim(d1_bound=0.05, d2_bound=0.05, seed=3), _sim(d1_bound=0.05, d2_bound=0.05, seed=3)
    seen = []
    for sim in (a, b):
        sim.set_command(3.5 * GRAVITY, np.zeros(3), 0)
    for _ in range(200):
        a.step()
        b.step()
        seen.append(np.concatenate([a.last_d1, a.last_d2]))
    seen = np.array(seen)
    assert np.all(np.abs(seen) <= 0.05) and seen.std() > 0.01
    assert np.array_equal(a.x, b.x)


def test_bad_physics_rate():
    with pytest.raises(ValueError, match='physics_rate_hz'):
        _sim(physics_rate_hz=3.0)
    assert math.isfinite(_sim(physics_rate_hz=500.0).dt)


def test_older_command_is_ignored():
    sim = _sim()
    assert sim.set_command(10.0, np.zeros(3), 2_000_000)
    assert not sim.set_command(20.0, np.zeros(3), 1_000_000)   # replayed history
    assert sim.cmd_thrust == 10.0 and sim.stats.ignored_old == 1
    assert sim.set_command(30.0, np.zeros(3), 2_000_000)       # same stamp: replaces


@pytest.mark.parametrize('profile', ['constant', 'sinusoid', 'step', 'white'])
def test_disturbance_profiles_stay_at_or_inside_their_bounds(profile):
    dist = DisturbanceParams(profile, frequency_hz=0.5, step_time_s=0.2)
    sim = QuadSimulator(VehicleParams(), QuadState(), 1000.0, 0.05, 0.02, seed=3,
                        disturbance=dist)
    sim.set_command(3.5 * 9.81, np.zeros(3), 0)
    seen = []
    for _ in range(1000):
        t = sim.t
        sim.step()
        seen.append((t, sim.last_d1.copy(), sim.last_d2.copy()))
    d1 = np.array([s[1] for s in seen])
    d2 = np.array([s[2] for s in seen])
    assert np.abs(d1).max() <= 0.05 + 1e-15 and np.abs(d2).max() <= 0.02 + 1e-15
    t = np.array([s[0] for s in seen])
    if profile == 'constant':
        assert np.all(d1 == 0.05) and np.all(d2 == 0.02)
    elif profile == 'step':
        assert np.all(d1[t < 0.2] == 0.0) and np.all(d1[t >= 0.2] == 0.05)
    elif profile == 'sinusoid':
        want = 0.05 * np.sin(2 * np.pi * 0.5 * t[:, None] + np.arange(3) * np.pi / 3)
        assert np.allclose(d1, want, atol=1e-15)
        assert np.allclose(d2[:, 0], 0.02 * np.sin(2 * np.pi * 0.5 * t + np.pi), atol=1e-15)
    else:
        assert abs(d1.mean()) < 0.005 and d1.std() > 0.02      # uniform in [-D, D]


def test_unknown_disturbance_profile_is_refused():
    with pytest.raises(ValueError, match='disturbance_profile'):
        QuadSimulator(VehicleParams(), QuadState(), disturbance=DisturbanceParams('pink'))


def test_thrust_acts_along_the_tilted_body_axis():
    """With roll phi held (no rates, no torque), v' = (f/m) R e3 - g e3 exactly."""
    phi, m = 0.3, 3.5
    sim = simulator_from_params({'mass_kg': m, 'initial_roll_pitch_rad': [phi, 0.0],
                                 'initial_yaw_rad': 0.4})
    R = quat_to_rot(sim.state.q)
    f = m * GRAVITY / math.cos(phi)
    sim.set_command(f, np.zeros(3), 0)
    sim.advance_to(100_000_000)                 # 0.1 s
    want = (f / m * R[:, 2] - np.array([0.0, 0.0, GRAVITY])) * 0.1
    assert np.allclose(sim.state.v, want, atol=1e-12)
    assert abs(sim.state.v[2]) < 1e-12          # f cos(phi) = m g: no vertical motion
    horiz = np.hypot(*sim.state.v[:2])
    assert horiz == pytest.approx(GRAVITY * math.tan(phi) * 0.1, rel=1e-12)
    assert np.allclose(quat_to_rot(sim.state.q), R, atol=1e-12)   # attitude held


def test_rk4_kernel_is_built_and_equals_its_interpreted_source_to_the_bit():
    """The compiled kernel and the same file interpreted give the same state, bit for bit."""
    compiled = kernels.load('quad_sim.rk4_kernel', 'compiled')
    source = kernels.load('quad_sim.rk4_kernel', 'python')
    assert compiled.COMPILED or os.environ.get(kernels.ENV) == 'python', \
        'the kernel quad_sim.rk4_kernel was not compiled (colcon build, with Cython)'
    assert not source.COMPILED
    rng = np.random.default_rng(7)
    for k in range(2000):
        x = rng.normal(size=13)
        x[6:10] /= np.linalg.norm(x[6:10])
        args = (1e-3, rng.uniform(0.0, 30.0), *rng.normal(size=3), rng.uniform(0.3, 3.0),
                *rng.uniform(0.01, 0.2, 3), *(0.5 * rng.normal(size=3)),
                *(0.05 * rng.normal(size=3)), GRAVITY, 1 + k % 3)
        out = compiled.rk4(x, *args)
        assert out == source.rk4(x, *args)
        got = rk4_step(x, args[0], args[1], args[2:5], args[5], args[6:9], args[9:12],
                       args[12:15], steps=args[16])          # (the simulator's step)
        assert got.tolist() == out
    for kernel in (compiled, source):
        with pytest.raises(ValueError, match='13 elements'):
            kernel.rk4([0.0] * 12, *args)


@pytest.mark.parametrize('t_cmd_ns,targets', [
    (0, [10_000_000, 20_000_000, 505_000_000, 530_000_000]),      # across the timeout
    (3_000_000, [13_000_000, 13_500_000, 3_513_000_000])])         # partial step, cut-off
def test_advance_to_in_one_call_equals_step_by_step(t_cmd_ns, targets):
    fast, slow = _sim(), _sim()
    w = np.array([0.2, -0.1, 0.05])
    for sim in (fast, slow):
        sim.x[10:13] = w
        sim.set_command(3.5 * GRAVITY + 1.0, np.array([0.01, -0.02, 0.003]), t_cmd_ns)
    for t_ns in targets:
        n = fast.advance_to(t_ns)
        k = 0
        while slow.t_ns + slow.dt_ns <= t_ns:
            slow.step()
            k += 1
        assert n == k and fast.t_ns == slow.t_ns and fast.mode == slow.mode
        assert np.array_equal(fast.x, slow.x)
