"""
Relay stand-ins for an agent's nodes: the formation's message pattern without its math.

``ros2 run quad_bringup bench_agent_relay --ros-args -r __ns:=/quad1 -p mode:=sim ...``

The scaling benchmark (:mod:`quad_bench.scaling`) replaces every simulator, controller and
estimator of the formation graph by one of these, keeping the real clock, leader, topology
manager and recorder, so the same topics carry the same message types at the same rates with
the same lock-step dependencies, and no node computes anything. What that graph reaches is the
transport's (DDS + rclpy) own limit on the machine.

* ``sim``: on each /clock tick t, once the command for its previous odometry has arrived,
  publishes ``odom`` stamped t (the first tick needs no command), and in the graph's pattern
  each period up to the tick the same way (the graph's clock ticks every few periods);
* ``controller``: once ``odom`` and ``reference`` of one stamp are both in, publishes
  ``cmd_wrench`` and ``attitude_error`` with that stamp;
* ``estimator``: on each tick t, once every in-neighbour's sample of the previous tick is in
  (0 is ``/leader/state``, j is ``/quad<j>/estimate``), publishes ``estimate`` stamped t.

``pattern`` says whose message pattern they reproduce:

* ``graph`` (default): today's graph's. A relay stepped by /clock (sim, estimator) holds one
  /clock subscription (:func:`quad_core.node_utils.subscribe_clock`), and an estimator takes
  the switching schedule from ``/topology/graphs`` and holds, like the estimator node, the
  subscriptions of the current graph's in-neighbours and, ``subscribe_ahead_s`` before a
  switch, the next one's; it waits for the current graph's. Each relay publishes its
  ``/diagnostics`` once per second of sim time, as the node does
  (:class:`quad_core.diagnostics.Diagnostics`, ticked with the stamps it publishes).
* ``frozen``: the pattern of 2026-12-18, kept as a fixed yardstick (72 deliveries per tick at
  5 agents one process per node): a stepped relay has rclpy's time source's /clock
  subscription beside its own, and an estimator the in-neighbours of the first graph
  (``neighbours``) for the whole run.
"""

import time

from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from quad_core import cdr, names
from quad_core.config import ConfigError, Param
from quad_core.diagnostics import Diagnostics
from quad_core.msgs import REFERENCE_JOINTS, REFERENCE_POINTS, header_stamp_ns, ns_to_stamp, \
    stamp_to_ns
from quad_core.node_utils import declare_table, run_node, subscribe_clock
from quad_core.qos import (CLOCK_QOS, COMMAND_QOS, ESTIMATE_QOS, LATCHED_QOS, STATE_QOS,
                           STATUS_QOS)
from quad_topology.graphs import graph_index, in_neighbours, parse_schedule

#: an estimator relay that has waited this long (wall s) for an in-neighbour's sample goes on
#: without it (as the estimator node leaves a late neighbour out; a relay that waited forever
#: for a sample sent before its subscription matched stalled the relay graph, 2026-12-22)
WAIT_S = 2.0

#: the message patterns a relay can reproduce (see the module docstring)
PATTERNS = ('graph', 'frozen')

RELAY_PARAMS = (
    Param('mode', 'sim', 'which node to stand in for: sim, controller or estimator'),
    Param('pattern', 'graph', 'whose message pattern: graph (today\'s) or frozen (that of '
          '2026-12-18)'),
    Param('neighbours', [-1], 'estimator, frozen pattern: in-neighbours for the whole run (0 '
          'the leader, j agent j)'),
    Param('agent_id', 1, 'the agent it stands in for (its body frame; estimator, graph '
          'pattern: its in-neighbours)', lo=1),
    Param('information', 'thesis', 'graph pattern: the estimate\'s encoding, thesis or '
          'extended (quad_core.msgs.fill_reference)'),
    Param('subscribe_ahead_s', 0.0, 'estimator, graph pattern: sim time before a switch at '
          'which the next in-neighbours are subscribed (s)', lo=0.0),
    Param('rate_hz', 100.0, 'tick rate (Hz)', lo=1.0),
)


