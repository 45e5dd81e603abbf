"""
The formation file (Chapter 4 scenario): one parser for every reader (no ROS).

The topology manager, the formation flight, the report and the offline runner all read the
file through :func:`load_formation`, so a malformed file gives the same error everywhere: a
:class:`quad_core.config.ConfigError` naming the file and the key (or the graph and the agents
the leader does not reach).
"""

import dataclasses
import math

import numpy as np

from quad_core.config import ConfigError, flatten, load_yaml
from quad_core.names import BOUND_FOR_GAIN, LEADER_BOUND_NAMES
from quad_core.trajectories import INFORMATION, make_trajectory
from quad_core.vehicles import SIM_KEYS, vehicle_defaults
from quad_core.errors import TopologyError

from .graphs import check_graphs
from .links import LinkModel, links_from_doc


class _Doc:
    def __init__(self, path, doc):
        self.path, self.doc = path, doc

    def error(self, text):
        return ConfigError('%s: %s' % (self.path, text))

    def get(self, key):
        cur = self.doc
        for k in key.split('.'):
            if not isinstance(cur, dict) or k not in cur:
                raise self.error('missing key %r' % key)
            cur = cur[k]
        return cur

    def matrix(self, key, rows, cols):
        try:
            a = np.array(self.get(key), dtype=float)
        except (TypeError, ValueError):
            raise self.error('%r is not a numeric matrix' % key)
        want = (rows,) if cols is None else (rows, cols)
        if a.shape != want:
            raise self.error('%r must have shape %s, got %s' % (key, want, a.shape))
        if not np.all(np.isfinite(a)):
            raise self.error('%r has NaN or inf' % key)
        return a

    def positive(self, key, allow_zero=False):
        v = self.get(key)
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v) \
                or v < 0 or (v == 0 and not allow_zero):
            raise self.error('%r must be a number %s 0 (got %r)'
                             % (key, '>=' if allow_zero else '>', v))
        return float(v)

    def integer(self, key, lo):
        v = self.get(key)
        if not isinstance(v, int) or isinstance(v, bool) or v < lo:
            raise self.error('%r must be an integer >= %d (got %r)' % (key, lo, v))
        return v


ESTIMATOR_SETTINGS = ('rate_hz', 'substeps_n', 'neighbour_rate_tau_s')


@dataclasses.dataclass(frozen=True, eq=False)
class Formation:
    """
    A formation file, parsed and validated once (:func:`load_formation`); read-only.

    A variant (another digraph pair, the other information) is :meth:`replace`'s copy.
    """

    #: the file it came from
    path: str
    #: number of followers
    n: int
    #: adjacency matrices, (n, n + 1) each, column 0 the leader
    graphs: list
    #: per graph, the agents the leader does not reach (empty unless allowed)
    unreachable: list
    #: switching period (s)
    period_s: float
    #: the leader's trajectory description (:func:`quad_core.trajectories.make_trajectory`)
    leader_trajectory: dict
    #: the leader's declared bounds, name -> value (:data:`quad_core.names.LEADER_BOUND_NAMES`)
    bounds: dict
    #: the leader's acceleration bound (m/s^2)
    accel_bound: float
    #: the leader's yaw acceleration bound (rad/s^2)
    yaw_accel_bound: float
    #: estimator rate (Hz)
    estimator_rate_hz: float
    #: estimator substeps per period
    substeps: int
    #: time constant of the neighbour-rate filter (s), or None for the estimator's default
    neighbour_rate_tau_s: float
    #: estimator gains, name -> value
    gains: dict
    #: initial estimates of the leader's position, (n, 3) (m)
    est_p0: np.ndarray
    #: initial estimates of the leader's yaw, (n,) (rad)
    est_psi0: np.ndarray
    #: initial positions, (n, 3) (m)
    p0: np.ndarray
    #: initial yaws, (n,) (rad)
    psi0: np.ndarray
    #: formation offsets from the leader, (n, 3) (m)
    offsets: np.ndarray
    #: the vehicle: ``mass_kg``, ``inertia_kgm2``, ``max_thrust_n``, ``max_torque_nm``,
    #: ``collision_radius_m`` (None without a vehicle file), ``vehicle`` (the vehicle file's
    #: name) and ``physics`` when the file names them (:func:`_vehicle`)
    vehicle: dict
    #: the file's ``controller`` section, flat ({} without it)
    controller: dict
    #: ``thesis`` or ``extended`` (:data:`quad_core.trajectories.INFORMATION`)
    information: str
    #: the links' delays and losses (:class:`quad_topology.links.LinkModel`; the file's
    #: optional ``links`` section, none by default)
    links: LinkModel

    def replace(self, **changes):
        """
        Return a copy with ``changes`` (field name -> value).

        :returns: Formation.
        """
        return dataclasses.replace(self, **changes)


