"""
What a run shows while it flies: progress lines, node errors as they happen, CPU per process.

The harness (:mod:`quad_bringup.harness`) calls these; none of them decides anything.
"""

import collections

from quad_core.health import ERROR
from quad_core.msgs import stamp_to_ns

from .procs import cpu_seconds_by_group


class ProgressWindow:
    """
    The real-time factor over the last few progress lines (no ROS).

    Not since the start, where the first ticks come out at once: the first line has nothing
    to measure yet.

    :param lines: how many lines the window spans.
    """

    def __init__(self, lines=6):
        self.window = collections.deque(maxlen=lines)

    def add(self, wall_s, sim_ns):
        """
        Take a progress line's wall and sim time; return the real-time factor, or None.

        :param wall_s: monotonic s.
        :param sim_ns: sim time (ns).
        :returns: float or None (the first line).
        """
        self.window.append((wall_s, sim_ns))
        (w_a, s_a), (w_b, s_b) = self.window[0], self.window[-1]
        return (s_b - s_a) * 1e-9 / (w_b - w_a) if w_b > w_a else None


class CpuSampler:
    """
    CPU seconds of each of a harness's processes, sampled from ``/proc``.

    :param procs: dict name -> :class:`quad_bringup.procs.Process` (read at each sample,
        so a respawned process is followed).
    """

    def __init__(self, procs):
        self.procs = procs
        self.first, self.latest = {}, {}

    def sample(self):
        """
        Take a sample; return the pids of process groups found stopped (SIGSTOP).

        :returns: set of pids.
        """
        stopped = set()
        by_group = cpu_seconds_by_group(stopped)
        for name, p in self.procs.items():
            if p.pid in by_group:
                self.latest[name] = by_group[p.pid]
        self.first = self.first or dict(self.latest)
        return stopped

    def used(self):
        """Return name -> CPU seconds from the first sample to the latest."""
        return {n: c - self.first.get(n, c) for n, c in self.latest.items()}


class DiagnosticsEcho:
    """
    Print a node's ERROR on ``/diagnostics`` as it happens, once per episode.

    The report's faults come from the bag (:func:`quad_analysis.formation_report.make_report`);
    this only says it while the graph flies (a graph that cannot keep up, a motors-off
    failsafe).

    :param graph: GraphSpec (a status's ROS node name is shown as its process's name).
    """

    def __init__(self, graph):
        self.errors = {}
        self.by_ros = {r: sp.name for sp in graph.nodes for r in sp.ros_names()}

    def __call__(self, msg):
        """
        Take a DiagnosticArray.

        :param msg: diagnostic_msgs/DiagnosticArray.
        """
        for st in msg.status:
            level = st.level[0] if isinstance(st.level, (bytes, bytearray)) else int(st.level)
            text = st.message if level >= ERROR else None
            if self.errors.get(st.name) == text:
                continue
            self.errors[st.name] = text
            if text is not None:
                print('FAULT at t=%.2f s: %s reports ERROR on /diagnostics: %s'
                      % (stamp_to_ns(msg.header.stamp) * 1e-9,
                         self.by_ros.get(st.name, st.name), text), flush=True)
