"""
The fields the nodes read, straight from a message's serialized bytes (pure, no rclpy).

A subscription with ``raw=True`` hands its callback the CDR bytes of the message (XCDR1, as
rmw_fastrtps writes it: a 4-byte encapsulation header, then the fields in order, each aligned
to its size from the end of the header). Building the Python message object costs more than
the node's own work on it (measured: Odometry 66 us, WrenchStamped 41 us, JointTrajectory
23 us per message on this machine, about a fifth of a controller's CPU); reading the few
numbers it needs with :mod:`struct` costs a few microseconds and gives the same float64
values bit for bit. :mod:`quad_core.msgs` converts either form (its functions take a message
or its bytes); a truncated or otherwise malformed buffer raises :class:`CdrError`.
"""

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
    r = Reader(data)
    t_ns = r.stamp_ns()
    r.string()                      # header.frame_id
    r.string()                      # child_frame_id
    pose = r.f64(7)
    r.skip_f64(36)
    twist = r.f64(6)
    r.skip_f64(36)
    return t_ns, pose + twist


def wrench(data):
    """
    Return (stamp ns, force x, y, z, torque x, y, z) of a serialized WrenchStamped.

    :param data: bytes.
    :returns: (int, tuple of 6 floats).
    :raises CdrError: when malformed.
    """
    r = Reader(data)
    t_ns = r.stamp_ns()
    r.string()
    return t_ns, r.f64(6)


def joint_trajectory(data):
    """
    Return (stamp ns, joint names, points) of a serialized trajectory_msgs/JointTrajectory.

    :param data: bytes.
    :returns: (int, list of str, list of (positions, velocities, accelerations) tuples).
    :raises CdrError: when malformed.
    """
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
