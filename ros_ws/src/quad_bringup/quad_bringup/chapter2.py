"""
The Chapter 2 flight (LQR tracking, thesis section 2.4) as a node graph, beside offline.

Runs the ``chapter2`` description (:func:`quad_bringup.graph.single_vehicle_graph`: clock,
simulator and controller processes) through the harness, records odometry and commands in
the observer, prints progress (sim time, real-time factor, position error), and after the
clock has run its duration prints the Chapter 2 summary beside the offline lock-step run of
the same configuration, compared at the same sim times, and draws thesis Figures 2.2-2.5 in the
run folder (graph solid, offline dashed). Exit status 1 if a floor is not met.
"""

import argparse
import json
import os
import sys
import time

import numpy as np

from quad_analysis import chapter2_report as ch2
from quad_analysis.metrics import flight_summary, format_summary, sample_at
from quad_core.errors import DomainInUse

from .graph import single_vehicle_graph
from .domains import closes_contexts_last
from .cli import add_physics_argument, add_run_arguments
from .scenario import Scenario
from .single import fly_graph, fly_offline, native_overlay

FLOORS = {'graph_error_after_20s_m': 0.02, 'offline_error_after_20s_m': 1e-3,
          'graph_vs_offline_m': 0.02}


def run_flight(scenario='chapter2', duration_s=60.0, rtf=1.0, run_dir=None, domain_id=None,
               progress=True, lockstep=True, physics=None):
    """
    Fly the scenario as a node graph and compare it with the offline run.

    :param scenario: scenario name.
    :param duration_s: sim seconds.
    :param rtf: real-time factor for the clock (0: as fast as possible).
    :param run_dir: output folder (default ``runs/<scenario>-<time>``).
    :param domain_id: ROS_DOMAIN_ID for the graph (default: the environment's, or 0).
    :param progress: print progress lines.
    :param lockstep: lock-step stepping.
    :param physics: the simulator's engine, ``native`` or ``mujoco`` (graph and offline
        alike), or None: the scenario's.
    :returns: (result dict, passed bool).
    """
    run_dir = run_dir or os.path.join('runs', '%s-%s' % (scenario, time.strftime('%Y%m%d-%H%M%S')))
    name = scenario
    if physics is not None:
        scenario = Scenario(scenario, sim={'physics': physics})
    obs, run, h, _ = fly_graph(scenario, duration_s, rtf, run_dir, domain_id,
                               progress=progress, lockstep=lockstep)
    t, p, psi, thrust = obs.arrays()
    traj = obs.reference
    graph = flight_summary(t, p, psi, thrust, traj)
    graph['real_time_factor'] = run.real_time_factor
    log, _, offline_wall = fly_offline(scenario, duration_s)
    offline = flight_summary(log['t'], log['p'], log['psi'], log['thrust'], traj,
                             limits=log['limits'])
    offline['real_time_factor'] = duration_s / offline_wall
    p_off = sample_at(log['t'], log['p'], t)
    diff = np.linalg.norm(p - p_off, axis=1)
    compare = {'max_graph_vs_offline_m': float(diff.max()),
               'samples_compared': int(len(t)),
               'samples_missing': int(len(log['t']) - len(t)),
               'missing_at_s': sorted(set(np.round(log['t'], 3)) - set(np.round(t, 3)))[:10]}
    settle = 'max_error_after_20s_m'
    checks = {
        'graph_error_after_20s_m': graph.get(settle),
        'offline_error_after_20s_m': offline.get(settle),
        'graph_vs_offline_m': compare['max_graph_vs_offline_m'],
    }
    passed = all(v is not None and v < FLOORS[k] for k, v in checks.items())
    passed = passed and offline['thrust_min_n'] > 0.0 and graph['thrust_min_n'] > 0.0
    figures = ch2.plot(ch2.arrays(t, p, psi, thrust, obs.torques(), traj),
                       ch2.arrays(log['t'], log['p'], log['psi'], log['thrust'], log['torque'],
                                  traj), run_dir)
    if physics == 'mujoco':
        # (the overlay: the same scenario offline on the native model)
        over = native_overlay(scenario, duration_s, log['t'], log['p'],
                              np.array([traj.sample(x).p for x in log['t']]), run_dir)
        compare['max_mujoco_vs_native_m'] = over['max_mujoco_vs_native_m']
        figures.append(over['figure'])
    result = {'scenario': name, 'physics': physics or 'native', 'duration_s': duration_s,
              'graph': graph,
              'offline': offline, 'compare': compare, 'floors': FLOORS, 'passed': passed,
              'figures': figures,
              'clock_log_tail': h.log_text('clock').strip().splitlines()[-1:]}
    with open(os.path.join(run_dir, 'metrics.json'), 'w') as f:
        json.dump(result, f, indent=2)
    return result, passed


@closes_contexts_last
def main(argv=None):
    """Entry point of ``flight``."""
    ap = argparse.ArgumentParser(description='Fly the Chapter 2 scenario as a ROS 2 node graph.')
    ap.add_argument('--scenario', default='chapter2')
    add_physics_argument(ap)
    add_run_arguments(ap, 60.0, 1.0)
    a = ap.parse_args(argv)
    if a.print_graph:
        print('\n'.join(single_vehicle_graph(a.scenario, a.duration, a.rtf).command_lines()))
        return 0
    print('flight %s: %.0f s of sim time, real-time factor target %s'
          % (a.scenario, a.duration, a.rtf or 'max'), flush=True)
    try:
        result, passed = run_flight(a.scenario, a.duration, a.rtf, a.run_dir, a.domain_id,
                                    physics=a.physics)
    except DomainInUse as exc:
        print('error: %s' % exc, file=sys.stderr)
        return 2
    print(format_summary('node graph', result['graph']))
    print(format_summary('offline lock-step', result['offline']))
    print(format_summary('graph vs offline (same sim times)', result['compare']))
    print('figures: %s' % ', '.join(result['figures']))
    print('floors %s: %s' % (json.dumps(FLOORS), 'PASS' if passed else 'FAIL'))
    return 0 if passed else 1


if __name__ == '__main__':
    sys.exit(main())
