"""
Offline lock-step runners (no ROS): the node graph's cores in one loop, one module.

The same cores the nodes run, built from the same parameter names, stepped in the order the
node graph follows in lock-step mode, including the Odometry encoding round trip, so a node
graph run in lock-step reproduces these runs sample for sample (the integration tests check
it).

Single vehicle (Chapters 2 and 3, :func:`run_lockstep`, :func:`run_single`), per control
period ``k``:

1. the simulator's state at ``t_k`` is encoded as on the wire (Odometry round trip),
2. the controller computes the command from it,
3. the simulator holds that command while it integrates to ``t_{k+1}``.

Formation (Chapter 4, :func:`run_formation`), per exchange period ``k``:

1. the leader's state L(t_k); every estimator's estimate E_i(t_k);
2. every controller computes its command from its odometry at t_k (wire round trip) and the
   reference E_i(t_k) + d_i0; the simulators hold it over [t_k, t_k+1];
3. every estimator steps over [t_k, t_k+1] with the samples at t_k of its in-neighbours in the
   graph active at t_k (the leader's true state for j = 0).

Estimators only: :func:`run_estimators` (the formation's estimators without vehicles) and
:func:`run_network` (second-order sliding-mode estimators of any dimension on a switching
digraph, for the finite-time checks of docs/theory.md, Chapter 4).
"""

import numpy as np

from quad_control.factory import NODE_PARAMS, build_from_dict
from quad_control.feedforward import make_reference_derivatives
from quad_core.config import with_defaults
from quad_core.errors import check_deadline
from quad_core.msgs import state_to_wire, wire_to_state
from quad_core.rotations import quat_yaw
from quad_core.trajectories import leader_information, make_trajectory
from quad_estimator.params import NEIGHBOUR_TIMEOUT_S, gains_from_config
from quad_estimator.smc import LeaderEstimator, SmcEstimator
from quad_sim.params import simulator_from_params
from quad_topology.formation_config import follower_controller_params
from quad_topology.links import max_age_periods
from quad_topology.graphs import graph_index, in_neighbours

__all__ = ['run_lockstep', 'run_single', 'run_formation', 'step_estimators', 'run_estimators',
           'reference_filter',
           'run_network', 'convergence_time', 'simulator_from_params', 'controller_from_params']


def controller_from_params(params, where='controller_node parameters'):
    """
    Build the controller core named by the ``controller`` parameter.

    :param params: flat dict of controller_node parameters (dotted keys).
    :param where: names the source in error messages.
    :returns: a :class:`quad_control.base.Controller`.
    """
    return build_from_dict(params, where)


def run_lockstep(sim, controller, reference, duration_s, control_rate_hz, on_step=None,
                 deadline=None):
    """
    Fly one vehicle in lock-step and return the logged arrays.

    :param sim: :class:`quad_sim.dynamics.QuadSimulator`.
    :param controller: a :class:`quad_control.base.Controller`.
    :param reference: object with ``sample(t)`` returning a RefSample.
    :param duration_s: simulated duration.
    :param control_rate_hz: control rate; its period must be a whole number of physics steps.
    :param on_step: optional callback ``(t, state, ref, out)`` per control step.
    :param deadline: ``time.monotonic()`` past which the run raises
        :class:`quad_core.errors.TimeLimitExceeded` (checked every control step), or None.
    :returns: dict of numpy arrays ``t, p, v, q, pd, psi, psid, thrust, torque, limited``, and
        the lists ``limits`` (names per step) and ``info`` (the cores' diagnostics per step).
    """
    period_ns = int(round(1e9 / control_rate_hz))
    if period_ns % sim.dt_ns:
        raise ValueError('control period must be a whole number of physics steps')
    n = int(round(duration_s * 1e9 / period_ns))
    log = {k: [] for k in ('t', 'p', 'v', 'q', 'pd', 'psi', 'psid', 'thrust', 'torque',
                           'limited', 'limits', 'info')}
    for k in range(n + 1):
        t_ns = k * period_ns
        check_deadline(deadline, t_ns * 1e-9)
        sim.advance_to(t_ns)
        state = wire_to_state(*state_to_wire(sim.state))
        t = t_ns * 1e-9
        ref = reference.sample(t)
        out = controller.compute(t, state, ref)
        sim.set_command(out.thrust, out.torque, t_ns)
        log['t'].append(t)
        log['p'].append(state.p)
        log['v'].append(state.v)
        log['q'].append(state.q)
        log['pd'].append(ref.p)
        log['psi'].append(float(quat_yaw(state.q)))
        log['psid'].append(ref.psi)
        log['thrust'].append(out.thrust)
        log['torque'].append(out.torque)
        log['limited'].append(bool(out.limits))
        log['limits'].append(out.limits)
        log['info'].append(out.info)
        if on_step is not None:
            on_step(t, state, ref, out)
    return {k: (v if k in ('limits', 'info') else np.array(v)) for k, v in log.items()}


