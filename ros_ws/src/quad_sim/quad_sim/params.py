"""
Parameter tables of the simulator node and the clock, and the core built from them (no ROS).

One home for every default of ``sim_node`` and ``sim_clock``: the nodes declare these tables
(with descriptors and ranges), the offline runner builds its simulator with
:func:`simulator_from_params` from the same names, and a test checks the shipped YAML files
against them. The vehicle and failsafe defaults are those of the core's dataclasses
(:class:`~quad_sim.dynamics.VehicleParams`: the Chapter 2 vehicle, 3.5 kg,
J = diag(0.13, 0.13, 0.13) kg m^2; :class:`~quad_sim.dynamics.FailsafeParams`).
"""

import dataclasses

from quad_core.config import ConfigError, Param, with_defaults
from quad_core.rotations import euler_to_rot, rot_to_quat, yaw_quat
from quad_core.state import QuadState
from quad_core.receivers import START_PARAMS
from quad_core.names import WORLD_FRAME
from quad_core.ticks import LOCKSTEP_WAIT_S, MAX_TICK_JUMP_PARAM, START_WAIT_S
from quad_core.vehicles import (DEFAULT_VEHICLE, SIM_KEYS, load_vehicle, vehicle_defaults,
                                vehicle_names)

from .dynamics import (DISTURBANCE_PROFILES, PHYSICS_RATE_HZ, DisturbanceParams, FailsafeParams,
                       QuadSimulator, VehicleParams)

# the vehicle, failsafe and disturbance defaults live in the core's dataclasses
_V, _F, _D = VehicleParams(), FailsafeParams(), DisturbanceParams()

SIM_PARAMS = (
    Param('quad_id', 1, 'vehicle number, used in frame names', lo=0),
    Param('vehicle', DEFAULT_VEHICLE, 'vehicle file, by name (%s) or path: the defaults of '
          'mass_kg, inertia_kgm2, max_thrust_n and max_torque_nm (quad_core.vehicles)'
          % ', '.join(vehicle_names())),
    Param('mass_kg', _V.mass_kg, 'true mass (kg)', lo=1e-3, hi=1e3),
    Param('inertia_kgm2', list(_V.inertia_kgm2), 'true diagonal inertia (kg m^2)', length=3,
          positive=True),
    Param('initial_position_m', [0.0, 0.0, 0.0], 'initial position, world ENU (m)', length=3),
    Param('initial_velocity_mps', [0.0, 0.0, 0.0], 'initial velocity, world ENU (m/s)',
          length=3),
    Param('initial_yaw_rad', 0.0, 'initial yaw (rad)'),
    Param('initial_roll_pitch_rad', [0.0, 0.0], 'initial roll and pitch (rad; Z-Y-X angles '
          'with initial_yaw_rad)', length=2),
    Param('physics_rate_hz', PHYSICS_RATE_HZ, 'RK4 integration rate (Hz)', lo=1.0, hi=1e6),
    Param('physics', 'native', 'physics engine: native (the project\'s RK4) or mujoco (the same '
          'vehicle in MuJoCo, its RK4 at the same rate; quad_sim.mujoco_engine)'),
    Param('ground', False, 'physics mujoco: a ground plane at ground_z_m (a vehicle that reaches '
          'it lands or crashes on it; contact sphere: the vehicle file\'s collision radius); '
          'the native model has no ground'),
    Param('ground_z_m', 0.0, 'with ground: the z at which a vehicle resting on the ground has '
          'its centre (m)'),
    Param('publish_rate_hz', 100.0, 'odometry rate in sim time (Hz)', lo=0.1, hi=1e5),
    Param('d1_bound_mps2', 0.0,
          'bound D1 of the uniform force disturbance per unit mass (m/s^2)', lo=0.0),
    Param('d2_bound_nm', 0.0, 'bound D2 of the uniform torque disturbance (N m)', lo=0.0),
    Param('disturbance_seed', 0, 'seed of the disturbance generator', lo=0),
    Param('disturbance_profile', _D.profile, 'profile of d1, d2 at their bounds: '
          + ', '.join(DISTURBANCE_PROFILES)),
    Param('disturbance_frequency_hz', _D.frequency_hz, 'frequency of the sinusoid profile (Hz)',
          lo=0.0),
    Param('disturbance_step_time_s', _D.step_time_s, 'when the step profile switches on (s)'),
    Param('max_thrust_n', _V.max_thrust_n, 'rotor thrust limit (N)', lo=0.0),
    Param('max_torque_nm', _V.max_torque_nm, 'rotor torque limit per axis (N m)', lo=0.0),
    Param('command_timeout_s', _F.command_timeout_s, 'command age (sim s) after which the '
          'failsafe holds m g thrust and damps rates', lo=0.0),
    Param('motor_cutoff_s', _F.motor_cutoff_s,
          'command age (sim s) after which the motors stop', lo=0.0),
    Param('failsafe_rate_damping', _F.rate_damping, 'failsafe body-rate damping gain (1/s)',
          lo=0.0),
    Param('lockstep', True, 'wait for the command of each published state before stepping'),
    Param('lockstep_wait_s', LOCKSTEP_WAIT_S, 'longest wall time to wait for a command (s)',
          lo=0.0),
    MAX_TICK_JUMP_PARAM,
    Param('start_wait_s', START_WAIT_S, 'longest wall wait for the first command (s): start-up '
          'discovery of a large graph can take seconds', lo=0.0),
    Param('world_frame_id', WORLD_FRAME, 'world frame (ENU)'),
    Param('late_command_s', 0.02, 'a period flown on a command older than this (sim s) is '
          'late: the control loop did not close within it (late_periods)', lo=0.0),
    Param('overload_fraction', 0.25, 'free-running: more late periods than this share of a '
          "second's periods is an ERROR on /diagnostics, the graph cannot keep up with its "
          'clock (a fault of the run)', lo=0.0, hi=1.0),
) + START_PARAMS