def load_formation(path, allow_unreachable=False, gain_names=None):
    """
    Read and validate a formation file.

    :param path: YAML file.
    :param allow_unreachable: accept graphs in which the leader misses agents.
    :param gain_names: the estimator gains that must be present (e.g. the fields of
        :class:`quad_estimator.smc.EstimatorGains`); None: every ``estimator`` entry other than
        ``rate_hz`` and ``substeps_n`` is taken as a gain.
    :returns: :class:`Formation`.
    :raises ConfigError: naming the file and the offending key.
    """
    return formation_from_doc(load_yaml(path), path, allow_unreachable, gain_names)


def formation_from_doc(raw, path, allow_unreachable=False, gain_names=None):
    """
    Validate a formation document (a formation file's parsed YAML, or one made in code).

    :param raw: the document (dict).
    :param path: its name in messages (a file, or where it was made).
    :param allow_unreachable: see :func:`load_formation`.
    :param gain_names: see :func:`load_formation`.
    :returns: :class:`Formation`.
    :raises ConfigError: naming ``path`` and the offending key.
    """
    d = _Doc(path, raw)
    if not isinstance(raw, dict):
        raise d.error('not a mapping')
    n = d.integer('n', 1)
    try:
        graphs, problems = check_graphs(d.get('graphs'), n, allow_unreachable)
    except TopologyError as exc:
        raise d.error('graphs: %s' % exc)
    est = d.get('estimator')
    if not isinstance(est, dict):
        raise d.error("'estimator' must be a mapping")
    names = gain_names if gain_names is not None else [
        k for k in est if k not in ESTIMATOR_SETTINGS]
    unknown = [k for k in est if k not in ESTIMATOR_SETTINGS and k not in names]
    if unknown:
        raise d.error('unknown key %r' % ('estimator.' + unknown[0]))
    bounds = {k: d.positive('leader.' + k) for k in LEADER_BOUND_NAMES}
    information = d.doc['leader'].get('information', 'thesis')
    if information not in INFORMATION:
        raise d.error("'leader.information' must be one of %s (got %r)"
                      % (', '.join(INFORMATION), information))
    try:
        make_trajectory(d.get('leader.trajectory'))
    except ValueError as exc:
        raise d.error('leader.trajectory: %s' % exc)
    return Formation(
        path=path, n=n, graphs=graphs, unreachable=problems,
        period_s=d.positive('switching_period_s'),
        leader_trajectory=d.get('leader.trajectory'),
        bounds=bounds,
        accel_bound=bounds['accel_bound_mps2'],
        yaw_accel_bound=bounds['yaw_accel_bound_radps2'],
        estimator_rate_hz=d.positive('estimator.rate_hz'),
        substeps=d.integer('estimator.substeps_n', 1),
        neighbour_rate_tau_s=(d.positive('estimator.neighbour_rate_tau_s', allow_zero=True)
                              if 'neighbour_rate_tau_s' in est else None),
        gains={k: d.positive('estimator.' + k) for k in names},
        est_p0=d.matrix('initial_estimates.position_m', n, 3),
        est_psi0=d.matrix('initial_estimates.yaw_rad', n, None),
        p0=d.matrix('agents.initial_position_m', n, 3),
        psi0=d.matrix('agents.initial_yaw_rad', n, None),
        offsets=d.matrix('agents.offsets_m', n, 3),
        vehicle=_vehicle(d),
        controller=flatten(d.doc.get('controller') or {}),
        information=information,
        links=links_from_doc(d.doc.get('links'), n, d.error))


#: the keys of a formation file's ``vehicle`` section besides a vehicle file's numbers
VEHICLE_SECTION_KEYS = ('name', 'physics')


def _vehicle(d):
    """
    Return the formation's vehicle: a vehicle file's numbers, the section's own over them.

    ``vehicle: NAME`` or ``vehicle: {name: NAME, ...}`` takes the numbers of
    ``quad_core/vehicles/NAME.yaml`` (any of them may be given again in the section, which
    wins); without a name the section gives mass, inertia and limits itself (then no
    collision radius). ``physics`` names the simulators' engine (optional).

    :returns: dict: ``mass_kg``, ``inertia_kgm2``, ``max_thrust_n``, ``max_torque_nm``,
        ``collision_radius_m`` (None without a vehicle file), and ``vehicle`` (the name) and
        ``physics`` when given.
    """
    sec = d.doc.get('vehicle')
    if isinstance(sec, str):
        sec = {'name': sec}
    if not isinstance(sec, dict):
        raise d.error("'vehicle' must be a vehicle's name or a mapping (got %r)" % (sec,))
    numbers = SIM_KEYS + ('collision_radius_m',)
    unknown = sorted(set(sec) - set(numbers) - set(VEHICLE_SECTION_KEYS))
    if unknown:
        raise d.error('vehicle: unknown key %r (known: %s)'
                      % (unknown[0], ', '.join(VEHICLE_SECTION_KEYS + numbers)))
    out = {'collision_radius_m': None}
    if sec.get('name'):
        try:
            out.update(vehicle_defaults(str(sec['name']), numbers), vehicle=str(sec['name']))
        except ConfigError as exc:
            raise d.error('vehicle.name: %s' % exc)
    for k in numbers:
        if k in sec:
            out[k] = sec[k]
        elif k not in out:
            d.get('vehicle.' + k)           # (raises: missing key)
    if 'physics' in sec:
        out['physics'] = str(sec['physics'])
    return out