def run_single(sim_params, controller_params, duration_s, deadline=None):
    """
    Fly one vehicle offline from its nodes' parameters (Chapters 2 and 3).

    :param sim_params: ``sim_node`` parameters (dict; table defaults for the rest).
    :param controller_params: ``controller_node`` parameters (dict).
    :param duration_s: simulated duration.
    :param deadline: see :func:`run_lockstep`.
    :returns: (log dict of :func:`run_lockstep`, reference trajectory).
    """
    cp = with_defaults(NODE_PARAMS, controller_params, 'controller_node parameters')
    traj = make_trajectory(cp['trajectory'])
    log = run_lockstep(simulator_from_params(sim_params), controller_from_params(cp), traj,
                       duration_s, cp['control_rate_hz'], deadline=deadline)
    return log, traj


def _leader_estimators(cfg, gains):
    return [LeaderEstimator(cfg.est_p0[i], cfg.est_psi0[i], gains,
                            information=cfg.information,
                            neighbour_rate_tau_s=cfg.neighbour_rate_tau_s)
            for i in range(cfg.n)]


def reference_filter(params):
    """
    Return the follower's feed-forward filter its controller parameters ask for, or None.

    :param params: controller_node parameters (``reference_derivatives``,
        ``reference_fit_*``, ``reference_kalman_*``; table defaults for missing ones).
    :returns: :func:`quad_control.feedforward.make_reference_derivatives`'s filter, or None
        (``given``).
    """
    p = with_defaults(NODE_PARAMS, params, 'controller_node parameters')
    return make_reference_derivatives(p, 1.0 / p['control_rate_hz'])


def run_formation(cfg, duration_s, control_rate_hz=None, sim_params=None,
                  controller_params=None, deadline=None):
    """
    Fly the formation offline; return the logged arrays.

    :param cfg: a :class:`quad_topology.formation_config.Formation`.
    :param duration_s: simulated seconds.
    :param control_rate_hz: control and exchange rate (default, and it must be: the file's
        estimator rate, as in the graph, :func:`quad_bringup.graph.formation_graph`).
    :param sim_params: extra simulator parameters (dict, as the node's).
    :param controller_params: extra controller parameters (dict, as the node's).
    :param deadline: see :func:`run_lockstep`.
    :returns: dict of arrays: ``t``; ``p``, ``psi``, ``thrust``, ``att_err`` per agent;
        ``est_p``, ``est_psi``; ``p0``, ``psi0``; ``graph``; and ``limit_active_s``, per agent
        a dict limit name -> seconds it was active.
    """
    if control_rate_hz is None:
        control_rate_hz = cfg.estimator_rate_hz
    if abs(control_rate_hz - cfg.estimator_rate_hz) > 1e-9:
        raise ValueError('control rate must equal the estimator rate in lock-step')
    n = cfg.n
    leader = make_trajectory(cfg.leader_trajectory)
    # (the controllers at the exchange rate, as the graph starts them: their feed-forward
    # filter is built for that period)
    cp = dict(follower_controller_params(cfg), control_rate_hz=float(control_rate_hz),
              **(controller_params or {}))
    followers = [_Follower(dict(cfg.vehicle, initial_position_m=list(cfg.p0[i]),
                                initial_yaw_rad=float(cfg.psi0[i]), **(sim_params or {})),
                           cp, cfg.offsets[i]) for i in range(n)]
    ests = _leader_estimators(cfg, gains_from_config(cfg))
    period_ns = int(round(1e9 / control_rate_hz))
    sent = Sent(cfg.links, period_ns) if cfg.links.active else None
    steps = int(round(duration_s * 1e9 / period_ns))
    log = {k: [] for k in ('t', 'p', 'psi', 'thrust', 'est_p', 'est_psi', 'p0', 'psi0',
                           'graph', 'att_err')}
    for k in range(steps + 1):
        t_ns = k * period_ns
        t = t_ns * 1e-9
        check_deadline(deadline, t)
        L = leader.sample(t)
        E = [e.estimate() for e in ests]
        g = graph_index(t, cfg.period_s, len(cfg.graphs))
        steps_i = [f.step(t_ns, E[i]) for i, f in enumerate(followers)]
        log['t'].append(t)
        log['p'].append([state.p for state, _ in steps_i])
        log['psi'].append([float(quat_yaw(state.q)) for state, _ in steps_i])
        log['thrust'].append([out.thrust for _, out in steps_i])
        log['est_p'].append([e.estimate().p for e in ests])
        log['est_psi'].append([e.est.psi for e in ests])
        log['p0'].append(L.p)
        log['psi0'].append(L.psi)
        log['graph'].append(g)
        log['att_err'].append([out.info['theta_err'] for _, out in steps_i])
        step_estimators(ests, cfg, g, leader_information(L, cfg.information),
                        period_ns * 1e-9, t=t, sent=sent)
    out = {k: np.array(v) for k, v in log.items()}
    out['limit_active_s'] = [{name: c * period_ns * 1e-9
                              for name, c in sorted(f.limit_steps.items())} for f in followers]
    return out