CLOCK_PARAMS = (
    Param('rate_hz', 100.0, 'ticks per simulated second (Hz)', lo=1.0, hi=1e5),
    Param('real_time_factor', 1.0,
          'target sim seconds per wall second (0: as fast as possible)', lo=0.0),
    Param('lockstep', True, 'wait for every odom topic to reach a tick before the next'),
    Param('odom_topics', ['/quad1/odom'], 'odometry topics that acknowledge ticks'),
    Param('ack_topics', [''], 'rosgraph_msgs/Clock topics that acknowledge ticks too '
          '(e.g. a recorder in lock-step)'),
    Param('odom_acked_by', '', 'an ack_topics entry that acknowledges odom_topics on the '
          "clock's behalf (a recorder reading their stamps): the clock then subscribes to them "
          'only once that topic is gone'),
    Param('wait_for_topics', [''], 'topics that need a publisher before the clock starts'),
    Param('clock_subscriptions_n', 0, '/clock subscriptions that must match before the first '
          'tick (one per node with use_sim_time or stepped by /clock)',
          lo=0),
    Param('lockstep_wait_s', LOCKSTEP_WAIT_S, 'longest wall wait for acknowledgements (s)',
          lo=0.0),
    Param('lockstep_window_n', 1, 'ticks the clock may run ahead of the slowest '
          'acknowledgement (1: wait for each tick); the nodes keep their own lock-step on '
          'their inputs, so results do not change', lo=1, hi=50),
    Param('start_timeout_s', 60.0, 'longest wall wait for wait_for_topics (s)', lo=0.0),
    Param('start_delay_s', 1.0, 'wall time between finding those publishers and the first '
          'tick, so that discovery settles (s): the /clock writer has paired with its readers '
          'by then, but a reader may pair with the writer later, and a volatile reader misses '
          'what came before (0.2 s: an estimator behind a lossy link missed the first 10 '
          'ticks and the lock-step start stalled)', lo=0.0),
    Param('duration_s', 0.0, 'sim time after which the clock stops and exits (0: never)',
          lo=0.0),
    Param('report_period_s', 5.0, 'sim time between real-time-factor reports (s)', lo=0.0),
)


