"""
Chapter 3 flights: Theorem 3.1 and 3.2 controllers offline and as a node graph.

``chapter3 --controller robust_adaptive`` (or ``saturated_robust_adaptive``) flies the chapter3
scenario (``quad_bringup/config/chapter3.yaml``) as a node graph (clock, simulator, controller
and recorder processes, lock-step, through the harness), then offline from the same files, and
prints for both the summary of :func:`quad_analysis.chapter3_report.summary`; figures like
thesis Figures 3.1-3.4 (Theorem 3.1) or 3.5-3.8 (Theorem 3.2) are drawn from the bag, the
offline run dashed beside it. ``--offline-only`` skips the graph.

``chapter3 --compare`` flies the same scenario offline with the controller's nominal model off
the truth (mass 20 % low: the truth is 1.2 times the nominal; inertia 30 % low), with the
Chapter 2 LQR and both adaptive controllers, and prints the table of RMS position error after
60 s, peak |tau| and thrust range.

The disturbance study (``scripts/fly_chapter3.sh --disturbances``: every controller under
every disturbance profile, :func:`disturbance_metrics`) and the convergence maps
(``--maps [--grid N]``, :mod:`quad_bringup.maps`) are campaigns (:mod:`quad_campaign.studies`).
"""

import argparse
import json
import os
import sys
import time

import numpy as np

from quad_analysis.chapter3_report import (ADAPTIVE, arrays_from_offline, format_summary, plot,
                                           plot_lyapunov, plot_quaternion_errors, read_bag)
from quad_analysis.metrics import sample_at
from quad_core.errors import DomainInUse

from .chapter3_scenario import (SCENARIO, STARTS, floors_for, floors_pass, lyapunov,
                                scenario_for, scenario_summary, truth)
from .graph import single_vehicle_graph
from .domains import closes_contexts_last
from .cli import add_physics_argument, add_run_arguments
from .single import fly_graph, fly_offline, native_overlay

OFF_NOMINAL = {'mass': 1.0 / 1.2, 'inertia': 1.0 / 1.3}


def run_offline(kind, duration_s, start='flying', sim=None, controller=None):
    """
    Fly the chapter3 scenario offline with controller ``kind``.

    :param kind: controller kind.
    :param duration_s: sim seconds.
    :param start: ``flying`` or ``rest``.
    :param sim: optional ``sim_node`` parameter overrides.
    :param controller: optional ``controller_node`` parameter overrides.
    :returns: (arrays, trajectory, wall seconds).
    """
    log, traj, wall = fly_offline(scenario_for(kind, start).with_params(sim, controller),
                                  duration_s)
    return arrays_from_offline(log), traj, wall


def off_nominal_overrides():
    """
    Return the controller overrides of the comparison: nominal model off the truth.

    :returns: ``controller_node`` parameters, for :func:`run_offline`'s ``controller``.
    """
    m, J = truth()
    return {'mass_kg': m * OFF_NOMINAL['mass'],
            'inertia_kgm2': [float(j) for j in J * OFF_NOMINAL['inertia']]}


def compare(duration_s=120.0):
    """
    Fly LQR and both adaptive controllers with the nominal model off; return table rows.

    :param duration_s: sim seconds.
    :returns: list of dicts (controller, rms_error_after_60s_m, peak_abs_torque_nm,
        thrust_min_n, thrust_max_n, final_error_m, final_mass_estimate_kg: NaN for the LQR).
    """
    rows = []
    for kind in ('lqr',) + ADAPTIVE:
        a, _, _ = run_offline(kind, duration_s, controller=off_nominal_overrides())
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


def disturbance_metrics(a):
    """
    Return what the disturbance study keeps of one flight.

    :param a: the flight's arrays (:func:`quad_analysis.chapter3_report.arrays_from_offline`).
    :returns: dict (``error_at_60s_m``, ``error_at_120s_m``: None past the flight's end,
        ``peak_abs_torque_nm``).
    """
    err = np.linalg.norm(a['p'] - a['pd'], axis=1)
    at = {tc: float(sample_at(a['t'], err, [tc])[0]) for tc in (60.0, 120.0)
          if tc <= a['t'][-1] + 1e-9}
    return {'error_at_60s_m': at.get(60.0), 'error_at_120s_m': at.get(120.0),
            'peak_abs_torque_nm': float(np.max(np.abs(a['torque'])))}


