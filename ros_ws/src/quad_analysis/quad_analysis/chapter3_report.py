"""
Chapter 3 summary and figures, from an offline run or any bag (no rclpy).

``chapter3_report BAG`` makes the summary and figures like thesis Figures 3.1-3.4 (Theorem 3.1)
or 3.5-3.8 (Theorem 3.2) from any bag of the topics ``/quadN/odom``, ``/quadN/cmd_wrench`` and
``/quadN/adaptive_diagnostics``.
"""

import os

import numpy as np

from quad_control.base import LIMITS
from quad_control.lyapunov import v3, v5
from quad_core import names
from quad_core.msgs import labelled_values, odometry_to_state, wrench_to_command
from quad_core.trajectories import make_trajectory
from quad_recorder.bag import read_messages

from . import metrics
from .metrics import sample_at
from .plotting import plt


CHECK_TIMES = (20.0, 60.0, 120.0)
FIGURES = {'robust_adaptive': (1, 2, 3, 4), 'saturated_robust_adaptive': (5, 6, 7, 8)}
ADAPTIVE = tuple(FIGURES)


def arrays_from_offline(log):
    """
    Return the Chapter 3 arrays of an offline log (see :func:`summary`).

    :param log: dict from :func:`quad_offline.lockstep.run_lockstep`.
    :returns: dict of arrays.
    """
    info = log['info']
    n = len(log['t'])

    def col(key, width):
        if key not in info[0]:
            return np.full((n, width), np.nan)
        return np.array([np.atleast_1d(i[key]) for i in info], dtype=float).reshape(n, width)
    return {
        't': log['t'], 'p': log['p'], 'pd': log['pd'], 'thrust': log['thrust'],
        'torque': log['torque'], 'q_err': col('q_err', 4),
        'inv_mass_est': col('inv_mass_est', 1)[:, 0],
        'inertia_est': col('inertia_est', 3),
        'q_aux': col('q_aux', 4), 'w_aux': col('w_aux', 3),
        'q_err_thesis': col('q_err_thesis', 4), 'info': info,
        'limits': {name: np.array([name in lim for lim in log['limits']]) for name in LIMITS},
    }


def lyapunov_parts(log, kind, params, mass_kg, inertia_kgm2):
    """
    Return V3 (Theorem 3.1) or V5 (Theorem 3.2) at every step of an offline flight.

    :param log: dict from :func:`quad_offline.lockstep.run_lockstep` (its ``info``).
    :param kind: ``robust_adaptive`` or ``saturated_robust_adaptive``.
    :param params: the controller's parameters (its ``params`` dataclass).
    :param mass_kg: the simulator's mass.
    :param inertia_kgm2: the simulator's inertia diagonal.
    :returns: numpy array (steps, 2): the tracking part (V1 + 2(1 - eta~) + the body-rate
        term, with the mass estimate's) and the inertia estimates' part; V is their sum.
    """
    J = np.asarray(inertia_kgm2, dtype=float)
    fn = v3 if kind == 'robust_adaptive' else v5
    return np.array([fn(i['e_p'], i['e_v'], i, params, float(mass_kg), J, parts=True)
                     for i in log['info']])


def meets_floors(s, floors):
    """
    Return whether a summary meets floors (and its thrust stayed positive).

    :param s: summary dict (:func:`summary`).
    :param floors: dict name -> upper bound.
    :returns: (bool, dict of checked values).
    """
    checks = {}
    ok = s['thrust_min_n'] > 0.0
    for key, bound in floors.items():
        v = s.get(key)
        checks[key] = v
        ok = ok and v is not None and v <= bound
    return ok, checks


def plot_lyapunov(t, V, kind, out_dir):
    """
    Draw V3 or V5 along a flight (log scale) as ``lyapunov_<V>.png``.

    :param t: times.
    :param V: values from :func:`lyapunov_parts`.
    :param kind: controller kind.
    :param out_dir: folder.
    :returns: file name.
    """
    v = 'V3' if kind == 'robust_adaptive' else 'V5'
    name = 'lyapunov_%s.png' % v
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.semilogy(t, np.maximum(V.sum(axis=1), 1e-12), label=v)
    ax.semilogy(t, np.maximum(V[:, 0], 1e-12), '--', label='tracking part')
    ax.semilogy(t, np.maximum(V[:, 1], 1e-12), ':', label='inertia-estimate part')
    ax.set_xlabel('t (s)')
    ax.set_ylabel(v)
    ax.set_title('%s along the offline flight (%s)' % (v, kind))
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, name), dpi=110)
    plt.close(fig)
    return name


