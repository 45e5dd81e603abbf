"""
The messages the nodes read and write, as their serialized bytes (pure, no rclpy).

A subscription with ``raw=True`` hands its callback the CDR bytes of the message (XCDR1, as
rmw_fastrtps writes it: a 4-byte encapsulation header, then the fields in order, each aligned
to its size from the end of the header). Building the Python message object costs more than
the node's own work on it (measured: Odometry 66 us, WrenchStamped 41 us, JointTrajectory
23 us per message on this machine, about a fifth of a controller's CPU); reading the few
numbers it needs with :mod:`struct` costs a few microseconds and gives the same float64
values bit for bit. :mod:`quad_core.msgs` converts either form (its functions take a message
or its bytes); a truncated or otherwise malformed buffer raises :class:`CdrError`.

The other way, a :class:`Shape` writes a message of a fixed layout (its strings and sequence
lengths) with one :mod:`struct` call, and a node publishes the bytes as they are (rclpy's
``Publisher.publish(bytes)``); the same shape reads such a message back in one call, checking
its constants, and any message of another shape is read field by field to the same values.
Fast DDS leaves the padding between fields uninitialised where this module writes zeros, so
the bytes can differ from rclpy's serialisation in the padding only: the tests compare the
deserialised messages.
"""

import operator
import struct


_STAMP = struct.Struct('<iI')


def header_stamp_ns(data):
    """
    Return the header stamp of a serialized message that opens with a std_msgs/Header.

    The stamp (int32 sec, uint32 nanosec, little-endian CDR) sits right after the 4-byte CDR
    encapsulation header, so a raw subscription can order messages without deserialising them.

    :param data: CDR bytes (Odometry, WrenchStamped, JointTrajectory, Vector3Stamped, ...).
    :returns: int ns.
    """
    sec, nsec = _STAMP.unpack_from(data, 4)
    return sec * 1_000_000_000 + nsec


class CdrError(ValueError):
    """A serialized message that does not parse."""


class Reader:
    """
    A cursor over one CDR-encoded message.

    :param data: the serialized message (bytes, with its encapsulation header).
    :raises CdrError: for an unknown encapsulation.
    """

    def __init__(self, data):
        if len(data) < 4 or data[0] != 0 or data[1] not in (0, 1):
            raise CdrError('not a plain CDR message (header %r)' % bytes(data[:4]))
        self.data = data
        self.end = '<' if data[1] == 1 else '>'
        self.pos = 4

    def _take(self, fmt, size, align):
        self.pos += -(self.pos - 4) % align
        try:
            out = struct.unpack_from(self.end + fmt, self.data, self.pos)
        except struct.error as exc:
            raise CdrError('message ends early at byte %d: %s' % (self.pos, exc))
        self.pos += size
        return out

    def u32(self):
        """Return the next uint32."""
        return self._take('I', 4, 4)[0]

    def stamp_ns(self):
        """Return the next builtin_interfaces/Time as ns."""
        sec, nanosec = self._take('iI', 8, 4)
        return sec * 1_000_000_000 + nanosec

    def f64(self, k):
        """Return the next ``k`` float64 values (a tuple)."""
        return self._take('%dd' % k, 8 * k, 8) if k else ()

    def skip_f64(self, k):
        """Skip ``k`` float64 values (a covariance)."""
        self.pos += -(self.pos - 4) % 8 + 8 * k
        if self.pos > len(self.data):
            raise CdrError('message ends early at byte %d' % self.pos)

    def string(self):
        """Return the next string."""
        n = self.u32()
        if n == 0 or self.pos + n > len(self.data):
            raise CdrError('bad string length %d at byte %d' % (n, self.pos))
        s = bytes(self.data[self.pos:self.pos + n - 1]).decode('utf-8', 'replace')
        self.pos += n
        return s

    def f64_seq(self):
        """Return the next sequence<float64> (a tuple)."""
        n = self.u32()
        if n > (len(self.data) - self.pos) // 8:
            raise CdrError('bad sequence length %d at byte %d' % (n, self.pos))
        return self.f64(n)


