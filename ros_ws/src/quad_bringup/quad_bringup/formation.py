"""The Chapter 4 formation: configuration and the offline lock-step reference (no ROS).

Order per exchange period ``k`` (identical to the node graph in lock-step mode):

1. the leader's state L(t_k); every estimator's estimate E_i(t_k);
2. every controller computes its command from its odometry at t_k (wire round trip) and the
   reference E_i(t_k) + d_i0; the simulators hold it over [t_k, t_k+1];
3. every estimator steps over [t_k, t_k+1] with the samples at t_k of its in-neighbours in the
   graph active at t_k (the leader's true state for j = 0).
"""

import math

import numpy as np
import yaml

from quad_core.msgs import state_to_wire, wire_to_state
from quad_core.rotations import quat_yaw, yaw_quat
from quad_core.state import QuadState
from quad_core.trajectories import make_trajectory
from quad_estimator.smc import EstimatorGains, LeaderEstimator
from quad_topology.graphs import GraphError, check_graphs, graph_index, in_neighbours


class FormationConfigError(ValueError):
    """The formation file is malformed; the message names the key."""


def _get(doc, path):
    cur = doc
    for k in path.split('.'):
        if not isinstance(cur, dict) or k not in cur:
            raise FormationConfigError('formation config: missing key %r' % path)
        cur = cur[k]
    return cur


def _matrix(doc, path, rows, cols):
    val = _get(doc, path)
    try:
        a = np.array(val, dtype=float)
    except (TypeError, ValueError):
        raise FormationConfigError('formation config: %r is not a numeric matrix' % path)
    want = (rows,) if cols is None else (rows, cols)
    if a.shape != want:
        raise FormationConfigError('formation config: %r must have shape %s, got %s'
                                   % (path, want, a.shape))
    if not np.all(np.isfinite(a)):
        raise FormationConfigError('formation config: %r has NaN or inf' % path)
    return a


def _positive(doc, path):
    v = _get(doc, path)
    if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v) or v <= 0:
        raise FormationConfigError('formation config: %r must be a number > 0 (got %r)'
                                   % (path, v))
    return float(v)


def load_formation(path, allow_unreachable=False):
    """Read and validate a formation file.

    :param path: YAML file.
    :param allow_unreachable: accept graphs in which the leader misses agents.
    :returns: dict with numpy arrays.
    :raises FormationConfigError: naming the offending key.
    """
    with open(path) as f:
        doc = yaml.safe_load(f)
    if not isinstance(doc, dict):
        raise FormationConfigError('formation config: not a mapping')
    n = _get(doc, 'n')
    if not isinstance(n, int) or n < 1:
        raise FormationConfigError("formation config: 'n' must be an integer >= 1")
    try:
        graphs, problems = check_graphs(_get(doc, 'graphs'), n, allow_unreachable)
    except GraphError as exc:
        raise FormationConfigError('formation config: graphs: %s' % exc)
    est = _get(doc, 'estimator')
    gains = EstimatorGains(**{k: _positive(doc, 'estimator.' + k)
                              for k in EstimatorGains.__dataclass_fields__})
    substeps = _get(doc, 'estimator.substeps_n')
    if not isinstance(substeps, int) or substeps < 1:
        raise FormationConfigError("formation config: 'estimator.substeps_n' must be an "
                                   'integer >= 1')
    cfg = {
        'n': n, 'graphs': graphs, 'unreachable': problems,
        'period_s': _positive(doc, 'switching_period_s'),
        'leader_trajectory': _get(doc, 'leader.trajectory'),
        'accel_bound': _positive(doc, 'leader.accel_bound_mps2'),
        'yaw_accel_bound': _positive(doc, 'leader.yaw_accel_bound_radps2'),
        'bounds': {k: _positive(doc, 'leader.' + k) for k in (
            'accel_bound_mps2', 'jerk_bound_mps3', 'snap_bound_mps4', 'snap_rate_bound_mps5',
            'yaw_accel_bound_radps2', 'yaw_jerk_bound_radps3')},
        'estimator_rate_hz': _positive(doc, 'estimator.rate_hz'),
        'substeps': substeps, 'gains': gains,
        'est_p0': _matrix(doc, 'initial_estimates.position_m', n, 3),
        'est_psi0': _matrix(doc, 'initial_estimates.yaw_rad', n, None),
        'p0': _matrix(doc, 'agents.initial_position_m', n, 3),
        'psi0': _matrix(doc, 'agents.initial_yaw_rad', n, None),
        'offsets': _matrix(doc, 'agents.offsets_m', n, 3),
        'vehicle': {k: _get(doc, 'vehicle.' + k) for k in (
            'mass_kg', 'inertia_kgm2', 'max_thrust_n', 'max_torque_nm')},
        'controller': dict(_get(doc, 'controller')),
    }
    del est
    try:
        make_trajectory(cfg['leader_trajectory'])
    except ValueError as exc:
        raise FormationConfigError('formation config: leader.trajectory: %s' % exc)
    return cfg


