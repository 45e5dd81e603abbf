"""
The report commands: a bag and its configuration in, metrics and figures out.

``report BAG`` (a formation bag) and ``chapter3_report BAG`` find the configuration (the
formation file beside the bag, else the installed one; the Chapter 3 scenario's truth), give the
analysis the offline run of the same configuration (:mod:`quad_offline`), and write what
:mod:`quad_analysis` computes.
"""

import argparse
import json
import os
import sys

from quad_analysis import chapter3_report as ch3
from quad_analysis.formation_report import format_metrics, make_report, read_bag
from quad_core.config import ConfigError
from quad_offline.lockstep import run_formation

from .chapter3_scenario import floors_for, scenario_summary
from .scenario import default_formation_file, formation_config


def formation_report(bag_dir, out_dir, cfg, offline=True, partial=False, **kwargs):
    """
    Read a formation bag, fly its offline reference, and report both.

    :param bag_dir: bag directory.
    :param out_dir: folder for the figures.
    :param cfg: formation config (:func:`quad_bringup.scenario.formation_config`).
    :param offline: also fly, compare and draw the offline run (and, for a run on MuJoCo,
        the same file on the native model, overlaid: ``engines.png``).
    :param partial: a run with faults (:func:`quad_analysis.formation_report.read_bag`).
    :param kwargs: ``faults``, ``fell``, ``back``, ``figures``, ``video`` of
        :func:`quad_analysis.formation_report.make_report`.
    :returns: its result.
    """
    g = read_bag(bag_dir, cfg.n, partial)
    off = run_formation(cfg, float(g['t'][-1])) if offline else None
    native = None
    if offline and cfg.vehicle.get('physics') == 'mujoco':
        # (the overlay: the same file on the native model, which has no ground)
        v = {k: x for k, x in cfg.vehicle.items() if k not in ('physics', 'ground', 'ground_z_m')}
        native = run_formation(cfg.replace(vehicle=v), float(g['t'][-1]))
    return make_report(g, out_dir, cfg, off, native=native, **kwargs)


def main(argv=None):
    """Entry point of ``report``: turn a formation bag into metrics and figures."""
    ap = argparse.ArgumentParser(description='Report of a formation bag.')
    ap.add_argument('bag', help='bag directory (metadata.yaml inside)')
    ap.add_argument('--config', default=None,
                    help='formation YAML (default: formation.yaml next to the bag, else the '
                         'installed one)')
    ap.add_argument('--out', default=None, help='output folder (default: the bag\'s parent)')
    ap.add_argument('--no-offline', action='store_true', help='skip the offline reference')
    ap.add_argument('--video', action='store_true',
                    help='also render flight.mp4 (MuJoCo offscreen; Debian libosmesa6)')
    a = ap.parse_args(argv)
    bag = os.path.abspath(a.bag)
    beside = os.path.join(os.path.dirname(bag), 'formation.yaml')
    cfg_path = a.config or (beside if os.path.exists(beside) else default_formation_file())
    out = a.out or os.path.dirname(bag)
    os.makedirs(out, exist_ok=True)
    try:
        cfg = formation_config(cfg_path)
    except ConfigError as exc:
        print('error: %s' % exc, file=sys.stderr)
        return 2
    res = formation_report(bag, out, cfg, offline=not a.no_offline, video=a.video)
    with open(os.path.join(out, 'report.json'), 'w') as f:
        json.dump(res, f, indent=2)
    print(format_metrics(res))
    return 0


def chapter3_main(argv=None):
    """Entry point of ``chapter3_report``: figures and summary of a Chapter 3 bag."""
    ap = argparse.ArgumentParser(description='Report of a Chapter 3 bag.')
    ap.add_argument('bag', help='bag directory (metadata.yaml inside)')
    ap.add_argument('--controller', default='robust_adaptive', choices=ch3.ADAPTIVE,
                    help='picks the thesis figure numbers')
    ap.add_argument('--out', default=None, help='output folder (default: the bag\'s parent)')
    a = ap.parse_args(argv)
    out = a.out or os.path.dirname(os.path.abspath(a.bag.rstrip('/')))
    os.makedirs(out, exist_ok=True)
    try:
        arr = ch3.read_bag(a.bag)
    except ValueError as exc:
        print('error: %s' % exc, file=sys.stderr)
        return 2
    s = scenario_summary(arr)
    print(ch3.format_summary('bag %s' % a.bag, s))
    figures = ch3.plot(arr, None, a.controller, out,
                       floors_for(a.controller))
    print('figures: %s' % ', '.join(figures))
    return 0


if __name__ == '__main__':
    sys.exit(main())