class _Follower:
    """One follower of the offline formation: its simulator, controller and reference filter."""

    def __init__(self, sim_params, controller_params, offset):
        self.sim = simulator_from_params(sim_params)
        self.ctrl = controller_from_params(controller_params)
        self.filter = reference_filter(controller_params)
        self.offset = offset
        #: control periods each limit was active, limit name -> count
        self.limit_steps = {}

    def step(self, t_ns, estimate):
        """
        Advance to ``t_ns`` and command from the leader ``estimate`` (changed: its offset).

        :returns: (the state sampled as the odometry carries it, the controller's output).
        """
        t = t_ns * 1e-9
        self.sim.advance_to(t_ns)
        state = wire_to_state(*state_to_wire(self.sim.state))
        ref = estimate
        ref.p = ref.p + self.offset
        if self.filter is not None:
            ref = self.filter.update(t, ref)
        out = self.ctrl.compute(t, state, ref)
        self.sim.set_command(out.thrust, out.torque, t_ns)
        for name in out.limits:
            self.limit_steps[name] = self.limit_steps.get(name, 0) + 1
        return state, out


def step_estimators(ests, cfg, g, leader_sample, period_s, keep=None, t=None, sent=None):
    """
    Advance every estimator one exchange period with its in-neighbours in graph ``g``.

    :param ests: list of :class:`quad_estimator.smc.LeaderEstimator`, agent 1 first.
    :param cfg: formation config.
    :param g: active graph index.
    :param leader_sample: the leader's RefSample at the period's start.
    :param period_s: period.
    :param keep: optional set of agents (1-based) that run; the others neither step nor
        enter anyone's update.
    :param t: the period's start (s), for the neighbours' rate estimates.
    :param sent: with a link model (``cfg.links.active``), the run's :class:`Sent` (each
        receiver then takes what the model delivers, as the estimator node does).
    """
    samples = [leader_sample] + [e.estimate() for e in ests]
    if sent is not None:
        sent.add(samples)
    for i, e in enumerate(ests, start=1):
        if keep is not None and i not in keep:
            continue
        nb = [(j, w) for j, w in in_neighbours(cfg.graphs[g], i)
              if keep is None or j == 0 or j in keep]
        if sent is None:
            e.step(period_s, cfg.substeps, [(w, samples[j]) for j, w in nb],
                   ids=[j for j, _ in nb], t=t)
            continue
        used, ids, stamps = sent.taken(i, nb)
        e.step(period_s, cfg.substeps, used, ids=ids, t=t, stamps=stamps)


class Sent:
    """
    The samples every sender (0: the leader) sent, by period, for a link model's receivers.

    :param links: :class:`quad_topology.links.LinkModel` (active).
    :param period_ns: the exchange period (ns).
    """

    def __init__(self, links, period_ns):
        self.links, self.period_ns = links, period_ns
        self.max_age = max_age_periods(NEIGHBOUR_TIMEOUT_S, period_ns * 1e-9)
        self.keep = self.max_age + int(links.delay.max()) + 1
        self.k = -1
        self.by_period = {}

    def add(self, samples):
        """Take the next period's samples (index 0: the leader's)."""
        self.k += 1
        self.by_period[self.k] = samples
        self.by_period.pop(self.k - self.keep, None)

    def taken(self, i, nbrs):
        """
        Return what receiver i takes this period from its in-neighbours ``nbrs``.

        :returns: (list of (weight, sample), their ids, their stamps in s), as the estimator
            node's inputs.
        """
        used, ids, stamps = [], [], []
        for j, w in nbrs:
            m = self.links.taken(j, i, self.k, self.max_age)
            if m is not None:
                used.append((w, self.by_period[m][j]))
                ids.append(j)
                stamps.append(m * self.period_ns * 1e-9)
        return used, ids, stamps


