"""
Conversions between the core's arrays and standard ROS messages.

One home for every encoding used on the wire:

* nav_msgs/Odometry: ``pose`` in the world frame (ENU), ``twist`` in the child (body FLU)
  frame, as REP 105 prescribes. The body-frame encoding is a pure function
  (:func:`state_to_wire`, :func:`wire_to_state`) so that the offline runner can apply the same
  round trip and reproduce the node graph bit for bit.
* geometry_msgs/WrenchStamped: ``force.z`` is the collective thrust (N) along body z,
  ``torque`` the body torque (N m); header frame is the body frame.
* trajectory_msgs/JointTrajectory with joints ``x, y, z, yaw``: a reference, a leader state or
  a leader estimate (derivative orders 0-4 of the position, 0-2 of the yaw); see
  :func:`fill_reference`.

Message modules are imported lazily so the pure functions work without ROS installed.
"""

import math

import numpy as np

from . import cdr
from .cdr import header_stamp_ns  # noqa: F401 (the nodes' import)
from .kernels import load
from .state import QuadState
from .trajectories import RefSample

#: the odometry's attitude and world velocity (compiled when built)
_wire = load('quad_core.wire_kernel')


def state_to_wire(state):
    """
    Return the Odometry encoding of a state as arrays.

    :param state: QuadState.
    :returns: (position, quaternion xyzw, body linear velocity, body angular velocity).
    """
    v = odometry_values(state)
    return np.array(v[0:3]), np.array(v[3:7]), np.array(v[7:10]), np.array(v[10:13])


def wire_to_state(pos, quat_xyzw, v_body, w_body):
    """
    Inverse of :func:`state_to_wire`; the quaternion is renormalised.

    :param pos: position.
    :param quat_xyzw: orientation as x, y, z, w.
    :param v_body: linear velocity in the body frame.
    :param w_body: angular velocity in the body frame.
    :returns: QuadState.
    """
    q, v = _attitude_and_velocity(quat_xyzw, v_body)
    return QuadState(np.array(pos, dtype=float), v, q, np.array(w_body, dtype=float))


def wire_to_values(pos, quat_xyzw, v_body, w_body):
    """
    Return :func:`wire_to_state`'s state as its 13 floats: ``[p, v, q, w]`` (QuadState's order).

    The same operations (the attitude renormalised, the velocity rotated to the world by the
    same matrix product), so each value equals the state's to the bit; for a node that hands
    the values on (the LQR law takes floats) without building the state's arrays.

    :param pos: position.
    :param quat_xyzw: orientation as x, y, z, w.
    :param v_body: linear velocity in the body frame.
    :param w_body: angular velocity in the body frame.
    :returns: list of 13 floats.
    """
    o = _wire.attitude_and_velocity(*quat_xyzw, *v_body)
    return [float(e) for e in pos] + list(o[4:7]) + list(o[0:4]) + [float(e) for e in w_body]


def _attitude_and_velocity(quat_xyzw, v_body):
    """Return the renormalised quaternion (w, x, y, z) and the world velocity, as arrays."""
    o = _wire.attitude_and_velocity(*quat_xyzw, *v_body)
    return np.array(o[0:4]), np.array(o[4:7])


