"""
6-DOF rigid-body quadrotor model and fixed-step RK4 integrator (no ROS imports).

Model (thesis 2.2-2.5 with 3.1-3.4; docs/theory.md, Model)::

    p' = v
    v' = -g e3 + (f / m) R e3 + d1
    q' = 1/2 q (x) (0, w)             (R = R(q), body to world)
    J w' = -w x (J w) + tau + d2

The attitude state is a unit quaternion (scalar first), renormalised after every step. The
bounded disturbances d1 (m/s^2) and d2 (N m) follow a profile (:class:`DisturbanceParams`),
evaluated once per physics step: ``white`` draws them uniformly in [-D, D] per component from a
seeded generator, so a run is reproducible bit for bit; ``constant`` holds the worst case +D on
every component; ``sinusoid`` is D sin(2 pi f t + k pi / 3) on component k; ``step`` is 0 until
a given time, then +D.
"""

import math
from dataclasses import dataclass

import numpy as np

from quad_core import kernels
from quad_core.rotations import quat_to_rot
from quad_core.state import GRAVITY, QuadState
from quad_core.vehicles import DEFAULT_VEHICLE, load_vehicle

from .mujoco_engine import PHYSICS, MujocoEngine

#: the model's RK4 kernel (compiled when built)
_kernel = kernels.load('quad_sim.rk4_kernel')

__all__ = ['GRAVITY', 'QuadState', 'QuadSimulator', 'VehicleParams', 'FailsafeParams',
           'DisturbanceParams', 'DISTURBANCE_PROFILES', 'PHYSICS_RATE_HZ', 'CommandStats',
           'rk4_step']

#: the disturbance profiles (:class:`DisturbanceParams`)
DISTURBANCE_PROFILES = ('white', 'constant', 'sinusoid', 'step')

#: the RK4 rate of the simulator (Hz), its ``physics_rate_hz`` default
PHYSICS_RATE_HZ = 1000.0


#: the default vehicle's numbers (quad_core/vehicles/thesis_ch2.yaml, their one home)
_DEFAULT_VEHICLE = load_vehicle(DEFAULT_VEHICLE)


@dataclass
class VehicleParams:
    """
    True physical parameters of one simulated vehicle (defaults: the Chapter 2 vehicle's file).

    :param mass_kg: mass.
    :param inertia_kgm2: diagonal of the inertia matrix.
    :param max_thrust_n: largest thrust the rotors can make; larger commands are clamped.
    :param max_torque_nm: largest absolute body torque per axis; larger ones are clamped.
    """

    mass_kg: float = _DEFAULT_VEHICLE['mass_kg']
    inertia_kgm2: tuple = _DEFAULT_VEHICLE['inertia_kgm2']
    max_thrust_n: float = _DEFAULT_VEHICLE['max_thrust_n']
    max_torque_nm: float = _DEFAULT_VEHICLE['max_torque_nm']


@dataclass
class FailsafeParams:
    """
    What the vehicle does when commands stop arriving.

    While the newest valid command is younger than ``command_timeout_s`` it is held (zero-order
    hold). After that the on-board failsafe holds thrust ``m g`` with zero-mean rate damping
    ``tau = -rate_damping * J w`` (levels the rates, roughly holds altitude). After
    ``motor_cutoff_s`` without a command the motors stop (``f = 0, tau = 0``). Before the
    first command the failsafe applies as well.

    :param command_timeout_s: command age after which the failsafe takes over.
    :param motor_cutoff_s: command age after which the motors stop.
    :param rate_damping: rate-damping gain in 1/s.
    """

    command_timeout_s: float = 0.5
    motor_cutoff_s: float = 3.0
    rate_damping: float = 5.0


@dataclass
class DisturbanceParams:
    """
    How the bounded disturbances d1, d2 evolve (their bounds are the simulator's D1, D2).

    :param profile: one of :data:`DISTURBANCE_PROFILES`.
    :param frequency_hz: frequency of ``sinusoid``.
    :param step_time_s: time at which ``step`` switches on.
    """

    profile: str = 'white'
    frequency_hz: float = 0.05
    step_time_s: float = 10.0

    def validate(self):
        """Raise ValueError naming a bad field."""
        if self.profile not in DISTURBANCE_PROFILES:
            raise ValueError('disturbance_profile must be one of %s (got %r)'
                             % (', '.join(DISTURBANCE_PROFILES), self.profile))
        if not self.frequency_hz >= 0.0:
            raise ValueError('disturbance_frequency_hz must be >= 0 (got %r)'
                             % (self.frequency_hz,))

    def unit(self, t, rng):
        """
        Return the six components (d1, then d2) divided by their bounds, at time ``t``.

        :param t: time (s) at the start of the physics step.
        :param rng: the simulator's seeded generator (``white`` only).
        :returns: numpy array (6,), each in [-1, 1].
        """
        if self.profile == 'white':
            return rng.uniform(-1.0, 1.0, 6)
        if self.profile == 'constant':
            return np.ones(6)
        if self.profile == 'sinusoid':
            return np.sin(2.0 * math.pi * self.frequency_hz * t + np.arange(6) * math.pi / 3.0)
        return np.ones(6) if t >= self.step_time_s else np.zeros(6)