def initial_attitude(roll_pitch, yaw):
    """
    Return the initial attitude quaternion from Z-Y-X angles.

    :param roll_pitch: (roll, pitch) in rad.
    :param yaw: yaw in rad.
    :returns: unit quaternion, scalar first (exactly :func:`yaw_quat` when level).
    """
    if roll_pitch[0] == 0.0 and roll_pitch[1] == 0.0:
        return yaw_quat(yaw)
    return rot_to_quat(euler_to_rot(roll_pitch[0], roll_pitch[1], yaw))


def sim_table(vehicle=DEFAULT_VEHICLE):
    """
    Return :data:`SIM_PARAMS` with one vehicle's numbers as the defaults of its vehicle keys.

    :param vehicle: a vehicle's name or file (:mod:`quad_core.vehicles`).
    :returns: tuple of :class:`quad_core.config.Param`.
    :raises ConfigError: for an unknown vehicle or a malformed file.
    """
    defaults = dict(vehicle_defaults(vehicle, SIM_KEYS), vehicle=vehicle)
    return tuple(dataclasses.replace(p, default=defaults[p.name]) if p.name in defaults else p
                 for p in SIM_PARAMS)


def sim_values(values, where='sim_node parameters'):
    """
    Return every ``sim_node`` parameter: the given values over the vehicle file's and the table's.

    :param values: dict of parameter values; ``vehicle`` names the file whose numbers are the
        defaults of the vehicle keys (:func:`sim_table`).
    :param where: names the source in error messages.
    :returns: dict.
    :raises ConfigError: naming the key.
    """
    vehicle = values.get('vehicle', DEFAULT_VEHICLE)
    if not isinstance(vehicle, str):
        raise ConfigError('%s: vehicle must be a vehicle\'s name or file (got %r)'
                          % (where, vehicle))
    try:
        table = sim_table(vehicle)
    except ConfigError as exc:
        raise ConfigError('%s: %s' % (where, exc))
    return with_defaults(table, values, where)


def simulator_from_params(values, where='sim_node parameters'):
    """
    Build the simulator core from ``sim_node`` parameters (table defaults for the rest).

    :param values: dict of parameter values (names of :data:`SIM_PARAMS`; others ignored);
        ``vehicle`` gives the defaults of the vehicle keys (:func:`sim_table`).
    :param where: names the source in error messages.
    :returns: :class:`quad_sim.dynamics.QuadSimulator`.
    :raises ConfigError: naming the key.
    """
    p = sim_values(values, where)
    vehicle = p['vehicle']
    fs = FailsafeParams(p['command_timeout_s'], p['motor_cutoff_s'], p['failsafe_rate_damping'])
    if fs.motor_cutoff_s < fs.command_timeout_s:
        raise ConfigError('%s: motor_cutoff_s must be >= command_timeout_s' % where)
    init = QuadState(p=list(p['initial_position_m']), v=list(p['initial_velocity_mps']),
                     q=initial_attitude(p['initial_roll_pitch_rad'], p['initial_yaw_rad']))
    try:
        return QuadSimulator(
            VehicleParams(p['mass_kg'], tuple(p['inertia_kgm2']), p['max_thrust_n'],
                          p['max_torque_nm']),
            init, p['physics_rate_hz'], p['d1_bound_mps2'], p['d2_bound_nm'],
            p['disturbance_seed'], fs,
            DisturbanceParams(p['disturbance_profile'], p['disturbance_frequency_hz'],
                              p['disturbance_step_time_s']), p['physics'],
            ground_z=p['ground_z_m'] if p['ground'] else None,
            radius=load_vehicle(vehicle)['collision_radius_m'])
    except (ValueError, ImportError) as exc:
        raise ConfigError('%s: %s' % (where, exc))
