"""
One vehicle (Chapters 2 and 3): the node-graph flight and the offline run of a scenario.

Both take one :class:`quad_bringup.scenario.Scenario` (its parameter files, package defaults
first, and its overrides), so the two runs use one configuration; the graph runs through
:class:`quad_bringup.harness.Harness`.
"""

import os
import time

import numpy as np

from quad_analysis.metrics import sample_at
from quad_analysis.plotting import plot_engine_overlay
from quad_core.trajectories import make_trajectory
from quad_offline.lockstep import run_single

from .graph import single_vehicle_graph
from .harness import Harness
from .observers import VehicleObserver
from .scenario import Scenario


def fly_offline(scenario, duration_s, deadline=None):
    """
    Fly a single-vehicle scenario offline.

    :param scenario: a :class:`~quad_bringup.scenario.Scenario`, or ``chapter2`` or
        ``chapter3`` (with its own files).
    :param duration_s: sim seconds.
    :param deadline: see :func:`quad_offline.lockstep.run_lockstep`.
    :returns: (log of :func:`quad_offline.lockstep.run_lockstep`, trajectory, wall seconds).
    """
    sp, cp = Scenario.of(scenario).params()
    wall = time.monotonic()
    log, traj = run_single(sp, cp, duration_s, deadline)
    return log, traj, time.monotonic() - wall


def fly_graph(scenario, duration_s, rtf, run_dir, domain_id=None, bag_dir=None, progress=True,
              progress_period_s=5.0, lockstep=True):
    """
    Fly a single-vehicle scenario as a node graph.

    :param scenario: a :class:`~quad_bringup.scenario.Scenario`, or its name.
    :param duration_s: sim seconds.
    :param rtf: real-time factor of the clock (0: as fast as possible).
    :param run_dir: run folder (logs).
    :param domain_id: ROS domain.
    :param bag_dir: also record a bag there.
    :param progress: print progress lines.
    :param progress_period_s: sim seconds between them.
    :param lockstep: lock-step stepping.
    :returns: (:class:`~quad_bringup.observers.VehicleObserver`,
        :class:`~quad_bringup.run_loop.RunResult`, the harness (stopped), the graph).
    """
    scenario = Scenario.of(scenario)
    graph = single_vehicle_graph(scenario, duration_s, rtf, lockstep, bag_dir)
    _, cp = scenario.params()
    obs = VehicleObserver(graph.namespaces[0], make_trajectory(cp.get('trajectory',
                                                                      'chapter2')),
                          progress_period_s, ack=lockstep)
    with Harness(graph, run_dir, domain_id, obs, progress) as h:
        result = h.run()
    return obs, result, h, graph


def native_overlay(scenario, duration_s, t, p, pd, run_dir):
    """
    Fly a scenario flown on MuJoCo again offline on the native model; overlay and compare.

    :param scenario: the scenario (its ``physics`` is replaced by ``native``).
    :param duration_s: sim seconds.
    :param t: the MuJoCo run's times (s), (T,).
    :param p: its positions, (T, 3).
    :param pd: the reference positions at ``t``, (T, 3).
    :param run_dir: where ``engines.png`` is written.
    :returns: dict: ``max_mujoco_vs_native_m`` and ``figure`` (``engines.png``).
    """
    log, _, _ = fly_offline(Scenario.of(scenario).with_params(sim={'physics': 'native'}),
                            duration_s)
    pn = sample_at(log['t'], log['p'], t)
    gap = np.linalg.norm(np.asarray(p) - pn, axis=1)
    plot_engine_overlay(t, np.linalg.norm(np.asarray(p) - pd, axis=1),
                        np.linalg.norm(pn - pd, axis=1), gap,
                        os.path.join(run_dir, 'engines.png'))
    return {'max_mujoco_vs_native_m': float(np.nanmax(gap)), 'figure': 'engines.png'}