def odometry(data):
    """
    Return (stamp ns, 13 values) of a serialized nav_msgs/Odometry.

    The values: position x, y, z, orientation x, y, z, w, linear x, y, z, angular x, y, z
    (covariances skipped).

    :param data: bytes.
    :returns: (int, tuple of 13 floats).
    :raises CdrError: when malformed.
    """
    fast = _odometry_fast(data)
    if fast is not None:
        return fast
    r = Reader(data)
    t_ns = r.stamp_ns()
    r.string()                      # header.frame_id
    r.string()                      # child_frame_id
    pose = r.f64(7)
    r.skip_f64(36)
    twist = r.f64(6)
    r.skip_f64(36)
    return t_ns, pose + twist


def odometry_pose(data):
    """
    Return (stamp ns, frame_id, child_frame_id, pose) of a serialized nav_msgs/Odometry.

    :param data: bytes.
    :returns: (int, str, str, tuple of 7 floats: position x, y, z, orientation x, y, z, w).
    :raises CdrError: when malformed.
    """
    r = Reader(data)
    t_ns = r.stamp_ns()
    frame, child = r.string(), r.string()
    return t_ns, frame, child, r.f64(7)


def wrench(data):
    """
    Return (stamp ns, force x, y, z, torque x, y, z) of a serialized WrenchStamped.

    :param data: bytes.
    :returns: (int, tuple of 6 floats).
    :raises CdrError: when malformed.
    """
    fast = _one_string_fast(data, 'wrench-read', 6)
    if fast is not None:
        return fast
    r = Reader(data)
    t_ns = r.stamp_ns()
    r.string()
    return t_ns, r.f64(6)


def joint_trajectory(data, expect=None):
    """
    Return (stamp ns, joint names, points) of a serialized trajectory_msgs/JointTrajectory.

    :param data: bytes.
    :param expect: optional (joint names, candidate point lengths): the shapes read in one
        step when the bytes have one of them (:func:`joint_trajectory_shape`'s ``points``,
        every effort empty); any other message is read field by field, to the same result.
    :returns: (int, list of str, list of (positions, velocities, accelerations) tuples).
    :raises CdrError: when malformed.
    """
    if expect is not None:
        fast = _joint_trajectory_fast(data, *expect)
        if fast is not None:
            return fast
    r = Reader(data)
    t_ns = r.stamp_ns()
    r.string()
    n = r.u32()
    if n > len(data):
        raise CdrError('bad joint_names length %d' % n)
    joints = [r.string() for _ in range(n)]
    m = r.u32()
    if m > len(data):
        raise CdrError('bad points length %d' % m)
    points = []
    for _ in range(m):
        pos, vel, acc = r.f64_seq(), r.f64_seq(), r.f64_seq()
        r.f64_seq()                 # effort
        r.stamp_ns()                # time_from_start
        points.append((pos, vel, acc))
    return t_ns, joints, points


# -- writing ---------------------------------------------------------------------------------
# A node that publishes the bytes (rclpy's ``Publisher.publish(bytes)``) skips building the
# Python message, rclpy's conversion of it to C and the serialisation: measured here, an
# Odometry costs 63 us to publish as a message to one reader and 21 us as bytes.

