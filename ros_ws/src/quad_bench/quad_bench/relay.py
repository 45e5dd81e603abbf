"""
Relay stand-ins for an agent's nodes: the formation's message pattern without its math.

``ros2 run quad_bringup bench_agent_relay --ros-args -r __ns:=/quad1 -p mode:=sim ...``

The scaling benchmark (:mod:`quad_bench.scaling`) replaces every simulator, controller and
estimator of the formation graph by one of these, keeping the real clock, leader, topology
manager and recorder, so the same topics carry the same message types at the same rates with
the same lock-step dependencies, and no node computes anything. What that graph reaches is the
transport's (DDS + rclpy) own limit on the machine.

* ``sim``: on each /clock tick t, once the command for its previous odometry has arrived,
  publishes ``odom`` stamped t (the first tick needs no command);
* ``controller``: once ``odom`` and ``reference`` of one stamp are both in, publishes
  ``cmd_wrench`` and ``attitude_error`` with that stamp;
* ``estimator``: on each tick t, once every in-neighbour's sample of the previous tick is in
  (``neighbours``: 0 is ``/leader/state``, j is ``/quad<j>/estimate``, the in-neighbours of the
  first graph, kept for the whole run), publishes ``estimate`` stamped t.
"""

from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from quad_core import names
from quad_core.config import ConfigError, Param
from quad_core.msgs import header_stamp_ns, ns_to_stamp
from quad_core.node_utils import declare_table, run_node
from quad_core.qos import CLOCK_QOS, COMMAND_QOS, ESTIMATE_QOS, STATE_QOS, STATUS_QOS

RELAY_PARAMS = (
    Param('mode', 'sim', 'which node to stand in for: sim, controller or estimator'),
    Param('neighbours', [-1], 'estimator: in-neighbours (0 the leader, j agent j)'),
    Param('rate_hz', 100.0, 'tick rate (Hz)', lo=1.0),
)


class AgentRelay(Node):
    """See the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('relay_node', **kwargs)
        p = declare_table(self, RELAY_PARAMS)
        self.mode = p['mode']
        self.period_ns = int(round(1e9 / p['rate_hz']))
        self.pending = []
        self.last = None
        self.have = {}
        if self.mode == 'sim':
            self.out = Odometry()
            self.pub = self.create_publisher(Odometry, names.ODOM, STATE_QOS)
            self.create_subscription(ClockMsg, names.CLOCK, self.on_tick, CLOCK_QOS, raw=True)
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
            self.nbrs = [j for j in p['neighbours'] if j >= 0]
            for j in self.nbrs:
                topic = names.LEADER_STATE if j == 0 else names.agent_topic(j, names.ESTIMATE)
                self.create_subscription(JointTrajectory, topic, self.on_input(j),
                                         ESTIMATE_QOS, raw=True)
            self.create_subscription(ClockMsg, names.CLOCK, self.on_tick, CLOCK_QOS, raw=True)
        else:
            raise ConfigError('parameter mode must be sim, controller or estimator (got %r)'
                              % self.mode)

    def on_input(self, key):
        """Return a callback keeping the stamps of input ``key``."""
        def cb(data):
            self.have.setdefault(key, set()).add(header_stamp_ns(data))
            self.advance()
        return cb

    def on_tick(self, data):
        """Queue a tick."""
        self.pending.append(header_stamp_ns(data))
        self.advance()

    def _publish(self, pub, msg, t_ns):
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
        while self.pending:
            t = self.pending[0]
            if self.last is not None:
                if self.mode == 'sim' and self.last not in self.have.get('cmd', ()):
                    return
                if self.mode == 'estimator' and not all(
                        self.last in self.have.get(j, ()) for j in self.nbrs):
                    return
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
