"""
Remote hosts in a host plan (:mod:`quad_bringup.hosts`): what the harness does about them.

* A host without the clock runs its share of the graph until the flight ends
  (:class:`HostShare`); when that is, :class:`HostWatch` decides from what the host sees.
* The clock's host looks for the other hosts' nodes (:func:`remote_presence`) and, at the
  end, tells them to stop (:func:`announce_end`).
* The plan's discovery server, on the host that runs it (:func:`start_discovery_server`).
"""

import os
import shutil
import time

from rclpy.duration import Duration
from rosgraph_msgs.msg import Clock as ClockMsg

from quad_core import names
from quad_core.config import ConfigError
from quad_core.errors import StartTimeout
from quad_core.msgs import ns_to_stamp, stamp_to_ns
from quad_core.qos import CLOCK_QOS, LATCHED_QOS

from .graph import published_topics
from .procs import Process

#: a host without the clock ends its share this long after the clock or the clock host's
#: harness left (wall s), should the clock's host never say that it ended
HOST_CLOCK_GONE_S = 10.0

#: how long the clock's host waits for the other hosts to acknowledge the end (wall s)
HOST_DONE_ACK_S = 2.0

#: how often a host without the clock looks for the clock host's harness node (wall s)
HOST_LOOK_PERIOD_S = 0.5


class HostWatch:
    """
    Whether a host without the clock goes on, from what it sees (no ROS).

    The clock counts as there while the clock host's harness node and a ``/clock`` publisher
    are both in the graph (a stray ``/clock`` publisher of something else does not keep this
    host running). Once seen, a clock gone for ``gone_s`` ends the share (the clock's host
    died or ended without a word reaching this host; a shorter partition is ridden out); a
    clock never seen within ``start_timeout_s`` is a failed start.

    :param start_s: when the share began (monotonic s).
    :param start_timeout_s: longest wait for the clock to appear (s).
    :param gone_s: how long a clock once seen may be gone (s).
    """

    def __init__(self, start_s, start_timeout_s, gone_s=HOST_CLOCK_GONE_S):
        self.start_s, self.start_timeout_s, self.gone_s = start_s, start_timeout_s, gone_s
        self.seen = False
        self.lost_since = None

    def update(self, now, here):
        """
        Take what the host sees at ``now``; return None to go on, else why it ends.

        :param now: monotonic s.
        :param here: the clock host's harness and a ``/clock`` publisher are both seen.
        :returns: None, ``'gone'`` (the clock left for ``gone_s``) or ``'never'`` (it never
            appeared within ``start_timeout_s``).
        """
        if here:
            self.seen, self.lost_since = True, None
        elif self.seen:
            self.lost_since = self.lost_since or now
            if now - self.lost_since > self.gone_s:
                return 'gone'
        elif now - self.start_s > self.start_timeout_s:
            return 'never'
        return None


class HostShare:
    """
    A host without the clock: its harness keeps this host's processes running to the end.

    The flight has ended when the clock host's harness says so on
    :data:`quad_core.names.HARNESS_DONE` (after the last samples arrived), or when
    :class:`HostWatch` says the clock is gone. A process of this host that dies is recorded
    by the harness's fault policy (the clock's host sees its nodes leave the graph).

    :param harness: the :class:`quad_bringup.harness.Harness` of this host (its node made).
    """

    def __init__(self, harness):
        self.harness = harness
        self.done, self.clock_ns = False, None
        harness.node.create_subscription(ClockMsg, names.CLOCK, self._on_clock, CLOCK_QOS)
        harness.node.create_subscription(ClockMsg, names.HARNESS_DONE, self._on_done,
                                         LATCHED_QOS)

    def _on_done(self, msg):
        self.done = True
        self._on_clock(msg)

    def _on_clock(self, msg):
        self.clock_ns = max(self.clock_ns or 0, stamp_to_ns(msg.clock))

    def run(self, on_spin=None):
        """
        Spin until the flight ends.

        :param on_spin: optional callable ``on_spin(harness)`` after every spin.
        :returns: (wall s, last sim time seen in s, interrupted).
        :raises StartTimeout: when the clock never appeared.
        """
        h = self.harness
        start = time.monotonic()
        watch = HostWatch(start, h.ready_timeout_s)
        harness_seen, next_look = False, start
        try:
            while not self.done:
                h.spin_once(0.05)
                if on_spin is not None:
                    on_spin(h)
                h.check()
                now = time.monotonic()
                if now >= next_look:
                    next_look = now + HOST_LOOK_PERIOD_S
                    harness_seen = ('harness', '/') in h.node.get_node_names_and_namespaces()
                why = watch.update(now, harness_seen and h.node.count_publishers(names.CLOCK))
                if why == 'gone':
                    print('host %s: the clock or the harness of host %s has been gone '
                          'for %.0f s: ending' % (h.host, h.plan.report_host, watch.gone_s),
                          flush=True)
                    break
                if why == 'never':
                    raise StartTimeout('after %.0f s, the clock and the harness of host %s '
                                       'never appeared' % (h.ready_timeout_s,
                                                           h.plan.report_host))
                if h.local and all(p.poll() is not None for p in h.procs.values()):
                    break
        except KeyboardInterrupt:
            return time.monotonic() - start, (self.clock_ns or 0) * 1e-9, True
        return time.monotonic() - start, (self.clock_ns or 0) * 1e-9, False


def remote_presence(node, graph, local):
    """
    Return, for each process of another host, whether all its topics have a publisher.

    (Publishers, not node names: a participant found again does not always send its node
    names again; the lease after which they leave: :data:`quad_bringup.hosts.LEASE_S`.)

    :param node: the harness's rclpy node.
    :param graph: GraphSpec.
    :param local: names of this host's processes.
    :returns: list of (NodeSpec, present).
    """
    return [(spec, all(node.count_publishers(t) > 0 for t in published_topics(spec)))
            for spec in graph.nodes if spec.name not in local]


def announce_end(pub, t_ns):
    """
    Tell the other hosts that the flight ended, and wait a little for them to have heard.

    Reliable and latched: a host cut off now gets it when it joins again, or ends by itself
    once the clock has gone; with the flight's last time as this host saw it (behind a lossy
    link the last ticks of /clock can reach another host after this message).

    :param pub: the :data:`quad_core.names.HARNESS_DONE` publisher.
    :param t_ns: the flight's last sim time (ns).
    """
    end = ClockMsg()
    ns_to_stamp(t_ns, end.clock)
    pub.publish(end)
    pub.wait_for_all_acked(Duration(seconds=HOST_DONE_ACK_S))


def start_discovery_server(plan, log_dir):
    """
    Start the plan's Fast DDS discovery server (on the host the plan names for it).

    :param plan: HostPlan with ``discovery: server``.
    :param log_dir: where its log goes.
    :returns: Process.
    :raises ConfigError: when it cannot be started.
    """
    exe = shutil.which('fast-discovery-server')
    argv = [exe] if exe else [shutil.which('fastdds') or 'fastdds', 'discovery']
    _, address, port = plan.server
    argv += ['-i', '0', '-l', address, '-p', str(port)]
    os.makedirs(log_dir, exist_ok=True)
    try:
        proc = Process(argv, dict(os.environ), os.path.join(log_dir, 'discovery_server.log'))
    except OSError as exc:
        raise ConfigError('cannot start the Fast DDS discovery server (%s): %s'
                          % (' '.join(argv), exc))
    print('discovery server: %s (pid %d)' % (' '.join(argv), proc.pid), flush=True)
    return proc
