"""
Controller node: tracks a reference with a selectable controller core.

Subscribes ``odom`` (nav_msgs/Odometry) and, with ``reference_source: topic``, ``reference``
(trajectory_msgs/JointTrajectory with joints x, y, z, yaw, the encoding of
:func:`quad_core.msgs.fill_reference`; in formation mode this is the agent's own estimate of the
virtual leader). ``formation_offset_m`` is added to the reference position (d_i0). Publishes
``cmd_wrench`` (geometry_msgs/WrenchStamped) stamped with the time of the state it was computed
from, and ``attitude_error`` (geometry_msgs/Vector3Stamped: roll, pitch and yaw minus their
desired values, rad). The adaptive cores (``controller: robust_adaptive`` or
``saturated_robust_adaptive``) also publish ``adaptive_diagnostics`` (std_msgs/Float64MultiArray,
one labelled dimension per entry: ``t_s``, the estimates of 1/m, J or 1/J and Pi, the tracking
error quaternion ``q_err_w..z``, the auxiliary quaternion, ``tau_d`` and one 0/1 flag per
limit). With ``wait_for_reference: true`` (lock-step) the command for the state at t waits for
the reference stamped t; with ``false`` (free-running) it uses the newest reference stamped
no later than t, its position and yaw brought to t by its velocity and yaw rate (counted), the
fitted feed-forward then derived along the reference's own stream.

Scheduling: the command is computed when an odometry message reaches the next control instant
(multiples of ``1 / control_rate_hz`` in the message's sim time), so the control rate is exact
in simulated time and the result does not depend on the machine's load. If odometry stops for
``odom_timeout_s`` the node stops commanding (the vehicle's failsafe takes over) and says so; a
non-finite odometry message is rejected and counted. A topic reference older than
``reference_timeout_s`` is replaced by a hold at its last position, with a warning.
"""

import math

from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory

import numpy as np

from quad_core import names
from quad_core.diagnostics import Diagnostics
from quad_core.health import ERROR, WARN
from quad_core.liveness import Liveness
from quad_core.msgs import (fill_labelled, odometry_to_state, odometry_to_values,
                            reference_from_msg, reference_values_from_msg,
                            vector3_stamped_bytes, wrench_bytes)
from quad_core.node_utils import ConfigError, declare_param, held_publisher, QuietTimer, run_node
from quad_core.qos import COMMAND_QOS, ESTIMATE_QOS, STATE_QOS, STATUS_QOS
from quad_core.receivers import START_PARAMS
from quad_core.ticks import MAX_TICK_JUMP_PARAM, TickFilter
from quad_core.trajectories import RefSample, make_trajectory

from .base import diagnostics_labels, diagnostics_values
from .factory import CONTROLLERS, NODE_PARAMS, build_controller
from .feedforward import KalmanDerivatives, make_reference_derivatives
from .lqr import attitude_error_of, limits_of


def make_core(node, kind):
    """
    Declare the parameters of core ``kind`` on ``node`` and build it.

    :param node: rclpy node.
    :param kind: one of :data:`quad_control.factory.CONTROLLERS`.
    :returns: a :class:`~quad_control.base.Controller`.
    """
    return build_controller(kind, lambda p, default: declare_param(node, p, default))