def format_disturbance_table(rows):
    """
    Return the disturbance rows as a text table.

    :param rows: one per flight: ``case``, ``controller`` and :func:`disturbance_metrics`
        (the disturbance campaign, :mod:`quad_campaign.studies`).
    :returns: str.
    """
    head = '%-24s %-27s %12s %12s %14s' % (
        'case', 'controller', 'err 60 s m', 'err 120 s m', 'peak |tau| Nm')
    lines = [head, '-' * len(head)]
    for r in rows:
        lines.append('%-24s %-27s %12.4g %12.4g %14.4g'
                     % (r['case'], r['controller'], r['error_at_60s_m'] or float('nan'),
                        r['error_at_120s_m'] or float('nan'), r['peak_abs_torque_nm']))
    return '\n'.join(lines)


def format_table(rows):
    """
    Return the comparison rows as a text table.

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


def run_graph(kind, duration_s, rtf, run_dir, domain_id=None, progress=True, start='flying',
              sim=None):
    """
    Fly the chapter3 scenario as a node graph with a recorder; return the bag's arrays.

    :param kind: controller kind.
    :param duration_s: sim seconds.
    :param rtf: real-time factor target of the clock (0: as fast as possible).
    :param run_dir: run folder (bag, logs).
    :param domain_id: ROS domain (default: the environment's, or 0).
    :param progress: print progress lines.
    :param start: ``flying`` or ``rest``.
    :param sim: optional ``sim_node`` parameter overrides (``physics``).
    :returns: (arrays, real-time factor measured).
    """
    bag = os.path.join(run_dir, 'bag')
    _, run, _, _ = fly_graph(scenario_for(kind, start).with_params(sim), duration_s, rtf,
                             run_dir, domain_id,
                             bag_dir=bag, progress=progress, progress_period_s=10.0)
    return read_bag(bag), run.real_time_factor


def _parser():
    """Return the command line parser of ``chapter3``."""
    ap = argparse.ArgumentParser(description='Chapter 3 flights (Theorems 3.1 and 3.2).')
    ap.add_argument('--controller', default='robust_adaptive', choices=ADAPTIVE)
    ap.add_argument('--start', default='flying', choices=STARTS,
                    help='flying (at the reference speed) or rest (chapter3_rest.yaml)')
    ap.add_argument('--offline-only', action='store_true')
    add_physics_argument(ap)
    ap.add_argument('--compare', action='store_true',
                    help='only the off-nominal comparison LQR / Theorem 3.1 / Theorem 3.2')
    add_run_arguments(ap, 120.0, 0.0)
    return ap


def _study(a):
    """
    Run the offline comparison when the options ask for it.

    (The maps and the disturbance study are campaigns: ``scripts/fly_chapter3.sh --maps`` and
    ``--disturbances`` run :mod:`quad_campaign.studies`.)

    :param a: the parsed command line.
    :returns: exit status, or None when no study was asked for.
    """
    if a.compare:
        print('comparison: true mass %.0f %% above the nominal, inertia %.0f %% above; '
              '%.0f s offline' % ((1 / OFF_NOMINAL['mass'] - 1) * 100,
                                  (1 / OFF_NOMINAL['inertia'] - 1) * 100, a.duration),
              flush=True)
        print(format_table(compare(a.duration)))
        return 0
    return None


@closes_contexts_last
def main(argv=None):
    """Entry point of ``chapter3``."""
    a = _parser().parse_args(argv)
    if a.print_graph:
        g = single_vehicle_graph(scenario_for(a.controller, a.start), a.duration, a.rtf,
                                 bag_dir='bag')
        print('\n'.join(g.command_lines()))
        return 0
    status = _study(a)
    if status is not None:
        return status
    run_dir = a.run_dir or os.path.join('runs', '%s-%s-%s-%s' % (
        SCENARIO, a.controller, a.start, time.strftime('%Y%m%d-%H%M%S')))
    os.makedirs(run_dir, exist_ok=True)
    result = {'controller': a.controller, 'start': a.start, 'duration_s': a.duration,
              'physics': a.physics or 'native'}
    sim = {'physics': a.physics} if a.physics else None
    graph = None
    if not a.offline_only:
        print('chapter3 %s: node graph, %.0f s of sim time, real-time factor target %s'
              % (a.controller, a.duration, a.rtf or 'max'), flush=True)
        try:
            graph, rtf = run_graph(a.controller, a.duration, a.rtf, run_dir, a.domain_id,
                                   start=a.start, sim=sim)
        except DomainInUse as exc:
            print('error: %s' % exc, file=sys.stderr)
            return 2
        result['graph'] = dict(scenario_summary(graph), real_time_factor=rtf)
        print(format_summary('node graph', result['graph']))
    offline, _, wall = run_offline(a.controller, a.duration, start=a.start, sim=sim)
    result['offline'] = dict(scenario_summary(offline), real_time_factor=a.duration / wall)
    print(format_summary('offline lock-step', result['offline']))
    passed, checks = floors_pass(a.controller, result['offline'], a.start)
    if graph is not None:
        diff = np.linalg.norm(graph['p'] - sample_at(offline['t'], offline['p'], graph['t']),
                              axis=1)
        result['max_graph_vs_offline_m'] = float(diff.max())
        print('graph vs offline: %d samples, max position difference %.3g m'
              % (len(graph['t']), diff.max()))
        ok_g, checks_g = floors_pass(a.controller, result['graph'], a.start)
        passed = passed and ok_g
        checks = {'offline': checks, 'graph': checks_g}
    result['floors'] = checks
    result['passed'] = passed
    result['figures'] = plot(graph, offline, a.controller, run_dir,
                             floors_for(a.controller, a.start))
    if a.physics == 'mujoco':
        # (the overlay: the same scenario offline on the native model)
        over = native_overlay(scenario_for(a.controller, a.start).with_params(sim),
                              a.duration, offline['t'], offline['p'], offline['pd'], run_dir)
        result['max_mujoco_vs_native_m'] = over['max_mujoco_vs_native_m']
        result['figures'].append(over['figure'])
        print('MuJoCo vs native (offline): max position difference %.3g m'
              % over['max_mujoco_vs_native_m'])
    return _lyapunov_and_end(a, result, offline, run_dir, passed)


def _lyapunov_and_end(a, result, offline, run_dir, passed):
    """
    Add the offline Lyapunov function (figure and values), write ``metrics.json``, print the end.

    :returns: exit status (0 when the floors held, else 1).
    """
    V = lyapunov(offline, a.controller, a.start)
    result['offline']['lyapunov_at_5_60_120s'] = [
        float(V[min(int(round(tc * 100)), len(V) - 1)].sum()) for tc in (5.0, 60.0, 120.0)]
    result['figures'].append(plot_lyapunov(offline['t'], V, a.controller, run_dir))
    print('offline %s at 5 / 60 / 120 s: %s (tracking part %s)'
          % ('V3' if a.controller == 'robust_adaptive' else 'V5',
             ' / '.join('%.4g' % v for v in result['offline']['lyapunov_at_5_60_120s']),
             ' / '.join('%.3g' % V[min(int(round(tc * 100)), len(V) - 1), 0]
                        for tc in (5.0, 60.0, 120.0))))
    if a.controller == 'saturated_robust_adaptive':
        result['figures'].append(plot_quaternion_errors(offline, run_dir))
    with open(os.path.join(run_dir, 'metrics.json'), 'w') as f:
        json.dump(result, f, indent=2)
    print('figures: %s' % ', '.join(result['figures']))
    print('floors %s: %s' % (json.dumps(floors_for(a.controller, a.start)),
                             'PASS' if passed else 'FAIL'))
    print('run folder: %s' % run_dir)
    return 0 if passed else 1


if __name__ == '__main__':
    sys.exit(main())
