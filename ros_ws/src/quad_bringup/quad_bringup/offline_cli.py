"""
``scripts/offline.sh``: fly a scenario offline (no ROS graph) and print its summary.

``offline --scenario chapter2|chapter3|formation --duration S [--config FILE]
[--controller KIND]`` runs :mod:`quad_offline.lockstep` with the scenario's files and prints
the summary the node-graph run prints for its offline half. (``scripts/offline.sh --scenario
formation --sweep-graphs N`` is the digraph campaign, :mod:`quad_campaign.studies`.)
"""

import argparse
import sys
import time

from quad_core.config import ConfigError
from quad_offline.lockstep import run_formation

from quad_analysis import chapter3_report as ch3
from quad_analysis.formation_report import format_metrics
from quad_analysis.metrics import flight_summary, format_summary, formation_metrics

from .chapter3_scenario import scenario_summary
from .scenario import Scenario, SCENARIOS, formation_config, scenario_files
from .single import fly_offline

DEFAULT_DURATION = {'chapter2': 60.0, 'chapter3': 120.0, 'formation': 20.0}


def main(argv=None):
    """Entry point of ``offline``."""
    ap = argparse.ArgumentParser(description='Offline lock-step flight (no ROS graph).')
    ap.add_argument('--scenario', default='chapter2', choices=SCENARIOS)
    ap.add_argument('--duration', type=float, default=None, help='sim seconds')
    ap.add_argument('--config', default=None,
                    help='formation YAML, or a parameter file applied after the scenario\'s')
    ap.add_argument('--controller', default=None,
                    help='chapter3: robust_adaptive or saturated_robust_adaptive')
    a = ap.parse_args(argv)
    duration = a.duration or DEFAULT_DURATION[a.scenario]
    try:
        if a.scenario == 'formation':
            cfg = formation_config(a.config)
            wall = time.monotonic()
            log = run_formation(cfg, duration)
            wall = time.monotonic() - wall
            m = formation_metrics(log, cfg.offsets)
            m['real_time_factor'] = duration / wall
            print(format_metrics({'offline': m, 'figures': []}))
            return 0
        scenario = Scenario(a.scenario, scenario_files(a.scenario) + (
            [a.config] if a.config else []), controller={'controller': a.controller}
            if a.controller else {})
        log, traj, wall = fly_offline(scenario, duration)
    except ConfigError as exc:
        print('error: %s' % exc, file=sys.stderr)
        return 2
    if a.scenario == 'chapter3':
        s = scenario_summary(ch3.arrays_from_offline(log))
        s['real_time_factor'] = duration / wall
        print(ch3.format_summary('offline lock-step', s))
        return 0
    s = flight_summary(log['t'], log['p'], log['psi'], log['thrust'], traj,
                       limits=log['limits'])
    s['real_time_factor'] = duration / wall
    print(format_summary('offline lock-step (%.1f s sim in %.2f s wall)' % (duration, wall), s))
    return 0


if __name__ == '__main__':
    sys.exit(main())