class Shape:
    """
    The layout of one message shape as a :class:`struct.Struct` (XCDR1, little-endian).

    Built field by field in the message's order, each aligned to its size from the end of the
    4-byte encapsulation header (which the struct writes first). Strings and sequence lengths
    are constants of the shape; the stamp and the float64 values are its slots, filled by
    :meth:`pack` in the order they were added. The same layout reads a message of this shape
    (:meth:`unpack`), checking its constants.
    """

    def __init__(self):
        self._fmt = ['<2B2x']
        self._pos = 0
        self.template = [0, 1]      # representation: CDR little-endian, no options
        self.slots = []
        self.struct = None

    def _align(self, n):
        pad = -self._pos % n
        if pad:
            self._fmt.append('%dx' % pad)
            self._pos += pad

    def _field(self, fmt, size, align, value, slot):
        self._align(align)
        self._fmt.append(fmt)
        self._pos += size
        if slot:
            self.slots.append(len(self.template))
        self.template.append(value)

    def u32(self, value):
        """Add a constant uint32 (a string's or a sequence's length)."""
        self._field('I', 4, 4, value, False)
        return self

    def stamp(self):
        """Add a builtin_interfaces/Time: two slots, seconds and nanoseconds."""
        self._field('i', 4, 4, 0, True)
        self._field('I', 4, 4, 0, True)
        return self

    def string(self, text):
        """Add ``text``, a constant: its length, its bytes and the terminating NUL."""
        data = text.encode('utf-8') + b'\x00'
        self.u32(len(data))
        self._fmt.append('%ds' % len(data))
        self._pos += len(data)
        self.template.append(data)
        return self

    def any_string(self, size):
        """Add a string of ``size`` bytes with its NUL, whatever it says (for reading)."""
        self.u32(size)
        self._fmt.append('%dx' % size)
        self._pos += size
        return self

    def f64(self, k):
        """Add ``k`` float64 slots (none: no alignment, as Fast CDR writes an empty array)."""
        for _ in range(k):
            self._field('d', 8, 8, 0.0, True)
        return self

    def zeros_f64(self, k):
        """Add ``k`` float64 values that are always 0 (a covariance)."""
        self._align(8)
        self._fmt.append('%dx' % (8 * k))
        self._pos += 8 * k
        return self

    def f64_seq(self, k):
        """Add a sequence<float64> of ``k`` slots."""
        return self.u32(k).f64(k)

    def done(self):
        """Compile the struct; returns self."""
        self.struct = struct.Struct(''.join(self._fmt))
        const = [i for i in range(len(self.template)) if i not in self.slots]
        self._constants = operator.itemgetter(*const)
        self._expected = self._constants(self.template)
        self._values = operator.itemgetter(*self.slots[2:]) if len(self.slots) > 3 else (
            lambda vals: tuple(vals[i] for i in self.slots[2:]))
        return self

    def pack(self, t_ns, values):
        """
        Return the message's bytes.

        :param t_ns: the header stamp (ns).
        :param values: the float64 slots in order.
        :returns: bytes.
        """
        args = list(self.template)
        slots = self.slots
        args[slots[0]], args[slots[1]] = divmod(t_ns, 1_000_000_000)
        for i, v in zip(slots[2:], values):
            args[i] = v
        return self.struct.pack(*args)

    def unpack(self, data):
        """
        Return (stamp ns, the float64 slots) of a message of this shape, or None.

        None when the bytes are not of this shape (too short, or an encapsulation, a string
        or a length differs): the caller then reads them field by field. Bytes after the
        shape's end are ignored, as :class:`Reader` ignores them (rclpy's serialisation of
        some messages ends in a few bytes of padding).

        :param data: bytes.
        :returns: (int, tuple of floats) or None.
        """
        if len(data) < self.struct.size:
            return None
        vals = self.struct.unpack_from(data)
        if self._constants(vals) != self._expected:
            return None
        s = self.slots
        return vals[s[0]] * 1_000_000_000 + vals[s[1]], self._values(vals)


_SHAPES = {}


def _shape(key, build):
    shape = _SHAPES.get(key)
    if shape is None:
        if len(_SHAPES) > 1000:     # a node sees a handful; never grow without bound
            _SHAPES.clear()
        shape = _SHAPES[key] = build(Shape()).done()
    return shape


def odometry_shape(frame_id, child_frame_id):
    """
    Return the :class:`Shape` of a nav_msgs/Odometry with these frames, covariances 0.

    Slots: position x, y, z, orientation x, y, z, w, linear x, y, z, angular x, y, z.
    """
    return _shape(('odom', frame_id, child_frame_id), lambda s: s.stamp().string(frame_id)
                  .string(child_frame_id).f64(7).zeros_f64(36).f64(6).zeros_f64(36))


def wrench_shape(frame_id):
    """Return the :class:`Shape` of a geometry_msgs/WrenchStamped (force, torque)."""
    return _shape(('wrench', frame_id), lambda s: s.stamp().string(frame_id).f64(6))


def vector3_stamped_shape(frame_id):
    """Return the :class:`Shape` of a geometry_msgs/Vector3Stamped (x, y, z)."""
    return _shape(('vector3', frame_id), lambda s: s.stamp().string(frame_id).f64(3))


def tf_message_shape(frame_id, child_frame_id):
    """
    Return the :class:`Shape` of a tf2_msgs/TFMessage of one transform.

    Slots: translation x, y, z, rotation x, y, z, w.
    """
    return _shape(('tf', frame_id, child_frame_id), lambda s: s.u32(1).stamp()
                  .string(frame_id).string(child_frame_id).f64(7))


