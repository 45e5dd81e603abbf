"""
Reference trajectories of the cores, stored as test fixtures (no ROS).

``make_fixtures OUT_DIR [--src SRC]`` flies short offline runs with the shipped configuration
and writes one ``.npz`` per case: Chapter 2 (LQR, 5 s), Chapter 3 with both adaptive cores
(5 s each), and the formation with the thesis's and the extended information (3 s each). A
change meant to make a core faster must reproduce them (``test_fixtures.py``: 1e-6 m and
1e-6 rad). Regenerate only for a change that is meant to change results, and say why.
"""

import argparse
import os
import sys

import numpy as np

from quad_core.config import node_params
from quad_estimator.params import GAIN_NAMES
from quad_topology.formation_config import load_formation

from .lockstep import run_formation, run_single

CASES = ('chapter2', 'chapter3_robust_adaptive', 'chapter3_saturated_robust_adaptive',
         'formation_thesis', 'formation_extended')
DURATION_S = {'chapter2': 5.0, 'chapter3_robust_adaptive': 5.0,
              'chapter3_saturated_robust_adaptive': 5.0, 'formation_thesis': 3.0,
              'formation_extended': 3.0}


def scenario_files(src, name):
    """
    Return the parameter files of a single-vehicle scenario in a source tree.

    :param src: ``ros_ws/src``.
    :param name: ``chapter2`` or ``chapter3``.
    :returns: list of paths, package defaults first.
    """
    return [os.path.join(src, 'quad_sim', 'config', 'sim.yaml'),
            os.path.join(src, 'quad_control', 'config', 'lqr.yaml'),
            os.path.join(src, 'quad_control', 'config', 'adaptive.yaml'),
            os.path.join(src, 'quad_bringup', 'config', name + '.yaml')]


def run_case(src, case, gain_names):
    """
    Fly one fixture case; return its arrays.

    :param src: ``ros_ws/src``.
    :param case: one of :data:`CASES`.
    :param gain_names: the estimator gains the formation file must have.
    :returns: dict of arrays (``t``, ``p``, ``q`` or ``psi``, and for the formation ``est_p``,
        ``est_psi``).
    """
    duration = DURATION_S[case]
    if case.startswith('formation'):
        cfg = load_formation(os.path.join(src, 'quad_topology', 'config', 'formation.yaml'),
                             gain_names=gain_names).replace(information=case.split('_')[1])
        log = run_formation(cfg, duration)
        return {k: log[k] for k in ('t', 'p', 'psi', 'est_p', 'est_psi')}
    name, _, kind = case.partition('_')
    files = scenario_files(src, name)
    cp = node_params(files, 'controller_node')
    if kind:
        cp['controller'] = kind
    log, _ = run_single(node_params(files, 'sim_node'), cp, duration)
    return {k: log[k] for k in ('t', 'p', 'q')}


def main(argv=None):
    """Entry point of ``make_fixtures``."""
    ap = argparse.ArgumentParser(description=__doc__.strip().split('\n')[0])
    ap.add_argument('out_dir', help='folder for the .npz files')
    ap.add_argument('--src', default=os.path.join('ros_ws', 'src'), help='ros_ws/src')
    a = ap.parse_args(argv)
    os.makedirs(a.out_dir, exist_ok=True)
    for case in CASES:
        arrays = run_case(a.src, case, GAIN_NAMES)
        path = os.path.join(a.out_dir, case + '.npz')
        np.savez_compressed(path, **arrays)
        print('%s: %d samples -> %s' % (case, len(arrays['t']), path))
    return 0


if __name__ == '__main__':
    sys.exit(main())
