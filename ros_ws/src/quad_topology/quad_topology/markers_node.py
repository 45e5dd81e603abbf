"""
Markers node: the formation as ``visualization_msgs/MarkerArray`` for RViz and Foxglove.

``ros2 run quad_topology markers_node --ros-args -p use_sim_time:=true``

Subscribes to every agent's odometry and estimate, the leader's state and the current graph
(volatile: the newest data, no replay), and publishes :data:`quad_core.names.MARKERS` in the
``world`` frame at ``rate_hz`` of sim time (on the ``/clock`` ticks): the scene of
:mod:`quad_topology.markers` (vehicles, leader, estimates, the digraph as arrows from sender
to receiver, the desired formation polygon, 5 s trails). Each array opens with a DELETEALL,
so arrows of the previous graph disappear at a switch. With each array it publishes
:data:`quad_core.names.FORMATION_ERRORS` (labelled Float64MultiArray: ``formation_error_m_i``
and ``estimate_error_m_i`` per agent, NaN while unknown) for the live view's plots.
"""

import json

from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point
from nav_msgs.msg import Odometry
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray, String
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import Marker, MarkerArray

from quad_core import names
from quad_core.config import Param
from quad_core.msgs import (fill_labelled, ns_to_stamp, odometry_to_state, reference_from_msg,
                            stamp_to_ns)
from quad_core.node_utils import declare_table, run_node, subscribe_clock, take_tick
from quad_core.qos import LATCHED_QOS, VIEW_QOS
from quad_core.rotations import quat_to_rot
from quad_core.ticks import MAX_TICK_JUMP_PARAM, TickFilter
from quad_core.errors import TopologyError

from .formation_config import load_formation
from .graphs import as_adjacency
from .markers import FormationScene
from .topology_node import default_config_file

MARKERS_PARAMS = (
    Param('config_file', '', "formation YAML (n, offsets; '': the installed one)"),
    Param('rate_hz', 10.0, 'marker arrays per second of sim time', lo=0.1, hi=100.0),
    Param('trail_s', 5.0, 'length of the trails (sim s)', lo=0.0),
    Param('world_frame_id', names.WORLD_FRAME, 'frame of the markers'),
    MAX_TICK_JUMP_PARAM,
)
KINDS = {'arrow': Marker.ARROW, 'sphere': Marker.SPHERE, 'line_strip': Marker.LINE_STRIP}


class MarkersNode(Node):
    """The markers node; see the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('markers_node', **kwargs)
        p = declare_table(self, MARKERS_PARAMS)
        cfg = load_formation(p['config_file'] or default_config_file(), True)
        self.scene = FormationScene(cfg.n, cfg.offsets, p['trail_s'])
        self.period_ns = int(round(1e9 / p['rate_hz']))
        self.frame = p['world_frame_id']
        self.ticks = TickFilter(p['max_tick_jump_s'] * 1e9)
        self.next_ns = None
        self.published = 0
        self.rejected = 0
        self.pub = self.create_publisher(MarkerArray, names.MARKERS, VIEW_QOS)
        self.err_pub = self.create_publisher(Float64MultiArray, names.FORMATION_ERRORS,
                                             VIEW_QOS)
        self.err_msg = Float64MultiArray()
        self.err_labels = (['formation_error_m_%d' % i for i in range(1, cfg.n + 1)]
                           + ['estimate_error_m_%d' % i for i in range(1, cfg.n + 1)])
        subscribe_clock(self, self.on_clock)
        self.create_subscription(JointTrajectory, names.LEADER_STATE, self.on_leader, VIEW_QOS)
        self.create_subscription(String, names.TOPOLOGY_CURRENT, self.on_graph, LATCHED_QOS)
        for i in range(1, cfg.n + 1):
            self.create_subscription(Odometry, names.agent_topic(i, names.ODOM),
                                     self._odom(i), VIEW_QOS)
            self.create_subscription(JointTrajectory, names.agent_topic(i, names.ESTIMATE),
                                     self._estimate(i), VIEW_QOS)
        self.get_logger().info('markers of %d agents at %.1f Hz of sim time on %s'
                               % (cfg.n, p['rate_hz'], names.MARKERS))

    def _reject(self, what):
        self.rejected += 1
        self.get_logger().warn('rejected %s (%d so far)' % (what, self.rejected),
                               throttle_duration_sec=1.0)

    def _odom(self, i):
        def cb(msg):
            got = odometry_to_state(msg)
            if got is None:
                return self._reject('malformed odometry of agent %d' % i)
            self.scene.vehicle(i, got[0], got[1].p, quat_to_rot(got[1].q))
        return cb

    def _estimate(self, i):
        def cb(msg):
            got = reference_from_msg(msg)
            if got is None:
                return self._reject('malformed estimate of agent %d' % i)
            self.scene.estimate(i, got[1].p)
        return cb

    def on_leader(self, msg):
        """Take the leader's state."""
        got = reference_from_msg(msg)
        if got is None:
            return self._reject('malformed leader state')
        self.scene.leader_at(got[1].p)

    def on_graph(self, msg):
        """Take the current graph."""
        try:
            names.decode_current(msg.data)
            self.scene.graph(as_adjacency(json.loads(msg.data)['adjacency'], self.scene.n))
        except (ValueError, TypeError, KeyError, TopologyError):
            self._reject('malformed current graph')

    def on_clock(self, msg):
        """Publish a scene at each multiple of the period of sim time."""
        t_ns = stamp_to_ns(msg.clock)
        if not take_tick(self, self.ticks, t_ns):
            return
        if self.next_ns is not None and t_ns < self.next_ns:
            return
        self.next_ns = (t_ns // self.period_ns + 1) * self.period_ns
        self.publish(t_ns)

    def publish(self, t_ns):
        """Publish the scene stamped ``t_ns``."""
        out = MarkerArray()
        clear = Marker()
        clear.action = Marker.DELETEALL
        out.markers.append(clear)
        for s in self.scene.shapes():
            m = Marker()
            m.header.frame_id = self.frame
            ns_to_stamp(t_ns, m.header.stamp)
            m.ns, m.id, m.type, m.action = s.ns, s.id, KINDS[s.kind], Marker.ADD
            m.pose.orientation.w = 1.0
            m.scale.x, m.scale.y, m.scale.z = (float(v) for v in s.scale)
            m.color.r, m.color.g, m.color.b = (float(v) for v in s.rgb)
            m.color.a = float(s.alpha)
            m.lifetime = Duration(sec=1)
            if s.kind == 'sphere':
                m.pose.position.x, m.pose.position.y, m.pose.position.z = (
                    float(v) for v in s.points[0])
            else:
                m.points = [Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))
                            for p in s.points]
            out.markers.append(m)
        self.pub.publish(out)
        form, est = self.scene.errors()
        self.err_pub.publish(fill_labelled(self.err_msg, self.err_labels, list(form) + list(est)))
        self.published += 1


def main(args=None):
    """Entry point of ``ros2 run quad_topology markers_node``."""
    return run_node(MarkersNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