@dataclass
class CommandStats:
    """
    Counters of command handling.

    :param accepted: commands accepted.
    :param rejected_nonfinite: commands with NaN or inf, rejected and not applied.
    :param clamped_negative_thrust: commands with negative thrust, clamped to 0.
    :param clamped_limit: commands beyond the vehicle's thrust or torque limits, clamped.
    :param ignored_old: commands stamped before the held one, ignored.
    """

    accepted: int = 0
    rejected_nonfinite: int = 0
    clamped_negative_thrust: int = 0
    clamped_limit: int = 0
    ignored_old: int = 0


def rk4_step(x, dt, thrust, tau, mass, inertia, d1, d2, steps=1):
    """
    Advance the state by one classical Runge-Kutta step (or ``steps``), inputs held.

    The quaternion is renormalised after the step. Computed by :mod:`quad_sim.rk4_kernel`
    (compiled when built, :mod:`quad_core.kernels`).

    :param x: state 13-vector.
    :param dt: step in s.
    :param thrust: thrust (N).
    :param tau: torque (N m).
    :param mass: mass (kg).
    :param inertia: diagonal inertia.
    :param d1: force disturbance per unit mass.
    :param d2: torque disturbance.
    :param steps: number of steps (the same as calling it ``steps`` times).
    :returns: new state 13-vector.
    """
    return np.array(_kernel.rk4(x, float(dt), float(thrust), float(tau[0]), float(tau[1]),
                                float(tau[2]), float(mass), float(inertia[0]),
                                float(inertia[1]), float(inertia[2]), float(d1[0]),
                                float(d1[1]), float(d1[2]), float(d2[0]), float(d2[1]),
                                float(d2[2]), GRAVITY, int(steps)))