def plot_quaternion_errors(a, out_dir):
    """
    Draw the two error quaternions of Theorem 3.2, one above the other.

    The thesis's Figure 3.6 quantity q_d^-1 (x) q beside the error the law and the bound (3.46)
    use, q~ = q_d^-1 (x) q_a^-1 (x) q (offline arrays).

    :param a: arrays of :func:`arrays_from_offline` of a Theorem 3.2 flight.
    :param out_dir: folder.
    :returns: file name.
    """
    name = 'fig3_6b_quaternion_errors_compared.png'
    fig, axes = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for ax, key, title in ((axes[0], 'q_err_thesis', 'q_d^-1 (x) q (thesis Figure 3.6)'),
                           (axes[1], 'q_err', 'q~ = q_d^-1 (x) q_a^-1 (x) q, used in (3.46)')):
        for j, c in enumerate(('eta', 'eps1', 'eps2', 'eps3')):
            ax.plot(a['t'], a[key][:, j], color='C%d' % j, label=c)
        ax.set_title(title)
        ax.legend(fontsize=8)
    axes[-1].set_xlabel('t (s)')
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, name), dpi=110)
    plt.close(fig)
    return name


def summary(a, true_mass, true_inertia, torque_limit_nm):
    """
    Return the Chapter 3 figures of one flight.

    :param a: dict of arrays ``t, p, pd, thrust, torque, q_err, inv_mass_est, inertia_est``
        and ``limits`` (name -> bool array).
    :param true_mass: simulator's mass (kg).
    :param true_inertia: simulator's inertia diagonal.
    :param torque_limit_nm: the simulator's torque clamp per axis
        (:func:`quad_bringup.chapter3_scenario.sim_torque_limit`):
        ``simulator_torque_clamped_steps`` counts the steps whose commanded torque it cut (the
        controller's ``max_abs_torque_nm`` is what was asked).
    :returns: dict.
    """
    t = np.asarray(a['t'])
    period_s = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    err = np.linalg.norm(a['p'] - a['pd'], axis=1)
    qv = np.linalg.norm(a['q_err'][:, 1:], axis=1)
    out = {'t_end_s': float(t[-1]), 'samples': int(len(t))}
    for tc in CHECK_TIMES:
        if tc <= t[-1] + 1e-9:
            out['position_error_at_%gs_m' % tc] = float(sample_at(t, err, [tc])[0])
            out['q_err_vector_at_%gs' % tc] = float(sample_at(t, qv, [tc])[0])
    late = t >= CHECK_TIMES[-1] - 1e-9
    out['position_error_after_120s_m'] = float(err[late].max()) if late.any() else None
    settled = t >= 10.0 - 1e-9
    # the thesis's bound on the vector part of q~ (0.05), once the first 10 s are flown
    out['q_err_vector_max_after_10s'] = float(qv[settled].max()) if settled.any() else None
    out['thrust_min_n'] = float(np.min(a['thrust']))
    out['thrust_max_n'] = float(np.max(a['thrust']))
    out['max_abs_torque_nm'] = float(np.max(np.abs(a['torque'])))
    limit = float(torque_limit_nm)
    out['simulator_torque_limit_nm'] = limit
    out['simulator_torque_clamped_steps'] = int((np.abs(a['torque']) > limit).any(axis=1).sum())
    out['final_mass_estimate_kg'] = float(1.0 / a['inv_mass_est'][-1])
    out['true_mass_kg'] = float(true_mass)
    out['final_inertia_estimate_kgm2'] = [float(x) for x in a['inertia_est'][-1]]
    out['true_inertia_kgm2'] = [float(x) for x in true_inertia]
    out['limit_active_s'] = {name: float(flags.sum() * period_s)
                             for name, flags in a['limits'].items() if flags.any()}
    return out


def read_bag(bag_dir, namespace='/quad1', trajectory='chapter3'):
    """
    Read a Chapter 3 bag into the arrays of :func:`summary`, at the stamps with all three.

    :param bag_dir: bag directory.
    :param namespace: vehicle namespace.
    :param trajectory: reference trajectory name (for ``pd``).
    :returns: dict of arrays.
    :raises ValueError: when no instant has odometry, command and diagnostics.
    """
    odom, cmd, diag = {}, {}, {}
    rel = {namespace + '/' + r: r for r in (names.ODOM, names.CMD_WRENCH,
                                            names.ADAPTIVE_DIAGNOSTICS)}
    for topic, _, m in read_messages(bag_dir, rel):
        kind = rel[topic]
        if kind == names.ODOM:
            parsed = odometry_to_state(m)
            if parsed:
                odom[parsed[0]] = parsed[1].p
        elif kind == names.CMD_WRENCH:
            t_ns, f, tau = wrench_to_command(m)
            cmd[t_ns] = (f, tau)
        else:
            values = labelled_values(m)
            diag[int(round(values['t_s'] * 1e9))] = values
    stamps = sorted(set(odom) & set(cmd) & set(diag))
    if not stamps:
        raise ValueError('%s: no instant with odometry, command and adaptive diagnostics'
                         % bag_dir)
    traj = make_trajectory(trajectory)
    d = [diag[s] for s in stamps]

    def cols(*keys):
        return np.array([[x.get(k, np.nan) for k in keys] for x in d])
    return {
        't': np.array(stamps) * 1e-9,
        'p': np.array([odom[s] for s in stamps]),
        'pd': np.array([traj.sample(s * 1e-9).p for s in stamps]),
        'thrust': np.array([cmd[s][0] for s in stamps]),
        'torque': np.array([cmd[s][1] for s in stamps]),
        'q_err': cols('q_err_w', 'q_err_x', 'q_err_y', 'q_err_z'),
        'inv_mass_est': cols('inv_mass_est')[:, 0],
        'inertia_est': cols('inertia_est_x', 'inertia_est_y', 'inertia_est_z'),
        'limits': {n: cols('limit_' + n)[:, 0] > 0.5 for n in LIMITS},
    }