class AgentRelay(Node):
    """See the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('relay_node', **kwargs)
        p = declare_table(self, RELAY_PARAMS)
        self.mode, self.pattern = p['mode'], p['pattern']
        if self.pattern not in PATTERNS:
            raise ConfigError('parameter pattern must be one of %s (got %r)'
                              % (PATTERNS, self.pattern))
        self.period_ns = int(round(1e9 / p['rate_hz']))
        self.agent, self.ahead_s = p['agent_id'], p['subscribe_ahead_s']
        self.pending = []
        self.last = None
        self.have = {}
        self.subs = {}
        self.schedule = None
        self.wait_started = None
        self.missed = 0
        if self.mode == 'sim':
            self.out = Odometry()
            self.pub = self.create_publisher(Odometry, names.ODOM, STATE_QOS)
            self._tick_subscription()
            self.create_subscription(WrenchStamped, names.CMD_WRENCH, self.on_input('cmd'),
                                     COMMAND_QOS, raw=True)
        elif self.mode == 'controller':
            self.out = WrenchStamped()
            self.att = Vector3Stamped()
            self.pub = self.create_publisher(WrenchStamped, names.CMD_WRENCH, COMMAND_QOS)
            self.att_pub = self.create_publisher(Vector3Stamped, names.ATTITUDE_ERROR,
                                                 STATUS_QOS)
            self.create_subscription(Odometry, names.ODOM, self.on_input('odom'), STATE_QOS,
                                     raw=True)
            self.create_subscription(JointTrajectory, names.REFERENCE, self.on_input('ref'),
                                     ESTIMATE_QOS, raw=True)
        elif self.mode == 'estimator':
            self.out = JointTrajectory()
            self.out.points = [JointTrajectoryPoint(positions=[0.0] * 4,
                                                    velocities=[0.0] * 4)]
            self.pub = self.create_publisher(JointTrajectory, names.ESTIMATE, ESTIMATE_QOS)
            if self.pattern == 'frozen':
                self._hold([j for j in p['neighbours'] if j >= 0])
            else:
                self.create_subscription(String, names.TOPOLOGY_GRAPHS, self.on_graphs,
                                         LATCHED_QOS)
            self._tick_subscription()
        else:
            raise ConfigError('parameter mode must be sim, controller or estimator (got %r)'
                              % self.mode)
        if p['information'] not in REFERENCE_POINTS:
            raise ConfigError('parameter information must be one of %s (got %r)'
                              % (sorted(REFERENCE_POINTS), p['information']))
        # the graph's shapes of its messages (every value 0)
        body = names.body_frame(self.agent)
        self.shapes = {
            self.pub.topic_name: {
                'sim': lambda: cdr.odometry_shape(names.WORLD_FRAME, body),
                'controller': lambda: cdr.wrench_shape(body),
                'estimator': lambda: cdr.joint_trajectory_shape(
                    names.WORLD_FRAME, REFERENCE_JOINTS, REFERENCE_POINTS[p['information']]),
            }[self.mode]()}
        if self.mode == 'controller':
            self.shapes[self.att_pub.topic_name] = cdr.vector3_stamped_shape(body)
        self.published = 0
        self.diagnostics = (Diagnostics(self, lambda: ({'published': self.published,
                                                        'missed_waits': self.missed}, []))
                            if self.pattern == 'graph' else None)

    def _tick_subscription(self):
        """Subscribe to /clock as the pattern has it."""
        if self.pattern == 'frozen':
            self.create_subscription(ClockMsg, names.CLOCK, self.on_tick, CLOCK_QOS, raw=True)
        else:
            subscribe_clock(self, lambda msg: self.on_tick(stamp_to_ns(msg.clock)))

    def _hold(self, wanted):
        """Hold the subscriptions of in-neighbours ``wanted`` (and no other)."""
        for j in [j for j in self.subs if j not in wanted]:
            self.destroy_subscription(self.subs.pop(j))
        for j in wanted:
            if j not in self.subs:
                topic = names.LEADER_STATE if j == 0 else names.agent_topic(j, names.ESTIMATE)
                self.subs[j] = self.create_subscription(JointTrajectory, topic,
                                                        self.on_input(j), ESTIMATE_QOS,
                                                        raw=True)

    def on_graphs(self, msg):
        """Take the switching schedule, once; subscribe to the first graph's in-neighbours."""
        if self.schedule is None:
            self.schedule = parse_schedule(msg.data)
            self._waited_for(0)
            self.advance()

    def _waited_for(self, t_ns):
        """Return the in-neighbours whose samples of ``t_ns`` the estimator waits for."""
        if self.pattern == 'frozen':
            return list(self.subs)
        period, graphs = self.schedule
        g = graph_index(t_ns * 1e-9, period, len(graphs))
        g_next = graph_index(t_ns * 1e-9 + self.ahead_s, period, len(graphs))
        now = [j for j, _ in in_neighbours(graphs[g], self.agent)]
        self._hold(set(now) | {j for j, _ in in_neighbours(graphs[g_next], self.agent)})
        return now

    def _waited_too_long(self):
        """Return whether an estimator has waited :data:`WAIT_S` for a sample (then on)."""
        now = time.monotonic()
        if self.wait_started is None:
            self.wait_started = now
        if now - self.wait_started < WAIT_S:
            return False
        self.missed += 1
        self.get_logger().warn('a sample of t=%.2f s not in after %.1f s: on without it (%d '
                               'so far)' % (self.last * 1e-9, WAIT_S, self.missed),
                               throttle_duration_sec=1.0)
        return True

    def on_input(self, key):
        """Return a callback keeping the stamps of input ``key``."""
        def cb(data):
            self.have.setdefault(key, set()).add(header_stamp_ns(data))
            self.advance()
        return cb

    def on_tick(self, data):
        """
        Queue a tick (raw /clock data, or its stamp in ns).

        The graph's pattern: every period up to the tick, as the nodes fly them (a clock of
        several periods per tick, :data:`quad_bringup.graph.CLOCK_PERIODS_PER_TICK`); the
        frozen one: the tick alone (its clock ticks every period).
        """
        t = data if isinstance(data, int) else header_stamp_ns(data)
        queued = self.pending[-1] if self.pending else self.last
        if self.pattern == 'graph' and queued is not None and t > queued:
            self.pending.extend(range(queued + self.period_ns, t, self.period_ns))
        self.pending.append(t)
        self.advance()

    def _publish(self, pub, msg, t_ns):
        if self.pattern == 'graph':
            # as the graph's nodes: the message's bytes, written by quad_core.cdr
            pub.publish(self.shapes[pub.topic_name].pack(t_ns, ()))
            self.published += 1
            self.diagnostics.tick(t_ns)
            return
        ns_to_stamp(t_ns, msg.header.stamp)
        pub.publish(msg)

    def advance(self):
        """Publish whatever the inputs allow."""
        if self.mode == 'controller':
            both = self.have.get('odom', set()) & self.have.get('ref', set())
            for t in sorted(both):
                self._publish(self.pub, self.out, t)
                self._publish(self.att_pub, self.att, t)
                self.have['odom'].discard(t)
                self.have['ref'].discard(t)
            return
        if self.mode == 'estimator' and self.pattern == 'graph' and self.schedule is None:
            return
        while self.pending:
            t = self.pending[0]
            if self.mode == 'estimator':
                nbrs = self._waited_for(t if self.last is None else self.last)
            if self.last is not None:
                if self.mode == 'sim' and self.last not in self.have.get('cmd', ()):
                    return
                if self.mode == 'estimator' and not all(
                        self.last in self.have.get(j, ()) for j in nbrs) and \
                        not self._waited_too_long():
                    return
            self.wait_started = None
            self.pending.pop(0)
            if self.last is not None and t <= self.last:
                continue
            self._publish(self.pub, self.out, t)
            self.last = t


def main(args=None):
    """Entry point of ``bench_agent_relay``."""
    return run_node(AgentRelay, args)


if __name__ == '__main__':
    raise SystemExit(main())