class QuadSimulator:
    """
    One vehicle: state, held command, failsafe, disturbances and the integrator.

    Time is kept as an integer count of nanoseconds so that many simulators driven by one clock
    stay exactly in step.

    :param vehicle: true physical parameters.
    :param initial: initial state.
    :param physics_rate_hz: RK4 rate; 1e9 / rate must be a whole number of ns.
    :param d1_bound: bound D1 of the force disturbance per unit mass (m/s^2).
    :param d2_bound: bound D2 of the torque disturbance (N m).
    :param seed: seed of the disturbance generator.
    :param failsafe: behaviour without commands.
    :param disturbance: :class:`DisturbanceParams` (default: white noise).
    :param physics: ``native`` (:func:`rk4_step`) or ``mujoco``
        (:class:`quad_sim.mujoco_engine.MujocoEngine`: the same model in MuJoCo).
    :param ground_z: with ``mujoco``, a ground plane on which the vehicle's centre rests at
        this z (m; a vehicle that reaches it lands or crashes on it), or None; the native
        model has no ground.
    :param radius: the vehicle's collision radius (m) for the ground contact, or None.
    """

    def __init__(self, vehicle, initial, physics_rate_hz=PHYSICS_RATE_HZ, d1_bound=0.0,
                 d2_bound=0.0, seed=0, failsafe=None, disturbance=None, physics='native',
                 ground_z=None, radius=None):
        self.vehicle = vehicle
        self.failsafe = failsafe or FailsafeParams()
        self.disturbance = disturbance or DisturbanceParams()
        self.disturbance.validate()
        self.dt_ns = int(round(1e9 / physics_rate_hz))
        if self.dt_ns <= 0 or abs(self.dt_ns - 1e9 / physics_rate_hz) > 1e-3:
            raise ValueError('physics_rate_hz=%r does not give a whole number of ns per step'
                             % (physics_rate_hz,))
        self.dt = self.dt_ns * 1e-9
        self.x = initial.to_vector()
        self.t_ns = 0
        self.mass = float(vehicle.mass_kg)
        self.inertia = np.asarray(vehicle.inertia_kgm2, dtype=float)
        self.d1_bound = float(d1_bound)
        self.d2_bound = float(d2_bound)
        self.rng = np.random.default_rng(seed)
        self.cmd_thrust = 0.0
        self.cmd_tau = np.zeros(3)
        self.cmd_t_ns = None
        self.stats = CommandStats()
        self.mode = 'failsafe_hold'
        self._zero3 = np.zeros(3)
        self.last_d1 = np.zeros(3)
        self.last_d2 = np.zeros(3)
        self.physics = physics
        self.engine = None
        if physics == 'mujoco':
            self.engine = MujocoEngine(self.mass, self.inertia, self.dt, ground_z, radius)
        elif physics not in PHYSICS:
            raise ValueError('physics must be one of %s (got %r)' % (', '.join(PHYSICS), physics))

    def _integrate(self, thrust, tau, steps=1):
        # (the held inputs and disturbances over ``steps`` physics steps, by the engine)
        if self.engine is not None:
            return self.engine.step(self.x, thrust, tau, self.last_d1, self.last_d2, steps)
        return rk4_step(self.x, self.dt, thrust, tau, self.mass, self.inertia, self.last_d1,
                        self.last_d2, steps)

    @property
    def t(self):
        """Return the simulation time in s."""
        return self.t_ns * 1e-9

    @property
    def state(self):
        """Return the current :class:`QuadState` (a copy)."""
        return QuadState.from_vector(self.x)

    def set_command(self, thrust, tau, t_ns=None):
        """
        Validate and hold a command.

        NaN or inf anywhere: rejected and counted, the held command is kept. Negative thrust:
        clamped to 0 and counted. Beyond the vehicle limits: clamped and counted. Stamped before
        the held command (a replayed or late message): ignored and counted.

        :param thrust: collective thrust (N).
        :param tau: body torque (N m), 3-vector.
        :param t_ns: time stamp of the command in ns (defaults to the current time).
        :returns: True if the command was accepted (possibly clamped).
        """
        tau = np.asarray(tau, dtype=float)
        if t_ns is not None and self.cmd_t_ns is not None and int(t_ns) < self.cmd_t_ns:
            self.stats.ignored_old += 1
            return False
        # (the three components as floats: numpy's calls cost more than the checks)
        t3 = tau.tolist() if tau.shape == (3,) else None
        if t3 is None or not (math.isfinite(thrust) and math.isfinite(t3[0])
                              and math.isfinite(t3[1]) and math.isfinite(t3[2])):
            self.stats.rejected_nonfinite += 1
            return False
        if thrust < 0.0:
            thrust = 0.0
            self.stats.clamped_negative_thrust += 1
        lim_f, lim_t = self.vehicle.max_thrust_n, self.vehicle.max_torque_nm
        if thrust > lim_f or abs(t3[0]) > lim_t or abs(t3[1]) > lim_t or abs(t3[2]) > lim_t:
            thrust = min(thrust, lim_f)
            tau = np.clip(tau, -lim_t, lim_t)
            self.stats.clamped_limit += 1
        self.cmd_thrust = float(thrust)
        self.cmd_tau = tau.copy()
        self.cmd_t_ns = self.t_ns if t_ns is None else int(t_ns)
        self.stats.accepted += 1
        return True

    def effective_input(self):
        """
        Return the (thrust, torque) applied now, with the failsafe of :class:`FailsafeParams`.

        Also sets :attr:`mode` to ``command``, ``failsafe_hold`` or ``motors_off``.

        :returns: (thrust, tau).
        """
        fs = self.failsafe
        age = None if self.cmd_t_ns is None else (self.t_ns - self.cmd_t_ns) * 1e-9
        if age is not None and age <= fs.command_timeout_s:
            self.mode = 'command'
            return self.cmd_thrust, self.cmd_tau
        if age is not None and age > fs.motor_cutoff_s:
            self.mode = 'motors_off'
            return 0.0, self._zero3
        self.mode = 'failsafe_hold'
        return self.mass * GRAVITY, -fs.rate_damping * self.inertia * self.x[10:13]

    def pause(self, gap_ns):
        """
        Let ``gap_ns`` of time pass without integrating: the vehicle's world stood still.

        For a simulator that missed its clock for a while (stopped, or its host cut off): the
        held command keeps its age, so the failsafe does not fire for a gap in which nothing
        moved. ``gap_ns`` is rounded down to whole physics steps.

        :param gap_ns: nanoseconds.
        :returns: the gap taken (ns).
        """
        gap_ns = max(0, int(gap_ns)) // self.dt_ns * self.dt_ns
        self.t_ns += gap_ns
        if self.cmd_t_ns is not None:
            self.cmd_t_ns += gap_ns
        return gap_ns

    def step(self):
        """Advance by one physics step."""
        thrust, tau = self.effective_input()
        if self.d1_bound > 0.0 or self.d2_bound > 0.0:
            d = self.disturbance.unit(self.t_ns * 1e-9, self.rng)
            self.last_d1 = d[:3] * self.d1_bound
            self.last_d2 = d[3:] * self.d2_bound
        self.x = self._integrate(thrust, tau)
        self.t_ns += self.dt_ns

    def advance_to(self, t_ns):
        """
        Integrate in whole physics steps up to ``t_ns`` (never past it).

        :param t_ns: target time in ns.
        :returns: number of steps taken.
        """
        n = max(0, (int(t_ns) - self.t_ns) // self.dt_ns)
        last_age_ns = None if self.cmd_t_ns is None else (
            self.t_ns + (n - 1) * self.dt_ns - self.cmd_t_ns)
        if (n > 1 and last_age_ns is not None and self.d1_bound <= 0.0
                and self.d2_bound <= 0.0
                and last_age_ns * 1e-9 <= self.failsafe.command_timeout_s):
            # the held command applies at every step (its age only grows) and nothing
            # varies: the n steps in one call, as step() would take them
            self.mode = 'command'
            self.x = self._integrate(self.cmd_thrust, self.cmd_tau, n)
            self.t_ns += n * self.dt_ns
            return n
        for _ in range(n):
            self.step()
        return n

    def rotation(self):
        """
        Return the current rotation matrix (body to world).

        :returns: 3x3 numpy array.
        """
        return quat_to_rot(self.x[6:10])
