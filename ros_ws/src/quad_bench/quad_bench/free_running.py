"""
Free-running benchmark: ``scripts/benchmark.sh --free-running`` (a table, never a test).

Flies the default formation ``--runs`` times without lock-step (``--no-lockstep``: the clock
paces by wall time, nobody waits) in one layout at one real-time factor, and prints per run the
worst agent's formation RMS over [10, 20] s, the worst estimate error after 3 s, the periods
the simulators flew on a command older than ``late_command_s`` (all simulators together), the
faults, and whether the run met the floors: every agent's formation RMS <= 5 cm and the worst
estimate error after 3 s <= 20 cm. A summary line counts the runs within them.

``--rtf auto`` runs the lock-step probe of ``fly.sh --rtf auto`` once
(:func:`quad_bringup.formation_flight.probe_rtf`) and flies every run at the rate it gives.
Stale Fast DDS shared memory is removed first (``fastdds shm clean``), as a killed process
leaves it behind and it slows every graph on the machine.
"""

import argparse
import math
import os
import shutil
import subprocess
import tempfile
import time

import numpy as np

from quad_bringup.formation_flight import FlightOptions, probe_rtf, run_formation_flight
from quad_bringup.graph import LAYOUTS
from quad_bringup.domains import closes_contexts_last, free_domain

#: the benchmark's floors per run: every agent's RMS, and the worst estimate error
FLOORS = {'formation_rms_m': 0.05, 'estimate_error_after_3s_m': 0.20}


def clean_shared_memory():
    """
    Remove stale Fast DDS shared-memory files (``fastdds shm clean``), when the tool exists.

    :returns: what the tool printed, or a note that it is absent.
    """
    exe = shutil.which('fastdds')
    if exe is None:
        return 'fastdds not found: shared memory not cleaned'
    r = subprocess.run([exe, 'shm', 'clean'], capture_output=True, text=True, timeout=60)
    return (r.stdout + r.stderr).strip().splitlines()[-1:] or ['cleaned']


def run_row(metrics):
    """
    Return one run's row of the table.

    :param metrics: :func:`quad_bringup.formation_flight.run_formation_flight`'s metrics.
    :returns: dict ``rms_m`` (worst agent), ``est_m``, ``late``, ``flown``, ``faults``,
        ``ok``.
    """
    g = metrics['graph']
    rms = g.get('formation_error_rms_10_20s_m') or []
    worst = max((r if r is not None else math.inf) for r in rms) if rms else math.inf
    est = g.get('max_estimate_error_after_3s_m')
    est = math.inf if est is None else est
    late = metrics['load']['late_periods'].values()
    return {'rms_m': worst, 'est_m': est, 'late': sum(v[0] for v in late),
            'flown': sum(v[1] for v in late), 'faults': len(metrics['faults']),
            'rtf': g.get('real_time_factor'),
            'ok': worst <= FLOORS['formation_rms_m']
            and est <= FLOORS['estimate_error_after_3s_m']}


@closes_contexts_last
def main(argv=None):
    """Entry point of ``benchmark --free-running``."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    ap.add_argument('--free-running', action='store_true', help='this benchmark')
    ap.add_argument('--runs', type=int, default=20, help='flights (20)')
    ap.add_argument('--layout', default='per-agent', choices=LAYOUTS)
    ap.add_argument('--rtf', default='auto', help='real-time factor, or auto (default)')
    ap.add_argument('--duration', type=float, default=20.0, help='sim seconds per flight')
    ap.add_argument('--domain-id', type=int, default=78, help='domain of the --rtf auto probe '
                    '(the probe and each flight take a free one)')
    ap.add_argument('--out', default=None, help='folder of the run folders (default: temp)')
    a = ap.parse_args(argv)
    out = a.out or tempfile.mkdtemp(prefix='quad-free-running-')
    print('shared memory: %s' % ' '.join(clean_shared_memory()), flush=True)
    auto = None
    used = {a.domain_id}        # domains flown in: a graph's announcements outlive it a moment
    if a.rtf == 'auto':
        auto = probe_rtf(None, a.layout, a.domain_id, os.path.join(out, 'probe'))
        rtf = auto['rtf']
        used.add(auto['probe_domain_id'])
    else:
        rtf = float(a.rtf)
    print('free-running, layout %s, real-time factor %s%s, %d runs of %.0f s, in %s'
          % (a.layout, rtf, ' (auto: lock-step probe at %.2f)' % auto['probe_rtf']
             if auto else '', a.runs, a.duration, out), flush=True)
    head = '%4s  %12s  %14s  %16s  %6s  %9s  %s' % (
        'run', 'worst RMS cm', 'worst est. cm', 'late periods', 'faults', 'rtf', 'floors')
    print(head)
    print('-' * len(head))
    rows = []
    t0 = time.monotonic()
    for k in range(a.runs):
        # a domain of its own per run: the participants of a run before may still be
        # announced for a moment after it stopped
        domain = free_domain(exclude=tuple(used))
        used.add(domain)
        metrics, _ = run_formation_flight(FlightOptions(
            duration_s=a.duration, rtf=rtf, run_dir=os.path.join(out, '%s-%02d' % (a.layout, k)),
            domain_id=domain, progress=False, layout=a.layout, lockstep=False))
        r = run_row(metrics)
        rows.append(r)
        print('%4d  %12.2f  %14.2f  %9d/%6d  %6d  %9.3f  %s'
              % (k + 1, 100 * r['rms_m'], 100 * r['est_m'], r['late'], r['flown'],
                 r['faults'], r['rtf'] or 0.0, 'met' if r['ok'] else 'NOT met'), flush=True)
    ok = sum(r['ok'] for r in rows)
    rms = np.array([r['rms_m'] for r in rows])
    print('summary: layout %s, rtf %s: %d of %d runs within the floors (every agent RMS <= %.0f '
          'cm, worst estimate error after 3 s <= %.0f cm); worst RMS median %.2f cm, max %.2f '
          'cm; late periods %d of %d; %.0f s wall'
          % (a.layout, rtf, ok, len(rows), 100 * FLOORS['formation_rms_m'],
             100 * FLOORS['estimate_error_after_3s_m'], 100 * np.median(rms), 100 * rms.max(),
             sum(r['late'] for r in rows), sum(r['flown'] for r in rows),
             time.monotonic() - t0), flush=True)
    return 0
