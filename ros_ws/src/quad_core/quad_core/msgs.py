"""Conversions between the core's arrays and standard ROS messages.

One home for every encoding used on the wire:

* nav_msgs/Odometry: ``pose`` in the world frame (ENU), ``twist`` in the child (body FLU)
  frame, as REP 105 prescribes. The body-frame encoding is a pure function
  (:func:`state_to_wire`, :func:`wire_to_state`) so that the offline runner can apply the same
  round trip and reproduce the node graph bit for bit.
* geometry_msgs/WrenchStamped: ``force.z`` is the collective thrust (N) along body z,
  ``torque`` the body torque (N m); header frame is the body frame.
* trajectory_msgs/MultiDOFJointTrajectory with one point: a reference (position and yaw
  quaternion, velocity and yaw rate, acceleration and yaw acceleration), world frame.

Message modules are imported lazily so the pure functions work without ROS installed.
"""

import math

import numpy as np

from .rotations import quat_to_rot, quat_yaw
from .state import QuadState


def state_to_wire(state):
    """Return the Odometry encoding of a state as arrays.

    :param state: QuadState.
    :returns: (position, quaternion xyzw, body linear velocity, body angular velocity).
    """
    R = quat_to_rot(state.q)
    q = state.q
    return (np.array(state.p, dtype=float), np.array([q[1], q[2], q[3], q[0]]),
            R.T @ state.v, np.array(state.w, dtype=float))


def wire_to_state(pos, quat_xyzw, v_body, w_body):
    """Inverse of :func:`state_to_wire`; the quaternion is renormalised.

    :param pos: position.
    :param quat_xyzw: orientation as x, y, z, w.
    :param v_body: linear velocity in the body frame.
    :param w_body: angular velocity in the body frame.
    :returns: QuadState.
    """
    q = np.array([quat_xyzw[3], quat_xyzw[0], quat_xyzw[1], quat_xyzw[2]], dtype=float)
    q /= np.linalg.norm(q)
    R = quat_to_rot(q)
    return QuadState(np.array(pos, dtype=float), R @ np.asarray(v_body, dtype=float), q,
                     np.array(w_body, dtype=float))


