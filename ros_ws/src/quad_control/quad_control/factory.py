"""
Controller cores built from parameters (no ROS imports).

One table per core names each parameter, its default, its description (with units) and its
range. The controller node declares exactly these (with descriptors) and the offline runner
reads the same names from the YAML files, so both build identical cores.
"""

from quad_core.config import ConfigError, Param, check_value

from .adaptive import (AdaptiveParams, RobustAdaptiveController, SaturatedAdaptiveController,
                       SaturatedParams)
from .lqr import LqrParams, LqrTrackingController


def _p(name, field, description, lo=None, hi=None, length=None):
    return Param(name, None, description, lo=lo, hi=hi, length=length,
                 positive=length is not None, field=field)


def _model(initial):
    word = 'initial estimate of the' if initial else 'nominal'
    return [_p('mass_kg', 'mass_kg', '%s mass used by the law (kg)' % word, lo=1e-3),
            _p('inertia_kgm2', 'inertia_kgm2',
               '%s diagonal inertia (kg m^2)' % word, length=3)]


def _adaptive_common():
    return _model(True) + [
        _p('mass_min_kg', 'mass_min_kg', 'lower mass bound m_min (kg), Assumption 1',
           lo=1e-3),
        _p('mass_max_kg', 'mass_max_kg', 'upper mass bound m_max (kg), Assumption 1',
           lo=1e-3),
        _p('inertia_min_kgm2', 'inertia_min_kgm2', 'lower inertia bound J_min (kg m^2)',
           lo=1e-9),
        _p('inertia_max_kgm2', 'inertia_max_kgm2', 'upper inertia bound J_max (kg m^2)',
           lo=1e-9),
        _p('d1_bound_mps2', 'd1_bound_mps2', 'force disturbance bound D1 (m/s^2)', lo=0.0),
        _p('d2_bound_nm', 'd2_bound_nm', 'torque disturbance bound D2 (N m)', lo=0.0),
        _p('accel_bound_mps2', 'accel_bound_mps2',
           'bound Mp on each component of the reference acceleration (m/s^2)', lo=0.0),
        _p('thrust_max_n', 'thrust_max_n', 'thrust bound M_f (N): f is clamped to it',
           lo=1e-6),
    ]


def _gains(prefix, names):
    text = {
        'm1': 'bound M1 of sigma1 (m/s^2)', 'm2': 'bound M2 of sigma2 (m/s^2)',
        'k1': 'position gain k1 (1/s)', 'k2': 'velocity gain k2', 'k3': 'attitude gain k3 (1/s)',
        'k4': 'body-rate gain k4', 'k5': 'auxiliary attitude gain k5 (1/s)',
        'gamma1': 'adaptation gain gamma1 of 1/m', 'gamma2': 'adaptation gain gamma2 of J or 1/J',
        'gamma3': 'adaptation gain gamma3 of Pi', 'delta1': 'decay rate delta1 of delta(t) (1/s)',
        'delta_floor': 'lower bound of delta(t) (0: the thesis, see the docs)',
        'sigma3_slope': 'slope of sigma3 at zero',
    }
    return [_p('%s.%s' % (prefix, n), n, text[n],
               lo=0.0 if n == 'delta_floor' else 1e-12) for n in names]


SPECS = {
    'lqr': (LqrParams, LqrTrackingController, _model(False) + [
        _p('lqr.q_pos', 'q_pos', 'Q1 weight per position error', lo=1e-9),
        _p('lqr.q_vel', 'q_vel', 'Q1 weight per velocity error', lo=0.0),
        _p('lqr.r_pos', 'r_pos', 'R1 weight per virtual input', lo=1e-9),
        _p('lqr.q_att', 'q_att', 'Q2 weight per angle error', lo=1e-9),
        _p('lqr.q_rate', 'q_rate', 'Q2 weight per angle-rate error', lo=0.0),
        _p('lqr.r_att', 'r_att', 'R2 weight per attitude input', lo=1e-9),
        _p('thrust_min_n', 'thrust_min_n', 'smallest thrust (N)', lo=0.0),
        _p('thrust_max_n', 'thrust_max_n', 'largest thrust (N)', lo=1e-6),
        _p('max_tilt_rad', 'max_tilt_rad', 'largest commanded tilt (rad)', lo=1e-3, hi=1.5),
        _p('lqr.max_virtual_accel_mps2', 'max_virtual_accel_mps2',
           'largest norm of the virtual input nu (m/s^2; 0: unbounded)', lo=0.0),
    ]),
    'robust_adaptive': (AdaptiveParams, RobustAdaptiveController, _adaptive_common() + _gains(
        'robust_adaptive', ('m1', 'm2', 'k1', 'k2', 'k3', 'k4', 'gamma1', 'gamma2', 'delta1',
                            'delta_floor'))),
    'saturated_robust_adaptive': (
        SaturatedParams, SaturatedAdaptiveController, _adaptive_common() + [
            _p('torque_max_nm', 'torque_max_nm', 'torque bound M_tau = M3 (N m)', lo=1e-9),
        ] + _gains('saturated', ('m1', 'm2', 'k1', 'k2', 'k3', 'k4', 'k5', 'gamma1', 'gamma2',
                                 'gamma3', 'delta1', 'delta_floor', 'sigma3_slope'))),
}