def stamp_to_ns(stamp):
    """
    Return a builtin_interfaces/Time as integer nanoseconds.

    :param stamp: message stamp.
    :returns: int.
    """
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_stamp(t_ns, stamp):
    """
    Fill a builtin_interfaces/Time from integer nanoseconds.

    :param t_ns: time in ns.
    :param stamp: message stamp to fill.
    :returns: the stamp.
    """
    stamp.sec = int(t_ns // 1_000_000_000)
    stamp.nanosec = int(t_ns % 1_000_000_000)
    return stamp


def _floats(v):
    """Return ``v`` (a numpy array or a sequence of numbers) as a list of Python floats."""
    return v.tolist() if isinstance(v, np.ndarray) else [float(e) for e in v]


def odometry_values(state):
    """
    Return the 13 values of a state's nav_msgs/Odometry, in the message's field order.

    Position, orientation (x, y, z, w), body linear and angular velocity (the world velocity
    rotated by ``R(q)^T``, :func:`quad_core.wire_kernel.body_velocity`): the one home of the
    encoding that :func:`state_to_wire`, :func:`fill_odometry` and :func:`odometry_bytes`
    share.

    :param state: QuadState, or its 13 floats ``[p, v, q, w]`` (``QuadState.to_vector``).
    :returns: list of 13 floats.
    """
    if isinstance(state, QuadState):
        x = _floats(state.p) + _floats(state.v) + _floats(state.q) + _floats(state.w)
    else:
        x = _floats(state)
    vb = _wire.body_velocity(x[6], x[7], x[8], x[9], x[3], x[4], x[5])
    return x[0:3] + [x[7], x[8], x[9], x[6]] + list(vb) + x[10:13]


def fill_odometry(msg, t_ns, state, frame_id, child_frame_id):
    """
    Fill a nav_msgs/Odometry from a state (the values of :func:`odometry_values`).

    :param msg: Odometry to fill.
    :param t_ns: stamp in ns.
    :param state: QuadState.
    :param frame_id: world frame name.
    :param child_frame_id: body frame name.
    :returns: the message.
    """
    v = odometry_values(state)
    ns_to_stamp(t_ns, msg.header.stamp)
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    pp, po = msg.pose.pose.position, msg.pose.pose.orientation
    pp.x, pp.y, pp.z = v[0:3]
    po.x, po.y, po.z, po.w = v[3:7]
    tl, ta = msg.twist.twist.linear, msg.twist.twist.angular
    tl.x, tl.y, tl.z = v[7:10]
    ta.x, ta.y, ta.z = v[10:13]
    return msg


def odometry_bytes(t_ns, state, frame_id, child_frame_id):
    """
    Return the serialized nav_msgs/Odometry of a state: :func:`fill_odometry`'s message.

    The bytes a publisher sends as they are (rclpy's ``publish(bytes)``), equal to
    serialising the filled message (tested).

    :param t_ns: stamp in ns.
    :param state: QuadState, or its 13 floats (:func:`odometry_values`).
    :param frame_id: world frame name.
    :param child_frame_id: body frame name.
    :returns: bytes.
    """
    return cdr.odometry_shape(frame_id, child_frame_id).pack(t_ns, odometry_values(state))


def odometry_to_state(msg):
    """
    Return (t_ns, QuadState) of a nav_msgs/Odometry; None if any field is not finite.

    :param msg: Odometry, or its serialized bytes (a ``raw=True`` subscription's,
        :mod:`quad_core.cdr`; None if they do not parse).
    :returns: (int, QuadState) or None.
    """
    return _odometry(msg, wire_to_state)


def odometry_to_values(msg):
    """
    Return (t_ns, the state's 13 floats) of a nav_msgs/Odometry, or None.

    The checks of :func:`odometry_to_state`, the values of :func:`wire_to_values`.

    :param msg: Odometry, or its serialized bytes.
    :returns: (int, list of 13 floats: :func:`wire_to_values`) or None.
    """
    return _odometry(msg, wire_to_values)


def _odometry(msg, convert):
    """Return (t_ns, ``convert`` of the wire values) of an Odometry, or None (checked)."""
    if isinstance(msg, (bytes, bytearray, memoryview)):
        try:
            t_ns, vals = cdr.odometry(msg)
        except cdr.CdrError:
            return None
    else:
        pp, po = msg.pose.pose.position, msg.pose.pose.orientation
        tl, ta = msg.twist.twist.linear, msg.twist.twist.angular
        vals = (pp.x, pp.y, pp.z, po.x, po.y, po.z, po.w, tl.x, tl.y, tl.z, ta.x, ta.y, ta.z)
        t_ns = stamp_to_ns(msg.header.stamp)
    if not all(map(math.isfinite, vals)):
        return None
    if abs(math.sqrt(vals[3] ** 2 + vals[4] ** 2 + vals[5] ** 2 + vals[6] ** 2) - 1.0) > 1e-3:
        return None
    return t_ns, convert(vals[0:3], vals[3:7], vals[7:10], vals[10:13])


def wrench_values(thrust, torque):
    """
    Return the 6 values of a command's geometry_msgs/Wrench: force (0, 0, thrust), torque.

    The one home of the encoding that :func:`fill_wrench` and :func:`wrench_bytes` share.

    :param thrust: collective thrust (N).
    :param torque: body torque (N m).
    :returns: list of 6 floats.
    """
    return [0.0, 0.0, float(thrust)] + _floats(torque)


def fill_wrench(msg, t_ns, thrust, torque, frame_id):
    """
    Fill a geometry_msgs/WrenchStamped command (the values of :func:`wrench_values`).

    :param msg: WrenchStamped to fill.
    :param t_ns: stamp in ns (the time of the state the command was computed from).
    :param thrust: collective thrust (N).
    :param torque: body torque (N m).
    :param frame_id: body frame name.
    :returns: the message.
    """
    v = wrench_values(thrust, torque)
    ns_to_stamp(t_ns, msg.header.stamp)
    msg.header.frame_id = frame_id
    f, m = msg.wrench.force, msg.wrench.torque
    f.x, f.y, f.z = v[0:3]
    m.x, m.y, m.z = v[3:6]
    return msg


def wrench_bytes(t_ns, thrust, torque, frame_id):
    """
    Return the serialized WrenchStamped command: :func:`fill_wrench`'s message.

    :param t_ns: stamp in ns.
    :param thrust: collective thrust (N).
    :param torque: body torque (N m).
    :param frame_id: body frame name.
    :returns: bytes.
    """
    return cdr.wrench_shape(frame_id).pack(t_ns, wrench_values(thrust, torque))


def vector3_stamped_bytes(t_ns, vector, frame_id):
    """
    Return a serialized geometry_msgs/Vector3Stamped.

    :param t_ns: stamp in ns.
    :param vector: x, y, z.
    :param frame_id: header frame.
    :returns: bytes.
    """
    return cdr.vector3_stamped_shape(frame_id).pack(t_ns, _floats(vector))


def wrench_to_command(msg):
    """
    Return (t_ns, thrust, torque) of a WrenchStamped command (values unchecked).

    :param msg: WrenchStamped, or its serialized bytes (:mod:`quad_core.cdr`).
    :returns: (int, float, numpy array).
    :raises quad_core.cdr.CdrError: for bytes that do not parse.
    """
    if isinstance(msg, (bytes, bytearray, memoryview)):
        t_ns, w = cdr.wrench(msg)
        return t_ns, float(w[2]), np.array(w[3:6])
    w = msg.wrench
    return (stamp_to_ns(msg.header.stamp), float(w.force.z),
            np.array([w.torque.x, w.torque.y, w.torque.z]))


REFERENCE_JOINTS = ['x', 'y', 'z', 'yaw']


#: per encoding of :func:`fill_reference`, its points' lengths (positions, velocities,
#: accelerations, effort)
REFERENCE_POINTS = {'extended': ((4, 4, 4, 0), (4, 4, 0, 0)), 'thesis': ((4, 4, 0, 0),)}


def reference_values(ref, information='extended'):
    """
    Return a reference's values in :func:`fill_reference`'s order, point after point.

    The one home of the encoding that :func:`fill_reference` and :func:`reference_bytes`
    share: ``points[0]``'s positions (x, y, z, yaw) and velocities, then (``extended``) its
    accelerations, ``points[1]``'s positions (jerk, yaw 0) and velocities (snap, yaw 0).

    :param ref: RefSample.
    :param information: ``extended`` or ``thesis`` (:func:`fill_reference`).
    :returns: list of floats (:data:`REFERENCE_POINTS` gives the lengths).
    """
    vals = [float(ref.p[0]), float(ref.p[1]), float(ref.p[2]), float(ref.psi),
            float(ref.v[0]), float(ref.v[1]), float(ref.v[2]), float(ref.psi_d1)]
    if information != 'thesis':
        vals += [float(ref.a[0]), float(ref.a[1]), float(ref.a[2]), float(ref.psi_d2),
                 float(ref.j[0]), float(ref.j[1]), float(ref.j[2]), 0.0,
                 float(ref.s[0]), float(ref.s[1]), float(ref.s[2]), 0.0]
    return vals


def fill_reference(msg, t_ns, ref, frame_id, information='extended'):
    """
    Fill a trajectory_msgs/JointTrajectory with a reference (a leader state or estimate).

    ``joint_names`` are ``x, y, z, yaw`` (world frame, m and rad). ``points[0]`` holds the
    derivative orders 0-2 in ``positions``, ``velocities`` and ``accelerations``; ``points[1]``
    holds orders 3-4 (jerk and snap; the yaw entries are 0) in its ``positions`` and
    ``velocities``. Both points have ``time_from_start`` 0. The yaw is a plain float, so an
    unwrapped angle survives past +-pi. Nothing is lost: every value is a float64. The values
    are :func:`reference_values`'.

    :param msg: JointTrajectory to fill.
    :param t_ns: stamp in ns.
    :param ref: RefSample.
    :param frame_id: world frame name.
    :param information: ``extended`` (every order above) or ``thesis``: ``points[0]`` holds
        positions and velocities only and there is no ``points[1]`` (position, velocity, yaw
        and yaw rate: what (4.7) and (4.10) estimate).
    :returns: the message.
    """
    from trajectory_msgs.msg import JointTrajectoryPoint
    vals = iter(reference_values(ref, information))
    ns_to_stamp(t_ns, msg.header.stamp)
    msg.header.frame_id = frame_id
    msg.joint_names = REFERENCE_JOINTS
    msg.points = []
    for lengths in REFERENCE_POINTS[information]:
        point = JointTrajectoryPoint()
        for field, k in zip(('positions', 'velocities', 'accelerations', 'effort'), lengths):
            setattr(point, field, [next(vals) for _ in range(k)])
        msg.points.append(point)
    return msg


def reference_bytes(t_ns, ref, frame_id, information='extended'):
    """
    Return the serialized reference: :func:`fill_reference`'s message.

    :param t_ns: stamp in ns.
    :param ref: RefSample.
    :param frame_id: world frame name.
    :param information: ``extended`` or ``thesis`` (:func:`fill_reference`).
    :returns: bytes.
    """
    return cdr.joint_trajectory_shape(frame_id, REFERENCE_JOINTS,
                                      REFERENCE_POINTS[information]).pack(
        t_ns, reference_values(ref, information))


#: the references read in one step (:func:`quad_core.cdr.joint_trajectory`'s ``expect``),
#: the thesis's shape first (the formation's default: a sample is tried against it first)
REFERENCE_EXPECT = (REFERENCE_JOINTS,
                    tuple(tuple(k[:3] for k in REFERENCE_POINTS[key])
                          for key in ('thesis', 'extended')))


def reference_from_msg(msg):
    """
    Return (t_ns, RefSample) of a reference JointTrajectory, or None if malformed.

    Accepts the encoding of :func:`fill_reference`; a message with only ``points[0]`` (no
    jerk and snap) is accepted with those set to 0, and missing velocities or accelerations
    are taken as 0 (:func:`reference_values_from_msg`, then :func:`reference_sample`).

    :param msg: JointTrajectory, or its serialized bytes (a ``raw=True`` subscription's,
        :mod:`quad_core.cdr`).
    :returns: (int, RefSample) or None.
    """
    got = reference_values_from_msg(msg)
    return None if got is None else (got[0], reference_sample(got[1]))


def reference_values_from_msg(msg):
    """
    Return (t_ns, values) of a reference JointTrajectory, or None if malformed or not finite.

    The values are the 20 of :func:`reference_values` with ``extended`` (``points[0]``'s
    positions, velocities and accelerations, ``points[1]``'s positions and velocities, four
    each), whatever the message held: what it did not hold is 0.

    :param msg: JointTrajectory, or its serialized bytes (a ``raw=True`` subscription's,
        :mod:`quad_core.cdr`).
    :returns: (int, list of 20 floats) or None.
    """
    if isinstance(msg, (bytes, bytearray, memoryview)):
        fast = cdr.joint_trajectory_values(msg, *REFERENCE_EXPECT)
        if fast is not None:        # (one of fill_reference's shapes: read in one step)
            t_ns, points, vals = fast
            flat = list(vals) if len(points) > 1 else list(vals) + _ZEROS12
            return (t_ns, flat) if all(map(math.isfinite, flat)) else None
        try:
            t_ns, joints, points = cdr.joint_trajectory(msg)
        except cdr.CdrError:
            return None
    else:
        t_ns, joints = stamp_to_ns(msg.header.stamp), list(msg.joint_names)
        points = [(p.positions, p.velocities, p.accelerations) for p in msg.points[:2]]
    if joints != REFERENCE_JOINTS or not points or not len(points[0][0]):
        return None
    # orders 0-2 from points[0], 3-4 from points[1] (positions, velocities); an empty
    # sequence is zeros, any other length than 4 malformed
    seqs = points[0][:3] + (tuple(points[1][:2]) if len(points) > 1 else ((), ()))
    flat = []
    for seq in seqs:
        if not len(seq):
            flat.extend(_ZEROS4)
        elif len(seq) == 4:
            flat.extend(float(e) for e in seq)
        else:
            return None
    return (t_ns, flat) if all(map(math.isfinite, flat)) else None


def reference_sample(flat):
    """
    Return the RefSample of a reference's 20 values (:func:`reference_values`, ``extended``).

    :param flat: the values (floats).
    :returns: RefSample.
    """
    return RefSample(
        np.array(flat[0:3]), np.array(flat[4:7]), np.array(flat[8:11]), np.array(flat[12:15]),
        np.array(flat[16:19]), float(flat[3]), float(flat[7]), float(flat[11]))


_ZEROS4 = (0.0, 0.0, 0.0, 0.0)
_ZEROS12 = [0.0] * 12


def fill_labelled(msg, labels, values):
    """
    Fill a std_msgs/Float64MultiArray with one labelled dimension per entry.

    The layout used by ``/leader/bounds`` and ``adaptive_diagnostics``: ``layout.dim[k]`` has
    label ``labels[k]``, size 1 and stride 1; ``data[k]`` is its value. A message that is
    filled again (the same labels, as a publishing node does) keeps its layout: only the data
    are written.

    :param msg: Float64MultiArray to fill.
    :param labels: entry names.
    :param values: entry values (floats).
    :returns: the message.
    """
    from std_msgs.msg import MultiArrayDimension
    if len(msg.layout.dim) != len(labels):
        msg.layout.dim = [MultiArrayDimension(label=n, size=1, stride=1) for n in labels]
    msg.data = [float(v) for v in values]
    return msg


def labelled_values(msg):
    """
    Return the dict label -> value of a labelled Float64MultiArray (:func:`fill_labelled`).

    :param msg: Float64MultiArray (also a deserialised bag message).
    :returns: dict.
    """
    return {d.label: float(v) for d, v in zip(msg.layout.dim, msg.data)}