def _components(ax, runs, values, labels):
    """
    Plot each component of ``values(run)`` for every run in its style, labelled once.

    :param ax: matplotlib axes.
    :param runs: (arrays, line style) per run, the graph's first.
    :param values: ``values(arrays)`` -> (stamps, components).
    :param labels: one label per component.
    """
    for r, style in runs:
        v = values(r)
        for j, label in enumerate(labels):
            ax.plot(r['t'], v[:, j], style, color='C%d' % j,
                    label=label if style == '-' or len(runs) == 1 else None)


def plot(graph, offline, kind, out_dir, bounds=None):
    """
    Draw the figures of thesis Figures 3.1-3.4 (or 3.5-3.8) as PNG files.

    :param graph: arrays of the node-graph run (or of any bag), or None.
    :param offline: arrays of the offline run (dashed), or None.
    :param kind: controller kind (picks the figure numbers).
    :param out_dir: output folder.
    :param bounds: the limits the flight was held to, drawn (``thrust_max_n``: M_f,
        ``max_abs_torque_nm``), e.g. its floors; None: none drawn.
    :returns: list of file names.
    """
    nums = FIGURES.get(kind, (1, 2, 3, 4))
    bounds = bounds or {}
    runs = [(r, style) for r, style in ((graph, '-'), (offline, '--')) if r is not None]
    names = []

    def save(fig, num, what):
        name = 'fig3_%d_%s.png' % (num, what)
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, name), dpi=110)
        plt.close(fig)
        names.append(name)
    fig, ax = plt.subplots(figsize=(7, 4))
    _components(ax, runs, lambda r: r['p'] - r['pd'],
                ['p%d - pd%d' % (j + 1, j + 1) for j in range(3)])
    ax.set_xlabel('t (s)')
    ax.set_ylabel('position error (m)')
    ax.set_title('Figure 3.%d: p - pd (%s; dashed: offline)' % (nums[0], kind))
    ax.legend()
    save(fig, nums[0], 'position_error')
    fig, ax = plt.subplots(figsize=(7, 4))
    _components(ax, runs, lambda r: r['q_err'], ('eta~', 'eps~1', 'eps~2', 'eps~3'))
    ax.set_xlabel('t (s)')
    ax.set_ylabel('q~')
    ax.set_title('Figure 3.%d: tracking-error quaternion q~' % nums[1])
    ax.legend()
    save(fig, nums[1], 'quaternion_error')
    fig, ax = plt.subplots(figsize=(7, 4))
    for r, style in runs:
        ax.plot(r['t'], r['thrust'], style, color='C0')
    ax.set_xlabel('t (s)')
    if 'thrust_max_n' in bounds:
        ax.axhline(bounds['thrust_max_n'], color='k', lw=0.8, ls=':', label='M_f')
        ax.legend()
    ax.set_ylabel('f (N)')
    ax.set_title('Figure 3.%d: thrust f' % nums[2])
    save(fig, nums[2], 'thrust')
    fig, ax = plt.subplots(figsize=(7, 4))
    _components(ax, runs, lambda r: r['torque'], ['tau%d' % (j + 1) for j in range(3)])
    ax.set_xlabel('t (s)')
    if 'max_abs_torque_nm' in bounds:
        for sign in (1, -1):
            ax.axhline(sign * bounds['max_abs_torque_nm'], color='k', lw=0.8, ls=':')
    ax.set_ylabel('tau (N m)')
    ax.set_title('Figure 3.%d: torque tau' % nums[3])
    ax.legend()
    save(fig, nums[3], 'torque')
    return names


def format_summary(title, s):
    """
    Return a printable block of a Chapter 3 summary.

    :param title: heading.
    :param s: dict from :func:`summary`.
    :returns: str.
    """
    return metrics.format_summary(title, s, 32)
