"""
The Chapter 3 scenario: its files, starts, the simulator's truth and the floors of a flight.

What the analysis (:mod:`quad_analysis.chapter3_report`) computes is judged against these; the
flights (:mod:`quad_bringup.chapter3`), the maps and the offline command read them here.
"""

import numpy as np

from quad_analysis.chapter3_report import lyapunov_parts, meets_floors, summary
from quad_offline.lockstep import controller_from_params
from quad_sim.params import sim_values

from .scenario import node_params, Scenario, scenario_files, share_file

SCENARIO = 'chapter3'
STARTS = ('flying', 'rest')
FLOORS = {'robust_adaptive': {'position_error_after_120s_m': 0.05},
          'saturated_robust_adaptive': {'thrust_max_n': 12.0, 'max_abs_torque_nm': 0.05,
                                        'position_error_after_120s_m': 0.05,
                                        'q_err_vector_max_after_10s': 0.05}}
#: from rest Theorem 3.2 holds its limits and closes in to within 1 m by 120 s (it does not
#: converge by then: its torque is saturated for most of the climb)
REST_FLOORS = {'robust_adaptive': FLOORS['robust_adaptive'],
               'saturated_robust_adaptive': {'thrust_max_n': 12.0, 'max_abs_torque_nm': 0.05,
                                             'position_error_after_120s_m': 1.0}}


def floors_for(kind, start='flying'):
    """
    Return the floors of a Chapter 3 flight.

    :param kind: controller kind.
    :param start: ``flying`` or ``rest``.
    :returns: dict name -> bound.
    """
    return (REST_FLOORS if start == 'rest' else FLOORS).get(kind, {})


def floors_pass(kind, s, start='flying'):
    """
    Return whether a summary meets the floors of its controller and start.

    :param kind: controller kind.
    :param s: summary dict (:func:`quad_analysis.chapter3_report.summary`).
    :param start: ``flying`` or ``rest``.
    :returns: (bool, dict of checked values).
    """
    return meets_floors(s, floors_for(kind, start))


def files_for(start='flying'):
    """
    Return the parameter files of the Chapter 3 scenario with the given start.

    :param start: ``flying`` (chapter3.yaml) or ``rest`` (then chapter3_rest.yaml).
    :returns: list of paths.
    """
    if start not in STARTS:
        raise ValueError('start must be one of %s (got %r)' % (STARTS, start))
    files = scenario_files(SCENARIO)
    if start == 'rest':
        files.append(share_file('quad_bringup', 'config', 'chapter3_rest.yaml'))
    return files


def scenario_for(kind, start='flying'):
    """
    Return the Chapter 3 scenario flown by a controller from a start.

    :param kind: controller kind (``controller_node`` parameter ``controller``).
    :param start: ``flying`` or ``rest``.
    :returns: :class:`quad_bringup.scenario.Scenario`; ``with_params`` adds overrides.
    """
    return Scenario(SCENARIO, files_for(start), controller={'controller': kind})


def truth():
    """
    Return the simulator's true mass and inertia of the chapter3 scenario.

    :returns: (mass_kg, inertia_kgm2 array).
    """
    sp = sim_values(node_params(scenario_files(SCENARIO), 'sim_node'))
    return float(sp['mass_kg']), np.asarray(sp['inertia_kgm2'], dtype=float)


def sim_torque_limit():
    """
    Return the simulator's torque limit per axis in the chapter3 scenario (N m).

    :returns: float.
    """
    return float(sim_values(node_params(scenario_files(SCENARIO), 'sim_node'))['max_torque_nm'])


def lyapunov(log, kind, start='flying'):
    """
    Return V3 or V5 along an offline flight of the scenario (its tracking and inertia parts).

    :param log: dict from :func:`quad_offline.lockstep.run_lockstep` (its ``info``).
    :param kind: ``robust_adaptive`` or ``saturated_robust_adaptive``.
    :param start: the flight's start (``flying`` or ``rest``).
    :returns: :func:`quad_analysis.chapter3_report.lyapunov_parts`.
    """
    sp, cp = scenario_for(kind, start).params()
    sp = sim_values(sp)
    return lyapunov_parts(log, kind, controller_from_params(cp).params, sp['mass_kg'],
                          sp['inertia_kgm2'])


def scenario_summary(a):
    """
    Return the Chapter 3 summary of a flight of this scenario (its truth and torque clamp).

    :param a: arrays (:func:`quad_analysis.chapter3_report.arrays_from_offline` or ``read_bag``).
    :returns: :func:`quad_analysis.chapter3_report.summary`.
    """
    m, J = truth()
    return summary(a, m, J, sim_torque_limit())
