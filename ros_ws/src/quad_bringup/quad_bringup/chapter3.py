"""Chapter 3 flights: Theorem 3.1 and 3.2 controllers offline and as a node graph.

``chapter3 --controller robust_adaptive`` (or ``saturated_robust_adaptive``) flies the chapter3
scenario (``quad_bringup/config/chapter3.yaml``) as a node graph (clock, simulator, controller
and recorder processes, lock-step), then offline from the same files, and prints for both: the
position error and the tracking-error quaternion's vector part at 20, 60 and 120 s, thrust min
and max, the largest |tau_j|, the final estimates beside the true values, and how long each
limit was active; figures like thesis Figures 3.1-3.4 (Theorem 3.1) or 3.5-3.8 (Theorem 3.2)
are drawn from the bag, the offline run dashed beside it. ``--offline-only`` skips the graph.

``chapter3 --compare`` flies the same scenario offline with the controller's nominal model off
the truth (mass 20 % low: the truth is 1.2 times the nominal; inertia 30 % low), with the
Chapter 2 LQR and both adaptive controllers, and prints the table of RMS position error after
60 s, peak |tau| and thrust range.

``chapter3_report BAG`` makes the figures and summary from any bag of the topics
``/quadN/odom``, ``/quadN/cmd_wrench`` and ``/quadN/adaptive_diagnostics``.
"""

import argparse
import json
import os
import sys
import time

import numpy as np

from quad_control.base import LIMITS

CHECK_TIMES = (20.0, 60.0, 120.0)
FIGURES = {'robust_adaptive': (1, 2, 3, 4), 'saturated_robust_adaptive': (5, 6, 7, 8)}
ADAPTIVE = tuple(FIGURES)
SCENARIO = 'chapter3'
OFF_NOMINAL = {'mass': 1.0 / 1.2, 'inertia': 1.0 / 1.3}
FLOORS = {'robust_adaptive': {'position_error_after_120s_m': 0.05},
          'saturated_robust_adaptive': {'thrust_max_n': 12.0, 'max_abs_torque_nm': 0.05}}


def truth():
    """Return the simulator's true mass and inertia of the chapter3 scenario.

    :returns: (mass_kg, inertia_kgm2 array).
    """
    from .scenario import node_params, scenario_files
    sp = node_params(scenario_files(SCENARIO), 'quad_sim')
    return float(sp['mass_kg']), np.asarray(sp['inertia_kgm2'], dtype=float)


