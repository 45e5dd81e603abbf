"""
The single /clock source of a simulated graph.

Publishes rosgraph_msgs/Clock every ``1 / rate_hz`` of simulated time, paced at
``real_time_factor`` times wall time (0 runs as fast as the graph allows). In lock-step mode
it publishes the next tick only when every topic in ``odom_topics`` has delivered a message
stamped at the current tick (each simulator's acknowledgement that it has reached it), or
``lockstep_wait_s`` of wall time has passed (counted and logged); topics in ``ack_topics``
(rosgraph_msgs/Clock, e.g. ``/recorder/ack``) must also have reached the tick. A recorder
that reads the odometry stamps anyway can acknowledge them on the clock's behalf
(``odom_acked_by``): the clock then takes no odometry at all until that acknowledgement is gone,
and subscribes to the odometry itself from then on. With
``lockstep_window_n`` = W > 1 it may run W - 1 ticks ahead of the slowest acknowledgement: every
node still waits for its own inputs of each period (commands, references, neighbours'
samples), so the results are the same, and the nodes of different agents overlap in time
instead of taking turns. A topic that loses its last publisher (its node died: the
supervisor's /graph/gone list, :mod:`quad_core.liveness`, says so at once) is no longer
waited for, with a warning; an ``ack_topics`` entry that misses one wait, or an odometry topic
that misses one after it has stepped (a hung simulator), is silent, not waited for, until it
delivers a newer stamp (counted): a recorder whose acknowledgement was held by a hung node's
topic acknowledges the others again (``ack_lag_s``, :mod:`quad_recorder.ack`), and is waited
for again, so the graph gets no further ahead of it than about that lag (the delegate's
odometry is read by the clock from its first miss on). So simulated results do not depend on
machine load: a slow node slows the clock instead of missing control periods.

It starts once every topic in ``wait_for_topics`` has a publisher and its /clock publisher has
matched ``clock_subscriptions_n`` subscriptions (so no node misses the first ticks, which
matters most when ``lockstep_window_n`` lets several ticks out at once), or ``start_timeout_s``
passes, then a further ``start_delay_s`` lets discovery settle, logs the measured real-time
factor every ``report_period_s`` of sim time, and exits by itself after ``duration_s`` of sim
time (0: never).
"""

import time

from nav_msgs.msg import Odometry
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg

from quad_core.msgs import header_stamp_ns, ns_to_stamp
from quad_core import names
from quad_core.diagnostics import Diagnostics
from quad_core.health import WARN
from quad_core.liveness import Liveness
from quad_core.node_utils import ConfigError, declare_table, make_executor, run_node
from quad_core.qos import CLOCK_QOS, STATE_QOS

from .params import CLOCK_PARAMS