def gain_warnings(cfg):
    """Return warnings for gains that do not exceed the leader's declared bounds.

    :param cfg: result of :func:`load_formation`.
    :returns: list of str.
    """
    g, b = cfg['gains'], cfg['bounds']
    pairs = [('beta1', g.beta1, 'accel_bound_mps2'), ('beta2', g.beta2, 'yaw_accel_bound_radps2'),
             ('beta_acc', g.beta_acc, 'jerk_bound_mps3'),
             ('beta_jerk', g.beta_jerk, 'snap_bound_mps4'),
             ('beta_snap', g.beta_snap, 'snap_rate_bound_mps5'),
             ('beta_yaw_acc', g.beta_yaw_acc, 'yaw_jerk_bound_radps3')]
    return ['%s = %g does not exceed the leader bound %s = %g: no finite-time convergence'
            % (name, v, bname, b[bname]) for name, v, bname in pairs if not v > b[bname]]


def run_formation_offline(cfg, duration_s, control_rate_hz=100.0, sim_params=None,
                          controller_params=None):
    """Fly the formation offline; return the logged arrays.

    :param cfg: result of :func:`load_formation`.
    :param duration_s: simulated seconds.
    :param control_rate_hz: control and exchange rate (must equal the estimator rate).
    :param sim_params: extra simulator parameters (dict, as the node's).
    :param controller_params: extra controller parameters (dict, as the node's).
    :returns: dict of arrays: ``t``; ``p``, ``psi``, ``thrust``, ``att_err`` per agent;
        ``est_p``, ``est_psi``; ``p0``, ``psi0``; ``graph``.
    """
    from .scenario import controller_from_params, simulator_from_params
    if abs(control_rate_hz - cfg['estimator_rate_hz']) > 1e-9:
        raise ValueError('control rate must equal the estimator rate in lock-step')
    n = cfg['n']
    leader = make_trajectory(cfg['leader_trajectory'])
    sims, ctrls, ests = [], [], []
    for i in range(n):
        sp = dict(cfg['vehicle'], initial_position_m=list(cfg['p0'][i]),
                  initial_yaw_rad=float(cfg['psi0'][i]), **(sim_params or {}))
        sims.append(simulator_from_params(sp))
        ctrls.append(controller_from_params(dict(cfg['controller'],
                                                 **(controller_params or {}))))
        ests.append(LeaderEstimator(cfg['est_p0'][i], cfg['est_psi0'][i], cfg['gains']))
    period_ns = int(round(1e9 / control_rate_hz))
    steps = int(round(duration_s * 1e9 / period_ns))
    log = {k: [] for k in ('t', 'p', 'psi', 'thrust', 'est_p', 'est_psi', 'p0', 'psi0',
                           'graph', 'att_err')}
    for k in range(steps + 1):
        t_ns = k * period_ns
        t = t_ns * 1e-9
        L = leader.sample(t)
        E = [e.estimate() for e in ests]
        g = graph_index(t, cfg['period_s'], len(cfg['graphs']))
        ps, psis, fs, atts = [], [], [], []
        for i in range(n):
            sims[i].advance_to(t_ns)
            state = wire_to_state(*state_to_wire(sims[i].state))
            ref = E[i]
            ref.p = ref.p + cfg['offsets'][i]
            out = ctrls[i].compute(t, state, ref)
            sims[i].set_command(out.thrust, out.torque, t_ns)
            ps.append(state.p)
            psis.append(float(quat_yaw(state.q)))
            fs.append(out.thrust)
            atts.append(out.info['theta_err'])
        log['t'].append(t)
        log['p'].append(ps)
        log['psi'].append(psis)
        log['thrust'].append(fs)
        log['est_p'].append([e.estimate().p for e in ests])
        log['est_psi'].append([e.est.psi for e in ests])
        log['p0'].append(L.p)
        log['psi0'].append(L.psi)
        log['graph'].append(g)
        log['att_err'].append(atts)
        step_estimators(ests, cfg, g, L, period_ns * 1e-9)
    return {k: np.array(v) for k, v in log.items()}


