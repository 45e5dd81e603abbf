"""
A run of a graph as the clock's host sees it: what watches it, the loop, what it measured.

:class:`Observer` watches inside the harness process; :class:`FlightRun` is
:meth:`quad_bringup.harness.Harness.run`'s loop (spin, fault policy at 20 Hz, CPU at 2 Hz,
progress lines, the drain after the clock's exit); :class:`RunResult` is what it returns.
"""

import time
from dataclasses import dataclass

from .cli import format_rtf
from .progress import CpuSampler, ProgressWindow


class Observer:
    """
    A watcher inside the harness process (its subscriptions live on the harness node).

    Subclasses override :meth:`attach` (create subscriptions, return those that must match
    before the clock starts), :attr:`t_ns` (newest sim time seen), :meth:`progress` and
    :meth:`complete`.
    """

    #: sim seconds between progress lines
    progress_period_s = 1.0

    def attach(self, node):
        """
        Create the observer's subscriptions on ``node``.

        :param node: the harness's rclpy node.
        :returns: list of subscriptions that must match a publisher before readiness.
        """
        return []

    @property
    def t_ns(self):
        """Newest sim time seen (ns), or None before the first sample."""
        return None

    def progress(self, t_s, rtf):
        """
        Return the progress line at sim time ``t_s``.

        :param t_s: sim time (s).
        :param rtf: real-time factor over the last few progress lines (None on the first).
        :returns: str.
        """
        return '  sim t=%6.2f s  real-time factor %s' % (t_s, format_rtf(rtf))

    def node_gone(self, spec):
        """
        Take note that a node process died (the fault policy calls it once per death).

        :param spec: its NodeSpec.
        """

    def node_back(self, spec):
        """
        Take note that a respawned node process publishes again.

        :param spec: its NodeSpec.
        """

    def complete(self, end_ns):
        """
        Return whether every sample up to ``end_ns`` has arrived (the drain stops then).

        :param end_ns: the clock's final tick (ns).
        :returns: bool.
        """
        return True


@dataclass
class RunResult:
    """
    What :meth:`Harness.run` measured.

    :param wall_s: wall seconds from the first observed sample to the clock's exit.
    :param sim_s: sim seconds observed over that time.
    :param clock_status: the clock's exit status.
    :param harness_cpu_s: CPU seconds the harness process itself (observer, progress) used
        over that time.
    :param cpu_s: CPU seconds of each node process over that time (sampled at 2 Hz while it
        runs, so a process that exits early counts up to its last sample).
    :param faults: what the fault policy recorded, in order: dicts ``t_s`` (sim time when
        seen, None before the first tick), ``wall_s`` (since the run started), ``node``
        (process name), ``nodes`` (its ROS nodes) and ``what``.
    :param interrupted: the run was ended early by Ctrl-C or SIGTERM.
    :param start_s: wall seconds from the harness's start to the first observed sample (the
        processes' start, discovery and the clock's start protocol), or None.
    """

    wall_s: float
    sim_s: float
    clock_status: int
    harness_cpu_s: float = 0.0
    cpu_s: dict = None
    faults: list = None
    interrupted: bool = False
    start_s: float = None

    def cpu_pct(self):
        """Return name -> CPU in percent of one core over the run."""
        if not self.cpu_s or self.wall_s <= 0:
            return {}
        return {n: 100.0 * c / self.wall_s for n, c in self.cpu_s.items()}

    @property
    def harness_cpu_pct(self):
        """Return the harness's CPU in percent of one core over the run, or None."""
        return 100.0 * self.harness_cpu_s / self.wall_s if self.wall_s > 0 else None

    @property
    def real_time_factor(self):
        """Sim seconds per wall second, or None."""
        return self.sim_s / self.wall_s if self.wall_s > 0 else None


class FlightRun:
    """
    One run of a started harness, until the clock exits (or a timeout, or a Ctrl-C).

    :param harness: a started :class:`quad_bringup.harness.Harness` (the clock's host).
    :param timeout_s: optional longest wall time (then the run stops early).
    :param on_spin: optional callable ``on_spin(harness)`` after every spin.
    """

    def __init__(self, harness, timeout_s=None, on_spin=None):
        self.h, self.timeout_s, self.on_spin = harness, timeout_s, on_spin
        self.cpu = CpuSampler(harness.procs)
        #: (wall, sim ns, harness CPU s) at the first observed sample
        self.first = None

    def run(self, drain_s):
        """
        Spin until the clock exits, then drain its last samples.

        :param drain_s: longest wall wait after the clock's exit for the final samples.
        :returns: :class:`RunResult`.
        """
        h, obs = self.h, self.h.observer
        end_ns = int(round(h.graph.duration_s * 1e9))
        try:
            self._loop(time.monotonic())
        except KeyboardInterrupt:       # Ctrl-C, or SIGTERM: report what flew
            h.interrupted = True
            print('interrupted at t=%s s: stopping every node'
                  % ('-' if obs.t_ns is None else '%.2f' % (obs.t_ns * 1e-9)), flush=True)
        first = self.first
        end, end_t_ns = time.monotonic(), obs.t_ns
        harness_cpu = time.process_time() - first[2] if first else 0.0
        clock = h.procs['clock']
        if not h.interrupted:
            if clock.poll() is None or clock.poll() == 0:
                # the clock finished (or the run timed out): its last samples are on the way,
                # and the run ends when they are seen (the sim time is the newest seen: a
                # flight that ended before its last sample was seen would be counted short by
                # up to a progress period, a fifth of a 5 s flight)
                if h.spin_until(lambda: obs.complete(end_ns), drain_s):
                    end, end_t_ns = time.monotonic(), obs.t_ns
            if clock.poll() is not None:
                h.check()
                # (its last tick may be 0.1 s unseen)
                h.sup.clock_ended(clock.poll(), obs.t_ns, end_ns - 100_000_000)
        wall = end - first[0] if first else 0.0
        sim = ((end_t_ns or 0) - (first[1] if first else 0)) * 1e-9
        started = getattr(h, 'started_at', None)
        start_s = first[0] - started if first and started is not None else None
        return RunResult(wall, sim, clock.poll(), harness_cpu, self.cpu.used(),
                         list(h.faults), h.interrupted, start_s)

    def _loop(self, start):
        h, obs, window = self.h, self.h.observer, ProgressWindow()
        next_print = next_check = next_cpu = 0.0
        while True:
            now = time.monotonic()
            if now >= next_check:       # process liveness at 20 Hz of wall time, not per spin
                next_check = now + 0.05
                if h.procs['clock'].poll() is not None:
                    return
                h.watch(now)
            if self.first is not None and now >= next_cpu:
                next_cpu = now + 0.5
                stopped = self.cpu.sample()
                for name, p in h.procs.items():
                    if p.poll() is None:
                        h.sup.stop_state(name, p.pid in stopped)
            if self.timeout_s is not None and now - start > self.timeout_s:
                return
            h.spin_once(0.05)
            if self.on_spin is not None:
                self.on_spin(h)
            if obs.t_ns is None:
                continue
            if self.first is None:
                self.first = (time.monotonic(), obs.t_ns, time.process_time())
            if h.progress_enabled and obs.t_ns * 1e-9 >= next_print:
                next_print += obs.progress_period_s
                print(obs.progress(obs.t_ns * 1e-9, window.add(time.monotonic(), obs.t_ns)),
                      flush=True)