def with_vehicle(cfg, name):
    """
    Return a formation with another vehicle file's numbers (its ``physics`` kept).

    :param cfg: :class:`Formation`.
    :param name: a vehicle's name or file (:mod:`quad_core.vehicles`).
    :returns: :class:`Formation`.
    :raises ConfigError: for an unknown vehicle.
    """
    v = dict(vehicle_defaults(name, SIM_KEYS + ('collision_radius_m',)), vehicle=name)
    if 'physics' in cfg.vehicle:
        v['physics'] = cfg.vehicle['physics']
    return cfg.replace(vehicle=v)


def flown_vehicle_section(section, vehicle=None, physics=None):
    """
    Return a formation file's ``vehicle`` section as the command line's choices make it.

    What :func:`with_vehicle` and a ``physics`` override fly, written as the file's section
    (so a run folder's ``formation.yaml`` is what flew, and its report and replays fly it).

    :param section: the file's ``vehicle`` section (a name or a mapping).
    :param vehicle: the vehicle's name or file, or None: the section's.
    :param physics: the engine, or None: the section's.
    :returns: a mapping, or ``section`` itself when neither is given.
    """
    if vehicle is None and physics is None:
        return section
    old = {'name': section} if isinstance(section, str) else dict(section or {})
    out = old if vehicle is None else {'name': vehicle}
    physics = old.get('physics') if physics is None else physics    # kept, as with_vehicle
    if physics is not None:
        out['physics'] = physics
    return out


def gain_warnings(cfg):
    """
    Return warnings for gains that do not exceed the leader's declared bounds.

    :param cfg: :class:`Formation`.
    :returns: list of str.
    """
    g, b = cfg.gains, cfg.bounds
    return ['%s = %g does not exceed the leader bound %s = %g: no finite-time convergence'
            % (name, g[name], bound, b[bound])
            for name, bound in BOUND_FOR_GAIN.items() if name in g and not g[name] > b[bound]]


#: what every follower's controller gets in formation flight unless the file's ``controller``
#: section says otherwise (the controller's own defaults are the Chapter 2 weights, meant for
#: one vehicle that starts on its path): stiffer LQR weights (position poles about
#: -2.3 +- 2.2j, attitude about -7.3 +- 6.8j rad/s) and nu bounded so that initial estimate
#: errors of metres do not saturate thrust and tilt (the project's choice; the thesis prints
#: no weights)
FOLLOWER_DEFAULTS = {'lqr.q_pos': 100.0, 'lqr.q_att': 10000.0,
                     'lqr.max_virtual_accel_mps2': 6.0, 'thrust_min_n': 0.1}

#: how a follower obtains its feed-forward, per ``leader.information``: with the thesis's
#: information it derives acceleration, jerk and snap itself from its estimate's velocity
#: and yaw rate (a Kalman filter, docs/theory.md, Chapter 4); with ``extended`` it takes the
#: estimated ones
DERIVATIVES_FOR_INFORMATION = {'thesis': 'kalman', 'extended': 'given'}


def follower_controller_params(cfg):
    """
    Return the controller parameters every follower gets from the formation file.

    :data:`FOLLOWER_DEFAULTS`, the file's vehicle as the nominal model (mass, inertia,
    largest thrust) and the feed-forward source of :data:`DERIVATIVES_FOR_INFORMATION`, then
    the file's optional ``controller`` section over them.

    :param cfg: :class:`Formation`.
    :returns: flat dict of controller_node parameters.
    """
    v = cfg.vehicle
    out = dict(FOLLOWER_DEFAULTS, mass_kg=v['mass_kg'], inertia_kgm2=v['inertia_kgm2'],
               thrust_max_n=v['max_thrust_n'],
               reference_derivatives=DERIVATIVES_FOR_INFORMATION[cfg.information])
    out.update(cfg.controller)
    return out