def run_estimators(cfg, duration_s, agents=None):
    """
    Run only the formation's estimators (no vehicles) in lock-step; return their estimates.

    :param cfg: formation config.
    :param duration_s: simulated seconds.
    :param agents: optional subset of agents (1-based) to run; the others are left out of
        every update, as if they never published.
    :returns: dict with ``t`` and ``est_p``, ``est_psi`` (steps, n).
    """
    leader = make_trajectory(cfg.leader_trajectory)
    ests = _leader_estimators(cfg, gains_from_config(cfg))
    keep = set(agents or range(1, cfg.n + 1))
    period_ns = int(round(1e9 / cfg.estimator_rate_hz))
    sent = Sent(cfg.links, period_ns) if cfg.links.active else None
    log = {'t': [], 'est_p': [], 'est_psi': []}
    for k in range(int(round(duration_s * 1e9 / period_ns)) + 1):
        t = k * period_ns * 1e-9
        log['t'].append(t)
        log['est_p'].append([e.est.p.copy() for e in ests])
        log['est_psi'].append([e.est.psi for e in ests])
        g = graph_index(t, cfg.period_s, len(cfg.graphs))
        step_estimators(ests, cfg, g, leader_information(leader.sample(t), cfg.information),
                        period_ns * 1e-9, keep, t, sent)
    return {k: np.array(v) for k, v in log.items()}


def run_network(graphs, period_s, leader, x_init, y_init, alpha, beta, dt, duration_s):
    """
    Run n second-order sliding-mode estimators on a switching graph.

    Every agent steps in lock-step with the values of its current in-neighbours from the
    previous step (the leader's true state for j = 0).

    :param graphs: list of adjacency matrices (n, n + 1).
    :param period_s: switching period.
    :param leader: callable ``t -> (x0, y0)`` (arrays of the same length k).
    :param x_init: initial estimates, one row per agent.
    :param y_init: initial rate estimates.
    :param alpha: position gain.
    :param beta: rate gain.
    :param dt: step.
    :param duration_s: duration.
    :returns: dict with ``t`` (steps,), ``x`` and ``y`` (steps, n, k), ``x0`` and ``y0``
        (steps, k), ``graph`` (steps,) the active graph index.
    """
    est = [SmcEstimator(x, y, alpha, beta) for x, y in zip(x_init, y_init)]
    steps = int(round(duration_s / dt))
    log = {k: [] for k in ('t', 'x', 'y', 'x0', 'y0', 'graph')}
    for s in range(steps + 1):
        t = s * dt
        x0, y0 = (np.atleast_1d(np.asarray(v, dtype=float)) for v in leader(t))
        g = graph_index(t, period_s, len(graphs))
        log['t'].append(t)
        log['x'].append([e.x.copy() for e in est])
        log['y'].append([e.y.copy() for e in est])
        log['x0'].append(x0)
        log['y0'].append(y0)
        log['graph'].append(g)
        xs = [x0] + [e.x.copy() for e in est]
        ys = [y0] + [e.y.copy() for e in est]
        for i, e in enumerate(est, start=1):
            nb = in_neighbours(graphs[g], i)
            e.step(dt, [(w, xs[j]) for j, w in nb], [(w, ys[j]) for j, w in nb])
    return {k: np.array(v) for k, v in log.items()}


def convergence_time(log, tol):
    """
    Return, per agent, the first time after which its estimate stays within ``tol``.

    :param log: result of :func:`run_network`.
    :param tol: tolerance on the largest component error of x.
    :returns: numpy array (n,), inf where it never settles.
    """
    err = np.abs(log['x'] - log['x0'][:, None, :]).max(axis=2)   # (steps, n)
    out = []
    for i in range(err.shape[1]):
        bad = np.nonzero(err[:, i] > tol)[0]
        if len(bad) == 0:
            out.append(0.0)
        elif bad[-1] == len(err) - 1:
            out.append(float('inf'))
        else:
            out.append(float(log['t'][bad[-1] + 1]))
    return np.array(out)
