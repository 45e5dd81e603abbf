"""
``/diagnostics`` the ROS way: one ``diagnostic_msgs/DiagnosticArray`` per node and second.

:class:`Diagnostics` publishes, once per second of sim time, one ``DiagnosticStatus`` named
after the node's full name (``/quad3/estimator_node``), ``hardware_id`` the agent's namespace
(``quad3``, or the node's name outside one), with the level and message of
:class:`quad_core.health.Health` and every counter as a ``KeyValue``. A node that has sim time
in its callbacks calls :meth:`Diagnostics.tick` with it; the others poll their ROS clock
(``poll_s``), leaving out readings that leap or go back (another ``/clock`` publisher's).
"""

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType

from . import names
from .health import Health
from .liveness import full_name
from .msgs import ns_to_stamp
from .qos import STATUS_QOS
from .ticks import TickFilter

#: a polled ROS-time reading this far from the previous one is another /clock's (ns)
POLL_MAX_JUMP_NS = 1_000_000_000


class Diagnostics:
    """
    A node's periodic ``/diagnostics`` status.

    :param node: rclpy node.
    :param report: callable returning (counters dict, conditions list) for
        :meth:`quad_core.health.Health.report`.
    :param warn_on: counters whose growth is a WARN.
    :param poll_s: when set, a steady timer of this period reads the node's ROS clock (sim
        time with ``use_sim_time``) and reports when due.
    """

    def __init__(self, node, report, warn_on=(), poll_s=None):
        self.node = node
        self.report = report
        self.health = Health(warn_on)
        self.pub = node.create_publisher(DiagnosticArray, names.DIAGNOSTICS, STATUS_QOS)
        self.name = full_name(node.get_namespace(), node.get_name())
        ns = node.get_namespace().strip('/')
        self.hardware_id = ns or node.get_name()
        self.ros_time = TickFilter(POLL_MAX_JUMP_NS)
        if poll_s:
            node.create_timer(poll_s, self.tick, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def tick(self, t_ns=None):
        """
        Publish the status if one is due at ``t_ns``.

        :param t_ns: sim time (ns); None reads the node's ROS clock.
        """
        if t_ns is None:
            # the node's ROS time follows every /clock publisher: another clock's readings
            # are skipped
            t_ns = self.node.get_clock().now().nanoseconds
            if not self.ros_time.take(t_ns):
                return
        if not self.health.due(t_ns):
            return
        level, message, values = self.health.report(*self.report())
        msg = DiagnosticArray()
        ns_to_stamp(int(t_ns), msg.header.stamp)
        msg.status = [DiagnosticStatus(level=bytes([level]), name=self.name, message=message,
                                       hardware_id=self.hardware_id,
                                       values=[KeyValue(key=k, value=v) for k, v in values])]
        self.pub.publish(msg)