def arrays_from_offline(log):
    """Return the Chapter 3 arrays of an offline log (see :func:`summary`).

    :param log: dict from :func:`quad_bringup.offline.run_lockstep`.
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
        'limits': {name: np.array([name in lim for lim in log['limits']]) for name in LIMITS},
    }


def summary(a, true_mass, true_inertia):
    """Return the figures of issue item 3 for one flight.

    :param a: dict of arrays ``t, p, pd, thrust, torque, q_err, inv_mass_est, inertia_est``
        and ``limits`` (name -> bool array).
    :param true_mass: simulator's mass (kg).
    :param true_inertia: simulator's inertia diagonal.
    :returns: dict.
    """
    from .metrics import sample_at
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
    out['thrust_min_n'] = float(np.min(a['thrust']))
    out['thrust_max_n'] = float(np.max(a['thrust']))
    out['max_abs_torque_nm'] = float(np.max(np.abs(a['torque'])))
    out['final_mass_estimate_kg'] = float(1.0 / a['inv_mass_est'][-1])
    out['true_mass_kg'] = float(true_mass)
    out['final_inertia_estimate_kgm2'] = [float(x) for x in a['inertia_est'][-1]]
    out['true_inertia_kgm2'] = [float(x) for x in true_inertia]
    out['limit_active_s'] = {name: float(flags.sum() * period_s)
                             for name, flags in a['limits'].items() if flags.any()}
    return out


def floors_pass(kind, s):
    """Return whether a summary meets the floors of its controller.

    :param kind: controller kind.
    :param s: summary dict.
    :returns: (bool, dict of checked values).
    """
    checks = {}
    ok = s['thrust_min_n'] > 0.0
    for key, bound in FLOORS.get(kind, {}).items():
        v = s.get(key)
        checks[key] = v
        ok = ok and v is not None and v <= bound
    return ok, checks


def run_offline(kind, duration_s, overrides=None):
    """Fly the chapter3 scenario offline with controller ``kind``.

    :param kind: controller kind.
    :param duration_s: sim seconds.
    :param overrides: optional parameter overrides per node.
    :returns: (arrays, trajectory, wall seconds).
    """
    from .offline import run_scenario
    ov = {k: dict(v) for k, v in (overrides or {}).items()}
    ov.setdefault('quad_controller', {})['controller'] = kind
    wall = time.monotonic()
    log, traj = run_scenario(SCENARIO, duration_s, overrides=ov)
    return arrays_from_offline(log), traj, time.monotonic() - wall


def off_nominal_overrides():
    """Return the controller overrides of the comparison: nominal model off the truth.

    :returns: dict for :func:`run_offline`.
    """
    m, J = truth()
    return {'quad_controller': {'mass_kg': m * OFF_NOMINAL['mass'],
                                'inertia_kgm2': [float(j) for j in J * OFF_NOMINAL['inertia']]}}


def compare(duration_s=120.0):
    """Fly LQR and both adaptive controllers with the nominal model off; return table rows.

    :param duration_s: sim seconds.
    :returns: list of dicts (controller, rms_error_after_60s_m, peak_abs_torque_nm,
        thrust_min_n, thrust_max_n, final_error_m, final_mass_estimate_kg: NaN for the LQR).
    """
    rows = []
    for kind in ('lqr',) + ADAPTIVE:
        a, _, _ = run_offline(kind, duration_s, off_nominal_overrides())
        err = np.linalg.norm(a['p'] - a['pd'], axis=1)
        late = a['t'] >= 60.0 - 1e-9
        ok = bool(np.all(np.isfinite(err)))
        rows.append({'controller': kind,
                     'rms_error_after_60s_m': float(np.sqrt(np.mean(err[late] ** 2))) if ok
                     else float('nan'),
                     'peak_abs_torque_nm': float(np.max(np.abs(a['torque']))),
                     'thrust_min_n': float(np.min(a['thrust'])),
                     'thrust_max_n': float(np.max(a['thrust'])),
                     'final_error_m': float(err[-1]),
                     'final_mass_estimate_kg': float(1.0 / a['inv_mass_est'][-1])})
    return rows


def format_table(rows):
    """Return the comparison rows as a text table.

    :param rows: from :func:`compare`.
    :returns: str.
    """
    head = '%-27s %14s %14s %16s %14s %12s' % (
        'controller', 'RMS err >60s m', 'peak |tau| Nm', 'thrust range N', 'final err m',
        'final 1/beta')
    lines = [head, '-' * len(head)]
    for r in rows:
        lines.append('%-27s %14.4g %14.4g %7.3f..%-7.3f %14.4g %12.4g'
                     % (r['controller'], r['rms_error_after_60s_m'], r['peak_abs_torque_nm'],
                        r['thrust_min_n'], r['thrust_max_n'], r['final_error_m'],
                        r['final_mass_estimate_kg']))
    return '\n'.join(lines)


def read_bag(bag_dir, namespace='/quad1', trajectory='chapter3'):
    """Read a Chapter 3 bag into the arrays of :func:`summary`, at the stamps with all three.

    :param bag_dir: bag directory.
    :param namespace: vehicle namespace.
    :param trajectory: reference trajectory name (for ``pd``).
    :returns: dict of arrays.
    """
    from pathlib import Path

    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    from quad_core.trajectories import make_trajectory

    def ns(stamp):
        return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)
    odom, cmd, diag = {}, {}, {}
    labels = None
    topics = {namespace + '/odom', namespace + '/cmd_wrench', namespace + '/adaptive_diagnostics'}
    with AnyReader([Path(bag_dir)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as rd:
        conns = [c for c in rd.connections if c.topic in topics]
        for conn, _, raw in rd.messages(connections=conns):
            m = rd.deserialize(raw, conn.msgtype)
            kind = conn.topic.rsplit('/', 1)[1]
            if kind == 'odom':
                o = m.pose.pose.position
                odom[ns(m.header.stamp)] = np.array([o.x, o.y, o.z])
            elif kind == 'cmd_wrench':
                w = m.wrench
                cmd[ns(m.header.stamp)] = (w.force.z, np.array([w.torque.x, w.torque.y,
                                                                w.torque.z]))
            else:
                labels = labels or [d.label for d in m.layout.dim]
                values = dict(zip(labels, m.data))
                diag[int(round(values['t_s'] * 1e9))] = values
    stamps = sorted(set(odom) & set(cmd) & set(diag))
    if not stamps:
        raise ValueError('%s: no instant with odometry, command and adaptive diagnostics'
                         % bag_dir)
    traj = make_trajectory(trajectory)
    d = [diag[s] for s in stamps]

    def cols(*names):
        return np.array([[x.get(n, np.nan) for n in names] for x in d])
    inertia = cols('inertia_est_x', 'inertia_est_y', 'inertia_est_z')
    return {
        't': np.array(stamps) * 1e-9,
        'p': np.array([odom[s] for s in stamps]),
        'pd': np.array([traj.sample(s * 1e-9).p for s in stamps]),
        'thrust': np.array([cmd[s][0] for s in stamps]),
        'torque': np.array([cmd[s][1] for s in stamps]),
        'q_err': cols('q_err_w', 'q_err_x', 'q_err_y', 'q_err_z'),
        'inv_mass_est': cols('inv_mass_est')[:, 0],
        'inertia_est': inertia,
        'limits': {n: cols('limit_' + n)[:, 0] > 0.5 for n in LIMITS},
    }


def plot(graph, offline, kind, out_dir):
    """Draw the figures of thesis Figures 3.1-3.4 (or 3.5-3.8) as PNG files.

    :param graph: arrays of the node-graph run (or of any bag), or None.
    :param offline: arrays of the offline run (dashed), or None.
    :param kind: controller kind (picks the figure numbers).
    :param out_dir: output folder.
    :returns: list of file names.
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    nums = FIGURES.get(kind, (1, 2, 3, 4))
    runs = [(r, style) for r, style in ((graph, '-'), (offline, '--')) if r is not None]
    names = []

    def save(fig, num, what):
        name = 'fig3_%d_%s.png' % (num, what)
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, name), dpi=110)
        plt.close(fig)
        names.append(name)
    fig, ax = plt.subplots(figsize=(7, 4))
    for r, style in runs:
        for j, c in enumerate('xyz'):
            ax.plot(r['t'], r['p'][:, j] - r['pd'][:, j], style, color='C%d' % j,
                    label='p%d - pd%d' % (j + 1, j + 1) if style == '-' or len(runs) == 1
                    else None)
    ax.set_xlabel('t (s)')
    ax.set_ylabel('position error (m)')
    ax.set_title('Figure 3.%d: p - pd (%s; dashed: offline)' % (nums[0], kind))
    ax.legend()
    save(fig, nums[0], 'position_error')
    fig, ax = plt.subplots(figsize=(7, 4))
    for r, style in runs:
        for j, c in enumerate(('eta~', 'eps~1', 'eps~2', 'eps~3')):
            ax.plot(r['t'], r['q_err'][:, j], style, color='C%d' % j,
                    label=c if style == '-' or len(runs) == 1 else None)
    ax.set_xlabel('t (s)')
    ax.set_ylabel('q~')
    ax.set_title('Figure 3.%d: tracking-error quaternion q~' % nums[1])
    ax.legend()
    save(fig, nums[1], 'quaternion_error')
    fig, ax = plt.subplots(figsize=(7, 4))
    for r, style in runs:
        ax.plot(r['t'], r['thrust'], style, color='C0')
    ax.set_xlabel('t (s)')
    bounds = FLOORS.get(kind, {})
    if 'thrust_max_n' in bounds:
        ax.axhline(bounds['thrust_max_n'], color='k', lw=0.8, ls=':', label='M_f')
        ax.legend()
    ax.set_ylabel('f (N)')
    ax.set_title('Figure 3.%d: thrust f' % nums[2])
    save(fig, nums[2], 'thrust')
    fig, ax = plt.subplots(figsize=(7, 4))
    for r, style in runs:
        for j in range(3):
            ax.plot(r['t'], r['torque'][:, j], style, color='C%d' % j,
                    label='tau%d' % (j + 1) if style == '-' or len(runs) == 1 else None)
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
    """Return a printable block of a Chapter 3 summary.

    :param title: heading.
    :param s: dict from :func:`summary`.
    :returns: str.
    """
    from .metrics import format_summary as fmt
    return fmt(title, s, 32)