def step_estimators(ests, cfg, g, leader_sample, period_s, keep=None):
    """Advance every estimator one exchange period with its in-neighbours in graph ``g``.

    :param ests: list of :class:`quad_estimator.smc.LeaderEstimator`, agent 1 first.
    :param cfg: formation config.
    :param g: active graph index.
    :param leader_sample: the leader's RefSample at the period's start.
    :param period_s: period.
    :param keep: optional set of agents (1-based) that run; the others neither step nor
        enter anyone's update.
    """
    samples = [leader_sample] + [e.estimate() for e in ests]
    for i, e in enumerate(ests, start=1):
        if keep is not None and i not in keep:
            continue
        nb = [(w, samples[j]) for j, w in in_neighbours(cfg['graphs'][g], i)
              if keep is None or j == 0 or j in keep]
        e.step(period_s, cfg['substeps'], nb)


def run_estimators_offline(cfg, duration_s, agents=None):
    """Run only the estimators (no vehicles) in lock-step; return their estimates.

    :param cfg: formation config.
    :param duration_s: simulated seconds.
    :param agents: optional subset of agents (1-based) to run; the others are left out of
        every update, as if they never published.
    :returns: dict with ``t`` and ``est_p``, ``est_psi`` (steps, n).
    """
    n = cfg['n']
    leader = make_trajectory(cfg['leader_trajectory'])
    ests = [LeaderEstimator(cfg['est_p0'][i], cfg['est_psi0'][i], cfg['gains'])
            for i in range(n)]
    keep = set(agents or range(1, n + 1))
    period_ns = int(round(1e9 / cfg['estimator_rate_hz']))
    log = {'t': [], 'est_p': [], 'est_psi': []}
    for k in range(int(round(duration_s * 1e9 / period_ns)) + 1):
        t = k * period_ns * 1e-9
        log['t'].append(t)
        log['est_p'].append([e.est.p.copy() for e in ests])
        log['est_psi'].append([e.est.psi for e in ests])
        g = graph_index(t, cfg['period_s'], len(cfg['graphs']))
        step_estimators(ests, cfg, g, leader.sample(t), period_ns * 1e-9, keep)
    return {k: np.array(v) for k, v in log.items()}


def formation_metrics(log, offsets, est_deadline_s=3.0, window=(10.0, 20.0)):
    """Return the Chapter 4 figures of a run (offline or node graph).

    :param log: arrays as returned by :func:`run_formation_offline`.
    :param offsets: d_i0, (n, 3).
    :param est_deadline_s: time by which estimates should be within 5 cm.
    :param window: interval of the formation-error RMS.
    :returns: dict.
    """
    t = log['t']
    est_err = np.linalg.norm(log['est_p'] - log['p0'][:, None, :], axis=2)
    form_err = np.linalg.norm(log['p'] - log['p0'][:, None, :] - offsets[None], axis=2)
    after = t >= est_deadline_s - 1e-9
    w = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    out = {
        't_end_s': float(t[-1]),
        'max_estimate_error_after_%gs_m' % est_deadline_s:
            float(est_err[after].max()) if after.any() else None,
        'estimate_settle_time_5cm_s': [
            float(t[np.nonzero(est_err[:, i] > 0.05)[0][-1] + 1])
            if (est_err[:, i] > 0.05).any() and np.nonzero(est_err[:, i] > 0.05)[0][-1] + 1
            < len(t) else (0.0 if not (est_err[:, i] > 0.05).any() else None)
            for i in range(est_err.shape[1])],
        'max_yaw_estimate_error_after_%gs_rad' % est_deadline_s:
            float(np.abs(log['est_psi'] - log['psi0'][:, None])[after].max())
            if after.any() else None,
        'formation_error_rms_%g_%gs_m' % window:
            [float(np.sqrt(np.mean(form_err[w, i] ** 2))) for i in range(form_err.shape[1])]
            if w.any() else None,
        'thrust_min_n': float(np.min(log['thrust'])),
        'thrust_max_n': float(np.max(log['thrust'])),
        'graph_switches': int(np.count_nonzero(np.diff(log['graph']))),
    }
    return out


__all__ = ['FormationConfigError', 'load_formation', 'gain_warnings', 'run_formation_offline',
           'formation_metrics', 'QuadState', 'yaw_quat']
