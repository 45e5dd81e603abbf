"""Virtual leader node: publishes the leader's state from a named trajectory, stepped by /clock.

Publishes ``/leader/state`` (trajectory_msgs/JointTrajectory, joints x, y, z, yaw: position,
velocity, acceleration, jerk and snap, yaw and its two derivatives; the encoding of
:func:`quad_core.msgs.fill_reference`) at every multiple of ``1 / rate_hz`` of sim time, and,
latched, ``/leader/bounds`` (std_msgs/Float64MultiArray, one labelled entry per bound): the
bounds on the leader's acceleration (and higher derivatives) that the estimator gains must
exceed. The bounds are parameters, declared with the trajectory.
"""

from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from trajectory_msgs.msg import JointTrajectory

from quad_core.msgs import fill_reference, stamp_to_ns
from quad_core.node_utils import ConfigError, declare, run_node
from quad_core.qos import CLOCK_QOS, ESTIMATE_QOS, LATCHED_QOS
from quad_core.trajectories import make_trajectory

BOUNDS = (('accel_bound_mps2', 4.0, "bound on |p0''| per component (m/s^2)"),
          ('jerk_bound_mps3', 8.0, "bound on |p0'''| per component (m/s^3)"),
          ('snap_bound_mps4', 16.0, 'bound on the snap per component (m/s^4)'),
          ('snap_rate_bound_mps5', 32.0, "bound on the snap's rate per component (m/s^5)"),
          ('yaw_accel_bound_radps2', 0.0632, "bound on |psi0''| (rad/s^2)"),
          ('yaw_jerk_bound_radps3', 0.0127, "bound on |psi0'''| (rad/s^3)"))


class LeaderNode(Node):
    """The virtual leader; see the module docstring."""

    def __init__(self):
        super().__init__('leader')
        name = declare(self, 'trajectory', 'formation_leader', 'built-in trajectory name')
        try:
            self.traj = make_trajectory(name)
        except ValueError as exc:
            raise ConfigError('parameter trajectory: %s' % exc)
        rate = declare(self, 'rate_hz', 100.0, 'publish rate in sim time (Hz)', lo=0.1, hi=1e5)
        self.period_ns = int(round(1e9 / rate))
        self.frame = declare(self, 'world_frame_id', 'world', 'world frame (ENU)')
        self.bounds = [(n, declare(self, n, d, desc, lo=0.0)) for n, d, desc in BOUNDS]
        self.pub = self.create_publisher(JointTrajectory, '/leader/state', ESTIMATE_QOS)
        bpub = self.create_publisher(Float64MultiArray, '/leader/bounds', LATCHED_QOS)
        msg = Float64MultiArray()
        msg.layout.dim = [MultiArrayDimension(label=n, size=1, stride=1)
                          for n, _ in self.bounds]
        msg.data = [float(v) for _, v in self.bounds]
        bpub.publish(msg)
        self._bpub = bpub
        self.last_ns = None
        self.msg = JointTrajectory()
        self.create_subscription(ClockMsg, '/clock', self.on_clock, CLOCK_QOS)
        self.get_logger().info('leader: trajectory %s at %.1f Hz, bounds %s'
                               % (name, rate, dict(self.bounds)))

    def on_clock(self, msg):
        """Publish the leader's state at every publish instant up to the tick.

        Instants between two ticks that arrive late are all published (never skipped), since
        the estimators wait for the leader's sample of every period.
        """
        t_ns = stamp_to_ns(msg.clock)
        last = t_ns - t_ns % self.period_ns
        t_pub = last if self.last_ns is None else self.last_ns + self.period_ns
        while t_pub <= last:
            fill_reference(self.msg, t_pub, self.traj.sample(t_pub * 1e-9), self.frame)
            self.pub.publish(self.msg)
            self.last_ns = t_pub
            t_pub += self.period_ns


def main(args=None):
    """Entry point of ``ros2 run quad_topology leader_node``."""
    return run_node(LeaderNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