class ControllerNode(Node):
    """The controller node; see the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('controller_node', **kwargs)
        own = {p.name: p for p in NODE_PARAMS}
        kind = declare_param(self, own['controller'])
        if kind not in CONTROLLERS:
            raise ConfigError('parameter controller must be one of %s (got %r)'
                              % (CONTROLLERS, kind))
        self.controller = make_core(self, kind)
        self.adaptive = kind != 'lqr'
        v = {name: declare_param(self, p) for name, p in own.items() if name != 'controller'}
        v.update({p.name: declare_param(self, p) for p in START_PARAMS})
        rate = v['control_rate_hz']
        self.period_ns = int(round(1e9 / rate))
        self.source = v['reference_source']
        self.odom_timeout_s = v['odom_timeout_s']
        self.ref_timeout_s = v['reference_timeout_s']
        self.frame = v['body_frame_id']
        self.offset = np.array(v['formation_offset_m'])
        self.wait_ref = v['wait_for_reference']
        self._reference_input(v, rate)
        # lock-step LQR on the reference topic: states and references kept as the floats
        # the law takes (the same values as the arrays of the general path, to the bit)
        self.floats = (kind == 'lqr' and self.trajectory is None and self.wait_ref
                       and (self.derive is None or isinstance(self.derive, KalmanDerivatives)))
        self.offset_floats = self.offset.tolist()
        # lock-step on the reference topic: each command's reference is derived at its state
        self.derive_at_command = (self.derive is not None and self.trajectory is None
                                  and self.wait_ref)
        self.live = Liveness(self, on_change=self._gone_changed)
        # the node's ROS time follows every /clock publisher (rclpy's time source): readings
        # of another clock's time are not taken for the staleness check
        self.ros_time = TickFilter(declare_param(self, MAX_TICK_JUMP_PARAM) * 1e9)
        self.diagnostics = Diagnostics(self, self._health, warn_on=('rejected_inputs',))
        self.refs = {}
        self.refs_in_order = True   # (the references kept came in the order of their stamps)
        self.published = 0
        self.published_ns = 0
        self.extrapolated = 0       # free-running: references brought to the state's time
        self.max_lag_ns = 0
        self.ref_ns = None
        self.hold = None
        self.pending = None
        self.pub = held_publisher(self, WrenchStamped, names.CMD_WRENCH, COMMAND_QOS, v)
        self.att_pub = self.create_publisher(Vector3Stamped, names.ATTITUDE_ERROR, STATUS_QOS)
        self.diag_pub = (self.create_publisher(Float64MultiArray,
                                               names.ADAPTIVE_DIAGNOSTICS,
                                               STATUS_QOS) if self.adaptive else None)
        self.diag = Float64MultiArray()
        self.diag_labels = None
        # (raw: the callbacks read the few fields they need from the bytes, quad_core.cdr)
        self.create_subscription(Odometry, names.ODOM, self.on_odom, STATE_QOS, raw=True)
        # a steady timer that reads the ROS (sim) time: a timer on the ROS clock stalled the
        # events executor for seconds when another /clock publisher made that time leap; it
        # fires once the odometry has stopped for 0.25 s of wall time (each state pokes it)
        self.quiet = QuietTimer(self, QuietTimer.MAX_S, self.check_stale)
        self.next_ns = None
        self.last_odom_ns = None
        self.rejected = 0
        self.limit_steps = 0
        self.active_limits = ()
        self.stale = False
        self.get_logger().info('controller %s at %.1f Hz, reference %s'
                               % (kind, rate, v['trajectory'] if self.trajectory else 'topic'))

    def _reference_input(self, v, rate):
        """
        Set up where the reference comes from: a named trajectory or the reference topic.

        :param v: the node's declared parameter values.
        :param rate: control rate (Hz).
        :raises quad_core.config.ConfigError: on a bad trajectory or reference source.
        """
        name = v['trajectory']
        try:
            self.derive = make_reference_derivatives(v, 1.0 / rate)
        except ValueError as exc:
            raise ConfigError(str(exc))
        if self.source == 'trajectory':
            try:
                self.trajectory = make_trajectory(name)
            except ValueError as exc:
                raise ConfigError('parameter trajectory: %s' % exc)
        elif self.source == 'topic':
            self.trajectory = None
            self.create_subscription(JointTrajectory, names.REFERENCE, self.on_reference,
                                     ESTIMATE_QOS, raw=True)
        else:
            raise ConfigError("parameter reference_source must be 'trajectory' or 'topic' "
                              '(got %r)' % (self.source,))

    def on_reference(self, msg):
        """Keep the newest valid reference messages (by stamp; ``msg``: its bytes)."""
        parsed = (reference_values_from_msg if self.floats else reference_from_msg)(msg)
        if parsed is None:
            self.rejected += 1
            self.get_logger().warn('rejected malformed reference (%d so far)' % self.rejected,
                                   throttle_duration_sec=1.0)
            return
        t_ns, ref = parsed
        # the node's time: its newest state, or its ROS time once the states stopped
        now = max(self.last_odom_ns or 0, self.ros_time.last_ns or 0)
        if self.last_odom_ns is not None and t_ns - now > self.ros_time.max_jump_ns:
            self.rejected += 1
            self.get_logger().warn('rejected a reference stamped t=%.3f s, far ahead of the '
                                   'time (t=%.3f s): another clock (%d so far)'
                                   % (t_ns * 1e-9, now * 1e-9, self.rejected),
                                   throttle_duration_sec=1.0)
            return
        if self.floats:
            off = self.offset_floats
            ref[0:3] = [ref[0] + off[0], ref[1] + off[1], ref[2] + off[2]]
        else:
            ref.p = ref.p + self.offset
        if not self.wait_ref and self.derive is not None:
            # free-running: derive along the reference's own stream (consecutive stamps),
            # not at the state's instants, which need not meet the reference's
            if self.ref_ns is not None and t_ns <= self.ref_ns:
                return              # older than what is held
            ref = self.derive.update(t_ns * 1e-9, ref)
        if self.refs_in_order and self.refs and t_ns not in self.refs \
                and t_ns < self.ref_ns:
            self.refs_in_order = False      # (from now on the oldest is looked for)
        self.refs[t_ns] = ref
        if len(self.refs) > 200:
            # the oldest stamp: the first one kept while they came in order
            del self.refs[next(iter(self.refs)) if self.refs_in_order else min(self.refs)]
        self.ref_ns = t_ns if self.ref_ns is None else max(self.ref_ns, t_ns)
        self.hold = None
        if self.pending is not None and self.pending[0] in self.refs:
            self._command(*self.pending)

    def _gone_changed(self):
        if self.pending is not None:
            self._command(*self.pending)

    def reference(self, t_ns):
        """
        Return the reference for ``t_ns``, or None to wait for it.

        :param t_ns: time in ns.
        :returns: RefSample or None.
        """
        if self.trajectory is not None:
            return self.trajectory.sample(t_ns * 1e-9)
        if t_ns in self.refs:
            return self.refs[t_ns]
        gone = self.ref_ns is not None and self.live.dead(names.REFERENCE)
        if gone or (self.ref_ns is not None
                    and (t_ns - self.ref_ns) * 1e-9 > self.ref_timeout_s):
            if self.hold is None:
                self.get_logger().warn('reference %s at t=%.3f s: holding at its last '
                                       'position' % ('gone' if gone else 'stale', t_ns * 1e-9))
                r = self.refs[self.ref_ns]
                if self.floats:
                    self.hold = r[0:4] + [0.0] * 16
                else:
                    z = np.zeros(3)
                    self.hold = RefSample(r.p.copy(), z, z, z, z, r.psi, 0.0, 0.0)
            return self.hold
        if not self.wait_ref and self.ref_ns is not None:
            # free-running: the newest reference taken no later than the state (else the
            # newest), brought to the state's time by its own derivatives
            s = max((s for s in self.refs if s <= t_ns), default=self.ref_ns)
            if s != t_ns:
                self.extrapolated += 1
                self.max_lag_ns = max(self.max_lag_ns, t_ns - s)
            r = self.refs[s]
            tau = (t_ns - s) * 1e-9
            return RefSample(r.p + tau * r.v, r.v, r.a, r.j, r.s, r.psi + tau * r.psi_d1,
                             r.psi_d1, r.psi_d2)
        return None

    def on_odom(self, msg):
        """Compute and publish a command at each control instant (``msg``: its bytes)."""
        parsed = (odometry_to_values if self.floats else odometry_to_state)(msg)
        if parsed is None:
            self.rejected += 1
            self.get_logger().warn('rejected non-finite odometry (%d so far)' % self.rejected,
                                   throttle_duration_sec=1.0)
            return
        t_ns, state = parsed
        self.quiet.poke()
        self.ros_time.follow(t_ns)      # (the staleness check reads the ROS time rarely)
        self.last_odom_ns = t_ns
        if self.stale:
            self.get_logger().info('odometry back at t=%.3f s' % (t_ns * 1e-9))
            self.stale = False
        self.diagnostics.tick(t_ns)
        if self.next_ns is not None and t_ns < self.next_ns:
            return
        self._command(t_ns, state)

    def _command(self, t_ns, state):
        ref = self.reference(t_ns)
        if ref is None:
            self.pending = (t_ns, state)
            return
        self.pending = None
        try:
            thrust, torque, limits, err, out = self._law(t_ns, state, ref)
        except (ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
            self.get_logger().error('controller failed at t=%.3f s (%s); no command sent, the '
                                    'vehicle failsafe takes over' % (t_ns * 1e-9, exc),
                                    throttle_duration_sec=1.0)
            return
        if not (math.isfinite(thrust) and all(map(math.isfinite, torque))):
            self.get_logger().error('controller produced a non-finite command; not sent',
                                    throttle_duration_sec=1.0)
            return
        if limits:
            self.limit_steps += 1
        if limits != self.active_limits:
            self.get_logger().warn('limits active: %s (t=%.3f s, %d limited steps so far)'
                                   % (', '.join(limits) or 'none', t_ns * 1e-9,
                                      self.limit_steps))
            self.active_limits = limits
        # (bytes: the messages serialized by quad_core.cdr, rclpy sends them as they are)
        self.pub.publish(wrench_bytes(t_ns, thrust, torque, self.frame))
        self.published += 1
        self.published_ns = t_ns
        if err is not None:
            self.att_pub.publish(vector3_stamped_bytes(t_ns, err, self.frame))
        if self.diag_pub is not None:
            self._publish_diagnostics(t_ns, out)
        base = t_ns - t_ns % self.period_ns
        self.next_ns = base + self.period_ns

    def _law(self, t_ns, state, ref):
        """
        Return the command for ``state`` and ``ref`` of ``t_ns``, the derivatives filter run.

        :returns: (thrust, torque as 3 floats, active limits, attitude error or None, the
            core's ControlOutput or None on the floats path).
        """
        if self.floats:
            if self.derive_at_command:
                ref = self.derive.update_values(t_ns * 1e-9, ref)
            c = self.controller
            o = c.law_values(state, c.law_reference(ref))
            return o[0], o[1:4], limits_of(o), attitude_error_of(o), None
        if self.derive_at_command:
            ref = self.derive.update(t_ns * 1e-9, ref)
        out = self.controller.compute(t_ns * 1e-9, state, ref)
        return (out.thrust, np.asarray(out.torque, dtype=float).tolist(), out.limits,
                out.info.get('theta_err'), out)

    def _publish_diagnostics(self, t_ns, out):
        if self.diag_labels is None:
            self.diag_labels = diagnostics_labels(out.info)
        fill_labelled(self.diag, self.diag_labels, diagnostics_values(t_ns * 1e-9, out))
        self.diag_pub.publish(self.diag)

    def check_stale(self):
        """Warn once when odometry stops (commands stop with it); release a stale wait."""
        now = self.get_clock().now().nanoseconds
        if not self.ros_time.take(now):
            return
        if self.stale:
            self.diagnostics.tick(now)
        if self.pending is not None and self.reference(self.pending[0]) is not None:
            self._command(*self.pending)
        if self.last_odom_ns is None or self.stale:
            return
        if (now - self.last_odom_ns) * 1e-9 > self.odom_timeout_s:
            self.stale = True
            self.get_logger().warn('odometry stale for %.2f s: no commands are sent'
                                   % ((now - self.last_odom_ns) * 1e-9))

    def _health(self):
        counters = {'rejected_inputs': self.rejected, 'limited_steps': self.limit_steps,
                    'active_limits': ','.join(self.active_limits) or 'none',
                    'references_extrapolated': self.extrapolated,
                    'commands_published': self.published,
                    'commands_newest_s': self.published_ns * 1e-9,
                    'rejected_clock_readings': self.ros_time.rejected}
        cond = []
        if self.stale:
            cond.append((ERROR, 'odometry stale: no commands sent'))
        if self.hold is not None:
            cond.append((WARN, 'reference gone or stale: holding at its last position'))
        if self.pending is not None:
            cond.append((WARN, 'waiting for the reference of t=%.3f s' % (self.pending[0] * 1e-9)))
        return counters, cond

    def destroy_node(self):
        """Log counters, then destroy."""
        self.get_logger().info('limited steps %d, rejected inputs %d'
                               % (self.limit_steps, self.rejected))
        if self.extrapolated:
            self.get_logger().info('free-running: %d references extrapolated to their state, '
                                   'by up to %.3f s' % (self.extrapolated,
                                                        self.max_lag_ns * 1e-9))
        return super().destroy_node()


def main(args=None):
    """Entry point of ``ros2 run quad_control controller_node``."""
    return run_node(ControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
