"""
Virtual leader node: publishes the leader's state from a named trajectory, stepped by /clock.

Publishes ``/leader/state`` (trajectory_msgs/JointTrajectory, joints x, y, z, yaw: position,
velocity, acceleration, jerk and snap, yaw and its two derivatives; the encoding of
:func:`quad_core.msgs.fill_reference`) at every multiple of ``1 / rate_hz`` of sim time, and,
latched, ``/leader/bounds`` (std_msgs/Float64MultiArray, one labelled entry per bound): the
bounds on the leader's acceleration (and higher derivatives) that the estimator gains must
exceed. The bounds are parameters, declared with the trajectory.

In lock-step the state of an instant goes out once the estimators that take it (a_i0 > 0 in
the graph of that instant, from the schedule on ``/topology/graphs``) subscribe
(:class:`quad_core.receivers.ReceiverGate`): the topic is volatile, and an estimator
subscribes to the leader at the switch that makes it a receiver.
"""

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray, String
from trajectory_msgs.msg import JointTrajectory

from quad_core import names
from quad_core.config import ConfigError, Param
from quad_core.msgs import fill_labelled, reference_bytes, stamp_to_ns
from quad_core.diagnostics import Diagnostics
from quad_core.liveness import Liveness
from quad_core.node_utils import (declare_table, held_publisher, run_node, subscribe_clock,
                                  take_tick)
from quad_core.receivers import RECEIVER_PARAMS, START_PARAMS, ReceiverGate
from quad_core.ticks import MAX_TICK_JUMP_PARAM, TickFilter
from quad_core.qos import ESTIMATE_QOS, LATCHED_QOS
from quad_core.trajectories import INFORMATION, make_trajectory

from .graphs import graph_index, out_neighbours, parse_schedule

LEADER_PARAMS = (
    Param('trajectory', 'formation_leader', 'built-in trajectory name'),
    Param('rate_hz', 100.0, 'publish rate in sim time (Hz)', lo=0.1, hi=1e5),
    Param('world_frame_id', names.WORLD_FRAME, 'world frame (ENU)'),
    MAX_TICK_JUMP_PARAM,
    Param('publish_ahead_n', 0, 'periods ahead of the tick the state is published (a '
          'free-running estimator steps at the tick with the sample of the tick)', lo=0, hi=10),
    Param('information', 'thesis', 'what the leader offers: thesis (position, velocity, yaw, '
          'yaw rate) or extended (also acceleration, jerk, snap, yaw acceleration)'),
    Param('lockstep', True, 'hold the state of an instant until the estimators that take it '
          'subscribe'),
) + RECEIVER_PARAMS + START_PARAMS + tuple(
    Param(n, d, desc, lo=0.0) for n, d, desc, _ in names.LEADER_BOUNDS_TABLE)


class LeaderNode(Node):
    """The virtual leader; see the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('leader_node', **kwargs)
        p = declare_table(self, LEADER_PARAMS)
        name = p['trajectory']
        try:
            self.traj = make_trajectory(name)
        except ValueError as exc:
            raise ConfigError('parameter trajectory: %s' % exc)
        rate = p['rate_hz']
        self.period_ns = int(round(1e9 / rate))
        self.ahead_ns = p['publish_ahead_n'] * self.period_ns
        self.ticks = TickFilter(p['max_tick_jump_s'] * 1e9)
        self.frame = p['world_frame_id']
        self.information = p['information']
        if self.information not in INFORMATION:
            raise ConfigError('parameter information must be one of %s (got %r)'
                              % (INFORMATION, self.information))
        self.bounds = [(n, p[n]) for n in names.LEADER_BOUND_NAMES]
        self.pub = held_publisher(self, JointTrajectory, names.LEADER_STATE, ESTIMATE_QOS, p)
        self._bpub = self.create_publisher(Float64MultiArray, names.LEADER_BOUNDS, LATCHED_QOS)
        self._bpub.publish(fill_labelled(Float64MultiArray(), names.LEADER_BOUND_NAMES,
                                         [v for _, v in self.bounds]))
        self.last_ns = None
        self.next_ns = self.until_ns = None
        self.published = 0
        self.lockstep = p['lockstep']
        self.receiver_fmt = p['receiver_node_format']
        self.schedule = None
        self.receivers = {}
        self.live = Liveness(self, on_change=self._pump)
        self.gate = ReceiverGate(self, self.pub.publisher, p['receiver_wait_s'],
                                 gone=lambda: self.live.gone)
        self.diagnostics = Diagnostics(self, lambda: (
            {'samples_published': self.published,
             'samples_newest_s': (self.last_ns or 0) * 1e-9,
             'rejected_ticks': self.ticks.rejected,
             'unconfirmed_receivers': self.gate.unconfirmed,
             'receiver_waits': self.gate.waits}, []),
            warn_on=('rejected_ticks', 'unconfirmed_receivers'))
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.retry = self.create_timer(0.002, self._pump, clock=steady)
        self.retry.cancel()
        self.create_subscription(String, names.TOPOLOGY_GRAPHS, self.on_graphs, LATCHED_QOS)
        subscribe_clock(self, self.on_clock)
        self.get_logger().info('leader: trajectory %s at %.1f Hz, bounds %s'
                               % (name, rate, dict(self.bounds)))

    def on_graphs(self, msg):
        """Take the switching schedule (who receives the leader when), once."""
        if self.schedule is not None:
            return
        try:
            self.schedule = parse_schedule(msg.data)
        except ValueError as exc:
            self.get_logger().error('rejected malformed graph schedule: %s' % exc)
            return
        self._pump()

    def on_clock(self, msg):
        """
        Publish the leader's state at every publish instant up to the tick.

        Instants between two ticks that arrive late are all published (never skipped), since
        the estimators wait for the leader's sample of every period.
        """
        t_ns = stamp_to_ns(msg.clock)
        if not take_tick(self, self.ticks, t_ns):
            return
        self.until_ns = t_ns - t_ns % self.period_ns + self.ahead_ns
        if self.next_ns is None:
            self.next_ns = self.until_ns    # the first instant: the first tick's
        self._pump()
        self.diagnostics.tick(t_ns)

    def _receivers(self, t_ns):
        """Return the estimators that take the state of ``t_ns`` (None: not known yet)."""
        if self.schedule is None:
            return None
        period, graphs = self.schedule
        g = graph_index(t_ns * 1e-9, period, len(graphs))
        if g not in self.receivers:     # (once per graph: the schedule does not change)
            self.receivers[g] = [self.receiver_fmt.format(i)
                                 for i in out_neighbours(graphs[g], 0)]
        return self.receivers[g]

    def _pump(self):
        """Publish every instant up to the newest tick its receivers allow."""
        if self.next_ns is None:
            return
        while self.next_ns <= self.until_ns:
            t_pub = self.next_ns
            if self.lockstep and self.gate.wait_s > 0.0:
                receivers = self._receivers(t_pub)
                if receivers is None or not self.gate.ready(receivers):
                    if self.retry.is_canceled():
                        self.retry.reset()
                    return
            self.pub.publish(reference_bytes(t_pub, self.traj.sample(t_pub * 1e-9),
                                             self.frame, self.information))
            self.last_ns = t_pub
            self.published += 1
            self.next_ns = t_pub + self.period_ns
        if not self.retry.is_canceled():
            self.retry.cancel()


def main(args=None):
    """Entry point of ``ros2 run quad_topology leader_node``."""
    return run_node(LeaderNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