def joint_trajectory_shape(frame_id, joint_names, points):
    """
    Return the :class:`Shape` of a trajectory_msgs/JointTrajectory.

    :param frame_id: header frame.
    :param joint_names: the joint names.
    :param points: per point, the lengths of positions, velocities, accelerations and effort;
        every ``time_from_start`` is 0.
    :returns: Shape; slots: each point's sequences in order.
    """
    def build(s):
        s.stamp().string(frame_id).u32(len(joint_names))
        for name in joint_names:
            s.string(name)
        s.u32(len(points))
        for lengths in points:
            for k in lengths:
                s.f64_seq(k)
            s.u32(0).u32(0)         # time_from_start: int32 sec, uint32 nanosec
        return s
    return _shape(('trajectory', frame_id, tuple(joint_names), tuple(map(tuple, points))),
                  build)


# -- reading in one step ---------------------------------------------------------------------
# A message of a shape seen before (its strings' lengths and, for a trajectory, its joints
# and sequence lengths) is read with one struct call; its constants are checked, so a message
# of any other shape is read field by field (Reader) and gets the same values. Measured here:
# an Odometry 5.1 -> 1.6 us, a reference trajectory 16 -> 3 us.

_U32 = struct.Struct('<I')


def _string_lengths(data, k):
    """Return the lengths of the ``k`` strings that follow the stamp, or None."""
    out, pos = [], 12
    for _ in range(k):
        if pos + 4 > len(data):
            return None
        n = _U32.unpack_from(data, pos)[0]
        if n == 0 or pos + 4 + n > len(data):
            return None
        out.append(n)
        pos += 4 + n
        pos += -pos % 4
    return out


def _odometry_fast(data):
    if len(data) < 16 or data[0] != 0 or data[1] != 1:
        return None
    lengths = _string_lengths(data, 2)
    if lengths is None:
        return None
    shape = _shape(('odom-read',) + tuple(lengths), lambda s: s.stamp()
                   .any_string(lengths[0]).any_string(lengths[1]).f64(7).zeros_f64(36)
                   .f64(6).zeros_f64(36))
    return shape.unpack(data)


def joint_trajectory_values(data, joint_names, candidates):
    """
    Read a serialized JointTrajectory of a known shape in one step.

    :param data: bytes.
    :param joint_names: the joint names it must have.
    :param candidates: the point lengths it may have (:func:`joint_trajectory`'s ``expect``).
    :returns: (stamp ns, the candidate it has, every sequence's values in order), or None
        when it has none of those shapes (then read it with :func:`joint_trajectory`).
    """
    if len(data) < 16 or data[0] != 0 or data[1] != 1:
        return None
    lengths = _string_lengths(data, 1)
    if lengths is None:
        return None
    for points in candidates:
        def build(s):
            s.stamp().any_string(lengths[0]).u32(len(joint_names))
            for name in joint_names:
                s.string(name)
            s.u32(len(points))
            for k in points:
                s.f64_seq(k[0]).f64_seq(k[1]).f64_seq(k[2]).u32(0).u32(0).u32(0)
            return s
        shape = _shape(('trajectory-read', lengths[0], tuple(joint_names), points), build)
        got = shape.unpack(data)
        if got is not None:
            return got[0], points, got[1]
    return None


def _one_string_fast(data, key, k):
    """Read a header-stamped message of one string and ``k`` float64 values in one step."""
    if len(data) < 16 or data[0] != 0 or data[1] != 1:
        return None
    lengths = _string_lengths(data, 1)
    if lengths is None:
        return None
    return _shape((key, lengths[0]),
                  lambda s: s.stamp().any_string(lengths[0]).f64(k)).unpack(data)


def _joint_trajectory_fast(data, joint_names, candidates):
    got = joint_trajectory_values(data, joint_names, candidates)
    if got is not None:
        t_ns, points, vals = got
        out, i = [], 0
        for k in points:
            seqs = []
            for n in k:
                seqs.append(vals[i:i + n])
                i += n
            out.append(tuple(seqs))
        return t_ns, list(joint_names), out
    return None