def run_graph(kind, duration_s, rtf, run_dir, domain_id=None, progress=True):
    """Fly the chapter3 scenario as a node graph with a recorder; return the bag's arrays.

    :param kind: controller kind.
    :param duration_s: sim seconds.
    :param rtf: real-time factor target of the clock (0: as fast as possible).
    :param run_dir: run folder (bag, logs).
    :param domain_id: ROS domain (default: the environment's, or 0).
    :param progress: print progress lines.
    :returns: (arrays, real-time factor measured).
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from quad_core.trajectories import make_trajectory

    from .flight import Monitor, start_graph
    from .procs import check_alive, isolated_env, stop_all
    from .scenario import scenario_files
    files = scenario_files(SCENARIO)
    if domain_id is None:
        domain_id = int(os.environ.get('ROS_DOMAIN_ID', '0'))
    env = isolated_env(domain_id)
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    bag = os.path.join(run_dir, 'bag')
    topics = ['/quad1/odom', '/quad1/cmd_wrench', '/quad1/adaptive_diagnostics',
              '/quad1/attitude_error']
    traj = make_trajectory('chapter3')
    rclpy.init()
    mon = Monitor('/quad1')
    ex = SingleThreadedExecutor()
    ex.add_node(mon.node)
    procs = start_graph(SCENARIO, files, duration_s, rtf, env, os.path.join(run_dir, 'logs'),
                        overrides={'quad_controller': {'controller': kind}},
                        record=(bag, topics))
    wall0, next_print = None, 0.0
    try:
        mon.announce_when_matched(ex)
        while procs['clock'].poll() is None:
            ex.spin_once(timeout_sec=0.05)
            check_alive(procs)
            if mon.odom:
                wall0 = wall0 or time.monotonic()
                t_ns = max(mon.odom)
                if progress and t_ns * 1e-9 >= next_print:
                    next_print += 10.0
                    err = float(np.linalg.norm(mon.odom[t_ns].p - traj.sample(t_ns * 1e-9).p))
                    el = max(time.monotonic() - wall0, 1e-9)
                    print('  sim t=%6.1f s  real-time factor %.2f  position error %.3g m'
                          % (t_ns * 1e-9, t_ns * 1e-9 / el, err), flush=True)
        wall = time.monotonic() - (wall0 or time.monotonic())
    finally:
        rec = [p for k, p in procs.items() if k == 'recorder']
        stop_all([p for k, p in procs.items() if k != 'recorder'])
        stop_all(rec)
        mon.node.destroy_node()
        rclpy.try_shutdown()
    a = read_bag(bag)
    return a, float(a['t'][-1] / wall) if wall > 0 else None


def main(argv=None):
    """Entry point of ``chapter3``."""
    ap = argparse.ArgumentParser(description='Chapter 3 flights (Theorems 3.1 and 3.2).')
    ap.add_argument('--controller', default='robust_adaptive', choices=ADAPTIVE)
    ap.add_argument('--duration', type=float, default=120.0, help='sim seconds')
    ap.add_argument('--rtf', type=float, default=0.0,
                    help='real-time factor of the clock (0: as fast as possible)')
    ap.add_argument('--offline-only', action='store_true')
    ap.add_argument('--compare', action='store_true',
                    help='only the off-nominal comparison LQR / Theorem 3.1 / Theorem 3.2')
    ap.add_argument('--run-dir', default=None)
    ap.add_argument('--domain-id', type=int, default=None)
    a = ap.parse_args(argv)
    if a.compare:
        print('comparison: true mass %.0f %% above the nominal, inertia %.0f %% above; '
              '%.0f s offline' % ((1 / OFF_NOMINAL['mass'] - 1) * 100,
                                  (1 / OFF_NOMINAL['inertia'] - 1) * 100, a.duration),
              flush=True)
        rows = compare(a.duration)
        print(format_table(rows))
        return 0
    run_dir = a.run_dir or os.path.join('runs', '%s-%s-%s' % (
        SCENARIO, a.controller, time.strftime('%Y%m%d-%H%M%S')))
    os.makedirs(run_dir, exist_ok=True)
    m, J = truth()
    result = {'controller': a.controller, 'duration_s': a.duration}
    graph = None
    if not a.offline_only:
        print('chapter3 %s: node graph, %.0f s of sim time, real-time factor target %s'
              % (a.controller, a.duration, a.rtf or 'max'), flush=True)
        graph, rtf = run_graph(a.controller, a.duration, a.rtf, run_dir, a.domain_id)
        result['graph'] = dict(summary(graph, m, J), real_time_factor=rtf)
        print(format_summary('node graph', result['graph']))
    offline, _, wall = run_offline(a.controller, a.duration)
    result['offline'] = dict(summary(offline, m, J),
                             real_time_factor=a.duration / wall)
    print(format_summary('offline lock-step', result['offline']))
    passed, checks = floors_pass(a.controller, result['offline'])
    if graph is not None:
        from .metrics import sample_at
        diff = np.linalg.norm(graph['p'] - sample_at(offline['t'], offline['p'], graph['t']),
                              axis=1)
        result['max_graph_vs_offline_m'] = float(diff.max())
        print('graph vs offline: %d samples, max position difference %.3g m'
              % (len(graph['t']), diff.max()))
        ok_g, checks_g = floors_pass(a.controller, result['graph'])
        passed = passed and ok_g
        checks = {'offline': checks, 'graph': checks_g}
    result['floors'] = checks
    result['passed'] = passed
    result['figures'] = plot(graph, offline, a.controller, run_dir)
    with open(os.path.join(run_dir, 'metrics.json'), 'w') as f:
        json.dump(result, f, indent=2)
    print('figures: %s' % ', '.join(result['figures']))
    print('floors %s: %s' % (json.dumps(FLOORS[a.controller]), 'PASS' if passed else 'FAIL'))
    print('run folder: %s' % run_dir)
    return 0 if passed else 1


def report_main(argv=None):
    """Entry point of ``chapter3_report``: figures and summary of a Chapter 3 bag."""
    ap = argparse.ArgumentParser(description='Report of a Chapter 3 bag.')
    ap.add_argument('bag', help='bag directory (metadata.yaml inside)')
    ap.add_argument('--controller', default='robust_adaptive', choices=ADAPTIVE,
                    help='picks the thesis figure numbers')
    ap.add_argument('--out', default=None, help='output folder (default: the bag\'s parent)')
    a = ap.parse_args(argv)
    out = a.out or os.path.dirname(os.path.abspath(a.bag.rstrip('/')))
    os.makedirs(out, exist_ok=True)
    arr = read_bag(a.bag)
    m, J = truth()
    s = summary(arr, m, J)
    print(format_summary('bag %s' % a.bag, s))
    print('figures: %s' % ', '.join(plot(arr, None, a.controller, out)))
    return 0


if __name__ == '__main__':
    sys.exit(main())