def stamp_to_ns(stamp):
    """Return a builtin_interfaces/Time as integer nanoseconds.

    :param stamp: message stamp.
    :returns: int.
    """
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_stamp(t_ns, stamp):
    """Fill a builtin_interfaces/Time from integer nanoseconds.

    :param t_ns: time in ns.
    :param stamp: message stamp to fill.
    :returns: the stamp.
    """
    stamp.sec = int(t_ns // 1_000_000_000)
    stamp.nanosec = int(t_ns % 1_000_000_000)
    return stamp


def fill_odometry(msg, t_ns, state, frame_id, child_frame_id):
    """Fill a nav_msgs/Odometry from a state.

    :param msg: Odometry to fill.
    :param t_ns: stamp in ns.
    :param state: QuadState.
    :param frame_id: world frame name.
    :param child_frame_id: body frame name.
    :returns: the message.
    """
    pos, qxyzw, vb, wb = state_to_wire(state)
    ns_to_stamp(t_ns, msg.header.stamp)
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    pp, po = msg.pose.pose.position, msg.pose.pose.orientation
    pp.x, pp.y, pp.z = float(pos[0]), float(pos[1]), float(pos[2])
    po.x, po.y, po.z, po.w = (float(c) for c in qxyzw)
    tl, ta = msg.twist.twist.linear, msg.twist.twist.angular
    tl.x, tl.y, tl.z = float(vb[0]), float(vb[1]), float(vb[2])
    ta.x, ta.y, ta.z = float(wb[0]), float(wb[1]), float(wb[2])
    return msg


def odometry_to_state(msg):
    """Return (t_ns, QuadState) of a nav_msgs/Odometry; None if any field is not finite.

    :param msg: Odometry.
    :returns: (int, QuadState) or None.
    """
    pp, po = msg.pose.pose.position, msg.pose.pose.orientation
    tl, ta = msg.twist.twist.linear, msg.twist.twist.angular
    vals = (pp.x, pp.y, pp.z, po.x, po.y, po.z, po.w, tl.x, tl.y, tl.z, ta.x, ta.y, ta.z)
    if not all(math.isfinite(v) for v in vals):
        return None
    if abs(math.sqrt(po.x ** 2 + po.y ** 2 + po.z ** 2 + po.w ** 2) - 1.0) > 1e-3:
        return None
    return stamp_to_ns(msg.header.stamp), wire_to_state(
        vals[0:3], vals[3:7], vals[7:10], vals[10:13])


def fill_wrench(msg, t_ns, thrust, torque, frame_id):
    """Fill a geometry_msgs/WrenchStamped command.

    :param msg: WrenchStamped to fill.
    :param t_ns: stamp in ns (the time of the state the command was computed from).
    :param thrust: collective thrust (N).
    :param torque: body torque (N m).
    :param frame_id: body frame name.
    :returns: the message.
    """
    ns_to_stamp(t_ns, msg.header.stamp)
    msg.header.frame_id = frame_id
    msg.wrench.force.x = 0.0
    msg.wrench.force.y = 0.0
    msg.wrench.force.z = float(thrust)
    msg.wrench.torque.x = float(torque[0])
    msg.wrench.torque.y = float(torque[1])
    msg.wrench.torque.z = float(torque[2])
    return msg


def wrench_to_command(msg):
    """Return (t_ns, thrust, torque) of a WrenchStamped command (values unchecked).

    :param msg: WrenchStamped.
    :returns: (int, float, numpy array).
    """
    w = msg.wrench
    return (stamp_to_ns(msg.header.stamp), float(w.force.z),
            np.array([w.torque.x, w.torque.y, w.torque.z]))


def fill_reference(msg, t_ns, ref, frame_id):
    """Fill a trajectory_msgs/MultiDOFJointTrajectory with one point from a RefSample.

    :param msg: MultiDOFJointTrajectory to fill.
    :param t_ns: stamp in ns.
    :param ref: RefSample (jerk and snap are not encoded).
    :param frame_id: world frame name.
    :returns: the message.
    """
    from geometry_msgs.msg import Transform, Twist
    from trajectory_msgs.msg import MultiDOFJointTrajectoryPoint
    ns_to_stamp(t_ns, msg.header.stamp)
    msg.header.frame_id = frame_id
    point = MultiDOFJointTrajectoryPoint()
    tf = Transform()
    tf.translation.x, tf.translation.y, tf.translation.z = (float(c) for c in ref.p)
    tf.rotation.z, tf.rotation.w = math.sin(0.5 * ref.psi), math.cos(0.5 * ref.psi)
    vel, acc = Twist(), Twist()
    vel.linear.x, vel.linear.y, vel.linear.z = (float(c) for c in ref.v)
    vel.angular.z = float(ref.psi_d1)
    acc.linear.x, acc.linear.y, acc.linear.z = (float(c) for c in ref.a)
    acc.angular.z = float(ref.psi_d2)
    point.transforms = [tf]
    point.velocities = [vel]
    point.accelerations = [acc]
    msg.points = [point]
    return msg


def reference_from_msg(msg):
    """Return (t_ns, RefSample) of a one-point MultiDOFJointTrajectory, None if malformed.

    The yaw is read from the quaternion; jerk and snap are zero.

    :param msg: MultiDOFJointTrajectory.
    :returns: (int, RefSample) or None.
    """
    from .trajectories import RefSample
    if not msg.points or not msg.points[0].transforms:
        return None
    pt = msg.points[0]
    tf = pt.transforms[0]
    vel = pt.velocities[0] if pt.velocities else None
    acc = pt.accelerations[0] if pt.accelerations else None
    p = np.array([tf.translation.x, tf.translation.y, tf.translation.z])
    r = tf.rotation
    psi = float(quat_yaw([r.w, r.x, r.y, r.z]))
    v = np.array([vel.linear.x, vel.linear.y, vel.linear.z]) if vel else np.zeros(3)
    a = np.array([acc.linear.x, acc.linear.y, acc.linear.z]) if acc else np.zeros(3)
    psi1 = vel.angular.z if vel else 0.0
    psi2 = acc.angular.z if acc else 0.0
    vals = np.concatenate([p, v, a, [psi, psi1, psi2, r.x, r.y, r.z, r.w]])
    if not np.all(np.isfinite(vals)):
        return None
    z = np.zeros(3)
    return stamp_to_ns(msg.header.stamp), RefSample(p, v, a, z, z.copy(), psi, psi1, psi2)