class ClockNode(Node):
    """The clock source; see the module docstring."""

    def __init__(self):
        super().__init__('sim_clock')
        p = declare_table(self, CLOCK_PARAMS)
        rate = p['rate_hz']
        self.rtf = p['real_time_factor']
        self.lockstep = p['lockstep']
        self.odom_topics = p['odom_topics']
        self.ack_topics = [t for t in p['ack_topics'] if t]
        self.wait_topics = [t for t in p['wait_for_topics'] if t]
        self.readers_n = p['clock_subscriptions_n']
        self.lockstep_wait_s = p['lockstep_wait_s']
        self.start_timeout_s = p['start_timeout_s']
        self.start_delay_s = p['start_delay_s']
        self.duration_s = p['duration_s']
        self.report_s = p['report_period_s']
        self.period_ns = int(round(1e9 / rate))
        self.window_ns = (p['lockstep_window_n'] - 1) * self.period_ns
        self.pub = self.create_publisher(ClockMsg, names.CLOCK, CLOCK_QOS)
        self.acked = {}
        self.silent = set()
        self.silent_n = 0
        self.live = Liveness(self, on_change=self._gone_changed)
        self.delegate = p['odom_acked_by'] or None
        if self.delegate is not None and self.delegate not in self.ack_topics:
            raise ConfigError('parameter odom_acked_by must be one of ack_topics (got %r)'
                              % self.delegate)
        if self.delegate is None:
            self._subscribe_odom()
        for topic in self.ack_topics:
            self.acked[topic] = -1
            self.create_subscription(ClockMsg, topic, self._ack_cb(topic), STATE_QOS, raw=True)
        self.checked_wall = 0.0
        self.late_ticks = 0
        self.gone = set()
        self.tick_ns = 0
        self.msg = ClockMsg()
        self.diagnostics = Diagnostics(self, self._health, warn_on=('late_ticks',))

    def _health(self):
        counters = {'late_ticks': self.late_ticks, 'silences': self.silent_n,
                    'not_waited_for': ','.join(sorted(self.gone)) or 'none'}
        cond = []
        if self.silent:
            cond.append((WARN, '%s silent: not waited for' % sorted(self.silent)))
        others = self.count_publishers(names.CLOCK) - 1
        if others > 0:
            cond.append((WARN, '%d other /clock publisher(s) in the domain' % others))
        return counters, cond

    def _subscribe_odom(self, acked_ns=-1):
        # serialized (raw) subscriptions: only the stamp is read, nothing is deserialised;
        # taking over from a dead delegate, what it acknowledged counts (the topics are
        # volatile: samples sent before these subscriptions match are not delivered again)
        for topic in self.odom_topics:
            self.acked[topic] = acked_ns
            self.create_subscription(Odometry, topic, self._ack_cb(topic), STATE_QOS, raw=True)

    def _gone(self, topic):
        self.gone.add(topic)
        self._take_over(topic)

    def _take_over(self, topic):
        if topic == self.delegate:
            self.delegate = None
            self.get_logger().warn('%s no longer acknowledges the odometry: the clock reads %s '
                                   'itself' % (topic, self.odom_topics))
            self._subscribe_odom(self.acked.get(topic, -1))

    def _gone_changed(self):
        self.checked_wall = 0.0         # check the waits at once

    def _ack_cb(self, topic):
        acked, silent = self.acked, self.silent

        def cb(data):
            t = header_stamp_ns(data)   # Odometry's header stamp, or Clock's clock: both open
            if t > acked[topic]:        # the serialized message
                acked[topic] = t
                if topic in silent:
                    silent.discard(topic)
                    self.get_logger().info('%s delivers again (t=%.3f s)' % (topic, t * 1e-9))
        return cb

    def _all_acked(self):
        now = time.monotonic()
        check = now - self.checked_wall > 0.05      # the graph query is not free: 20 Hz
        if check:
            self.checked_wall = now
        need = self.tick_ns - self.window_ns
        for topic, v in list(self.acked.items()):
            if v >= need or topic in self.gone or topic in self.silent:
                continue
            if check and self.live.publishers(topic) == 0:
                if topic not in self.gone:
                    self._gone(topic)
                    self.get_logger().warn('%s has no publisher any more: not waiting for it'
                                           % topic)
                continue
            return False
        return True

    def _publish(self):
        ns_to_stamp(self.tick_ns, self.msg.clock)
        self.pub.publish(self.msg)
        self.diagnostics.tick(self.tick_ns)

    def _wait_for_graph(self, executor, stopped):
        """
        Wait until every topic waited for has a publisher and every reader of /clock matched.

        Past ``start_timeout_s`` the clock starts all the same (and says what it missed);
        then it waits ``start_delay_s`` more, spinning.

        :param executor: executor the node is added to.
        :param stopped: callable, true once the process should stop.
        """
        log = self.get_logger()
        t0 = time.monotonic()
        while not stopped() and (self.wait_topics or self.readers_n):
            missing = [t for t in self.wait_topics if self.count_publishers(t) == 0]
            readers = self.pub.get_subscription_count()
            if not missing and readers >= self.readers_n:
                break
            if time.monotonic() - t0 > self.start_timeout_s:
                log.warn('starting without publishers on %s, %d of %d /clock subscriptions '
                         'matched' % (missing, readers, self.readers_n))
                break
            executor.spin_once(timeout_sec=0.05)
        t0 = time.monotonic()
        while not stopped() and time.monotonic() - t0 < self.start_delay_s:
            executor.spin_once(timeout_sec=0.05)
        log.info('clock starts: %.0f Hz, real_time_factor %s, lockstep %s (window %d), '
                 'duration %s s, %d /clock subscriptions'
                 % (1e9 / self.period_ns, self.rtf or 'max', self.lockstep,
                    self.window_ns // self.period_ns + 1, self.duration_s or 'inf',
                    self.pub.get_subscription_count()))

    def _late_tick(self):
        """
        Give up waiting for the tick: say who did not acknowledge it, and stop waiting for them.

        An acknowledgement topic that missed it, or an odometry topic, is silent (not waited for
        until it delivers a newer stamp); the odometry the missing topic acknowledged on the
        clock's behalf is read by the clock itself from now on.
        """
        log = self.get_logger()
        self.late_ticks += 1
        log.warn('tick %.3f s not acknowledged by %s after %.1f s wall (%d so far)'
                 % (self.tick_ns * 1e-9,
                    [k for k, v in self.acked.items()
                     if v < self.tick_ns - self.window_ns],
                    self.lockstep_wait_s, self.late_ticks))
        for topic in list(self.acked):
            if (self.acked[topic] >= self.tick_ns - self.window_ns
                    or topic in self.gone or topic in self.silent):
                continue
            ack = topic in self.ack_topics
            if not ack and self.acked[topic] <= 0:
                # (the run starts at tick 0; a simulator that has not stepped past it
                # waits for its first command, up to its start_wait_s: not silent)
                continue
            if ack:
                self._take_over(topic)
            self.silent.add(topic)
            self.silent_n += 1
            log.warn('%s %s: not waited for until it delivers again (%d silences so far)'
                     % (topic, 'missed a tick' if ack else 'is silent', self.silent_n))

    def spin(self, executor, stopped):
        """
        Run the clock until the duration is reached or a stop is requested.

        :param executor: executor the node is added to.
        :param stopped: callable, true once the process should stop.
        """
        log = self.get_logger()
        self._wait_for_graph(executor, stopped)
        wall0 = time.monotonic()
        last_report = (wall0, 0)
        end_ns = int(round(self.duration_s * 1e9)) if self.duration_s > 0 else None
        self._publish()
        tick_wall = time.monotonic()
        while not stopped():
            now = time.monotonic()
            if self.lockstep and not self._all_acked():
                if now - tick_wall < self.lockstep_wait_s:
                    executor.spin_once(timeout_sec=0.05)
                    continue
                self._late_tick()
            if end_ns is not None and self.tick_ns >= end_ns:
                if self.lockstep and self.window_ns:
                    self.window_ns = 0      # drain the window: the last tick acknowledged
                    continue
                break
            next_ns = self.tick_ns + self.period_ns
            if self.rtf > 0.0:
                due = wall0 + next_ns * 1e-9 / self.rtf
                if now < due:
                    executor.spin_once(timeout_sec=min(due - now, 0.05))
                    continue
            self.tick_ns = next_ns
            self._publish()
            tick_wall = time.monotonic()
            if self.report_s > 0 and self.tick_ns - last_report[1] >= self.report_s * 1e9:
                rtf = (self.tick_ns - last_report[1]) * 1e-9 / (tick_wall - last_report[0])
                log.info('sim t=%.2f s, real-time factor %.2f' % (self.tick_ns * 1e-9, rtf))
                last_report = (tick_wall, self.tick_ns)
            executor.spin_once(timeout_sec=0.0)
        wall = time.monotonic() - wall0
        log.info('clock done: sim %.3f s in %.3f s wall, real-time factor %.3f, late ticks %d'
                 % (self.tick_ns * 1e-9, wall, self.tick_ns * 1e-9 / max(wall, 1e-9),
                    self.late_ticks))


def _spin(node, stopped):
    executor = make_executor()
    executor.add_node(node)
    node.spin(executor, stopped)


def main(args=None):
    """Entry point of ``ros2 run quad_sim sim_clock``."""
    return run_node(ClockNode, args, spin=_spin)


if __name__ == '__main__':
    raise SystemExit(main())