CONTROLLERS = tuple(SPECS)

#: the controller node's own parameters (the core's come from :data:`SPECS`)
NODE_PARAMS = (
    Param('controller', 'lqr', 'controller core: ' + ', '.join(SPECS)),
    Param('control_rate_hz', 100.0, 'control rate in sim time (Hz)', lo=0.1, hi=1e5),
    Param('reference_source', 'trajectory', 'trajectory (built-in, by name) or topic'),
    Param('trajectory', 'chapter2', 'built-in trajectory name'),
    Param('odom_timeout_s', 0.5, 'odometry age (sim s) after which commanding stops', lo=0.0),
    Param('reference_timeout_s', 0.5, 'reference age (sim s) after which the vehicle holds',
          lo=0.0),
    Param('body_frame_id', 'base_link', 'frame of the command'),
    Param('formation_offset_m', [0.0, 0.0, 0.0], 'offset d_i0 added to the reference (m)',
          length=3),
    Param('wait_for_reference', True, 'topic reference: the command for state t waits for the '
          'reference stamped t (lock-step)'),
    Param('reference_derivatives', 'given', 'topic reference: given (use its acceleration, '
          'jerk, snap), or derived from its velocity and yaw rate by fit (a sliding '
          'polynomial) or kalman (a steady-state Kalman filter), docs/theory.md, Chapter 4'),
    Param('reference_fit_window_n', 40,
          'reference_derivatives fit: samples (control periods) in the polynomial window',
          lo=2, hi=10000),
    Param('reference_fit_degree', 3, 'reference_derivatives fit: polynomial degree', lo=1,
          hi=4),
    Param('reference_kalman_snap_rate_psd', 100.0, 'reference_derivatives kalman: spectral '
          'density of the reference\'s snap rate, the white noise that drives the model '
          '(m^2/s^9)', lo=1e-12),
    Param('reference_kalman_velocity_noise_mps', 0.003, 'reference_derivatives kalman: '
          'standard deviation of the noise on the reference\'s velocity (m/s)', lo=1e-12),
    Param('reference_kalman_yaw_jerk_psd', 1e-4, 'reference_derivatives kalman: spectral '
          'density of the reference\'s yaw jerk (rad^2/s^5)', lo=1e-12),
    Param('reference_kalman_yaw_rate_noise_radps', 0.001, 'reference_derivatives kalman: '
          'standard deviation of the noise on the reference\'s yaw rate (rad/s)', lo=1e-12),
)


def core_table(kind):
    """
    Return the parameter table of core ``kind`` with the defaults of its dataclass.

    :param kind: one of :data:`CONTROLLERS`.
    :returns: tuple of :class:`quad_core.config.Param`.
    """
    params_cls, _, specs = SPECS[kind]
    d = params_cls()
    return tuple(Param(p.name, list(getattr(d, p.key)) if p.length else getattr(d, p.key),
                       p.description, p.lo, p.hi, p.length, p.positive, p.field)
                 for p in specs)


def node_table():
    """
    Return every parameter the controller node may declare (all cores, no duplicates).

    :returns: tuple of :class:`quad_core.config.Param`.
    """
    out = {p.name: p for p in NODE_PARAMS}
    for kind in CONTROLLERS:
        for p in core_table(kind):
            out.setdefault(p.name, p)
    return tuple(out.values())


def build_controller(kind, get):
    """
    Build the core ``kind`` with parameter values from ``get``.

    :param kind: one of :data:`CONTROLLERS`.
    :param get: callable ``get(param, default)`` returning the value of a :class:`Param`
        (the node declares it; the offline runner looks it up).
    :returns: a :class:`~quad_control.base.Controller`.
    :raises ConfigError: for an unknown kind or a parameter out of its range (named).
    """
    if kind not in SPECS:
        raise ConfigError('controller must be one of %s (got %r)' % (', '.join(CONTROLLERS), kind))
    params_cls, ctrl_cls, specs = SPECS[kind]
    defaults = params_cls()
    values = {}
    for p in specs:
        v = get(p, getattr(defaults, p.field))
        values[p.field] = tuple(v) if p.length else v
    try:
        return ctrl_cls(params_cls(**values))
    except ValueError as exc:
        if isinstance(exc, ConfigError):
            raise
        raise ConfigError(str(exc))


def build_from_dict(params, where='controller parameters'):
    """
    Build the core named by ``params['controller']`` from a flat parameter dict.

    Values are checked against the table as the node's declarations would check them.

    :param params: flat dict as ROS would see it (nested keys joined with dots).
    :param where: names the source in error messages.
    :returns: a :class:`~quad_control.base.Controller`.
    :raises ConfigError: naming the key.
    """
    def get(p, default):
        if p.name not in params:
            return default
        return check_value(Param(p.name, list(default) if p.length else default,
                                 p.description, p.lo, p.hi, p.length, p.positive),
                           params[p.name], where)
    return build_controller(params.get('controller', 'lqr'), get)
