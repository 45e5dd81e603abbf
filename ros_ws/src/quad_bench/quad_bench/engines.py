"""
Physics engines benchmark: ``scripts/benchmark.sh --engines`` (a table, never a test).

For each engine of ``physics`` (:data:`quad_sim.mujoco_engine.PHYSICS`), in one run: the wall
time of one physics step of the simulator core (the Chapter 3/4 vehicle hovering, one
``step()`` at a time), of one control period (10 physics steps in one ``advance_to``, as the
simulator node steps), of a 20 s offline formation flight (the lock-step twin, five agents),
and the real-time factor of the 5-agent formation graph at full speed (``formation_flight
--rtf 0 --physics E``, lock-step, per-node); each engine's figures also as a ratio to the
native one's. Stale Fast DDS shared memory is removed first.
"""

import argparse
import os
import tempfile
import time

import numpy as np

from quad_bringup.domains import closes_contexts_last, free_domain
from quad_bringup.formation_flight import FlightOptions, run_formation_flight
from quad_bringup.scenario import formation_config
from quad_core.state import GRAVITY
from quad_offline.lockstep import run_formation
from quad_sim.mujoco_engine import PHYSICS
from quad_sim.params import simulator_from_params

from .free_running import clean_shared_memory


def core_costs(physics, steps=5000, periods=1000):
    """
    Return the wall microseconds of one physics step and of one control period of 10 steps.

    :param physics: engine name.
    :param steps: single steps timed.
    :param periods: control periods timed.
    :returns: (us per step, us per period).
    """
    out = []
    for single in (True, False):
        sim = simulator_from_params({'vehicle': 'thesis_ch3', 'physics': physics})
        sim.set_command(sim.mass * GRAVITY, np.zeros(3), 0)             # hover
        t0 = time.perf_counter()
        if single:
            for _ in range(steps):
                sim.step()
            out.append(1e6 * (time.perf_counter() - t0) / steps)
        else:
            for k in range(1, periods + 1):
                sim.advance_to(k * 10_000_000)
            out.append(1e6 * (time.perf_counter() - t0) / periods)
    return tuple(out)


def offline_formation_s(physics, duration_s=20.0):
    """Return the wall seconds of the offline formation twin on one engine."""
    cfg = formation_config(None)
    cfg = cfg.replace(vehicle=dict(cfg.vehicle, physics=physics))
    t0 = time.perf_counter()
    run_formation(cfg, duration_s)
    return time.perf_counter() - t0


def graph_rtf(physics, duration_s, run_dir):
    """
    Fly the default formation as a graph at full speed on one engine.

    :returns: (real-time factor, graph vs offline m, passed).
    """
    metrics, passed = run_formation_flight(FlightOptions(
        duration_s=duration_s, rtf=0.0, run_dir=run_dir, domain_id=free_domain(),
        progress=False, figures=False, physics=physics))
    return (metrics['graph']['real_time_factor'],
            metrics.get('max_graph_vs_offline_position_m'), passed)


@closes_contexts_last
def main(argv=None):
    """Entry point of ``benchmark --engines``: print the table."""
    ap = argparse.ArgumentParser(description='Physics engines: cost per step, per period, '
                                 'and the 5-agent graph\'s real-time factor, one run.')
    ap.add_argument('--engines', action='store_true', help='(this benchmark)')
    ap.add_argument('--duration', type=float, default=10.0,
                    help='sim seconds of each graph flight')
    a = ap.parse_args(argv)
    print(clean_shared_memory())
    out = tempfile.mkdtemp(prefix='quad-bench-engines-')
    rows = {}
    for physics in PHYSICS:
        step_us, period_us = core_costs(physics)
        off_s = offline_formation_s(physics)
        rtf, gap, passed = graph_rtf(physics, a.duration, os.path.join(out, physics))
        rows[physics] = (step_us, period_us, off_s, rtf, gap, passed)
        print('%s done' % physics, flush=True)
    base = rows['native']
    print('| engine | physics step (us) | control period, 10 steps (us) | offline formation '
          '20 s (wall s) | 5-agent graph real-time factor | graph vs offline (m) | floors | '
          'vs native: step, period, offline, graph |')
    print('|---|---|---|---|---|---|---|---|')
    for physics, (step_us, period_us, off_s, rtf, gap, passed) in rows.items():
        print('| %s | %.1f | %.1f | %.2f | %.3f | %s | %s | %.1f, %.1f, %.2f, %.2f |' % (
            physics, step_us, period_us, off_s, rtf, gap, 'PASS' if passed else 'FAIL',
            step_us / base[0], period_us / base[1], off_s / base[2], rtf / base[3]))
    print('run folders: %s' % out)
    return 0
