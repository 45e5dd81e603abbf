"""Reading the nodes' fields from serialized bytes equals reading the message (quad_core.cdr)."""

import numpy as np
import pytest
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from quad_core import cdr
from quad_core.msgs import (fill_odometry, fill_reference, fill_wrench, odometry_to_state,
                            odometry_to_values, reference_from_msg, wrench_to_command)
from quad_core.state import QuadState
from quad_core.trajectories import RefSample
from quad_core.rotations import euler_to_rot, rot_to_quat

FRAMES = ('w', 'world', 'map_frame_x', 'a' * 13)      # every alignment of what follows


def _state(rng):
    q = rot_to_quat(euler_to_rot(*rng.uniform(-3, 3, 3)))
    return QuadState(rng.normal(size=3), rng.normal(size=3), q, rng.normal(size=3))


def _same(a, b):
    return all(np.array_equal(np.asarray(x), np.asarray(y)) for x, y in zip(a, b))


def test_odometry_from_bytes_equals_from_the_message():
    rng = np.random.default_rng(3)
    for k in range(200):
        msg = fill_odometry(Odometry(), int(rng.integers(0, 10 ** 12)), _state(rng),
                            FRAMES[k % 4], FRAMES[(k // 4) % 4] + 'base_link')
        t1, s1 = odometry_to_state(msg)
        t2, s2 = odometry_to_state(serialize_message(msg))
        assert t1 == t2
        assert _same((s1.p, s1.v, s1.q, s1.w), (s2.p, s2.v, s2.q, s2.w))


def test_odometry_values_are_the_states_to_the_bit():
    """The floats path (the LQR node's) gives the state's values, and rejects what it rejects."""
    rng = np.random.default_rng(5)
    for k in range(2000):
        s = _state(rng)
        if k % 7 == 3:
            s.q = s.q * (1.0 + rng.uniform(-2e-3, 2e-3))     # near the unit-norm check's edge
        if k % 11 == 5:
            s.v[k % 3] = (np.nan, np.inf, -np.inf)[k % 3]
        msg = serialize_message(fill_odometry(Odometry(), int(rng.integers(0, 10 ** 12)), s,
                                              FRAMES[k % 4], 'base_link'))
        a, b = odometry_to_state(msg), odometry_to_values(msg)
        if a is None:
            assert b is None
            continue
        assert b[0] == a[0] and all(isinstance(e, float) for e in b[1])
        assert b[1] == np.concatenate([a[1].p, a[1].v, a[1].q, a[1].w]).tolist()
    assert odometry_to_values(b'\x00\x01\x00\x00' + bytes(20)) is None


def test_wrench_from_bytes_equals_from_the_message():
    rng = np.random.default_rng(4)
    for k in range(100):
        msg = fill_wrench(WrenchStamped(), int(rng.integers(0, 10 ** 12)), rng.normal(),
                          rng.normal(size=3), FRAMES[k % 4])
        a, b = wrench_to_command(msg), wrench_to_command(serialize_message(msg))
        assert a[0] == b[0] and a[1] == b[1] and np.array_equal(a[2], b[2])


@pytest.mark.parametrize('information', ['extended', 'thesis'])
def test_reference_from_bytes_equals_from_the_message(information):
    rng = np.random.default_rng(5)
    for k in range(100):
        v = rng.normal(size=(5, 3))
        ref = RefSample(*v, *rng.normal(size=3))
        msg = fill_reference(JointTrajectory(), int(rng.integers(0, 10 ** 12)), ref,
                             FRAMES[k % 4], information)
        t1, r1 = reference_from_msg(msg)
        t2, r2 = reference_from_msg(serialize_message(msg))
        fields = ('p', 'v', 'a', 'j', 's', 'psi', 'psi_d1', 'psi_d2')
        assert t1 == t2 and _same([getattr(r1, f) for f in fields],
                                  [getattr(r2, f) for f in fields])


def test_malformed_bytes_are_rejected_not_raised():
    msg = fill_odometry(Odometry(), 5, QuadState(), 'world', 'quad1/base_link')
    data = serialize_message(msg)
    assert odometry_to_state(data[:-300]) is None and odometry_to_state(b'\x07\x07') is None
    ref = fill_reference(JointTrajectory(), 5, RefSample(*np.zeros((5, 3)), 0.0, 0.0, 0.0),
                         'world')
    raw = serialize_message(ref)
    assert reference_from_msg(raw[:40]) is None
    with pytest.raises(cdr.CdrError):
        cdr.wrench(serialize_message(fill_wrench(WrenchStamped(), 1, 1.0, np.zeros(3),
                                                 'w'))[:30])
    bad = JointTrajectory()
    bad.joint_names = ['a', 'b', 'c', 'd']
    assert reference_from_msg(serialize_message(bad)) is None      # not a reference


def test_non_finite_values_are_rejected_from_bytes_too():
    s = QuadState(p=np.array([np.nan, 0.0, 0.0]))
    assert odometry_to_state(serialize_message(fill_odometry(Odometry(), 1, s, 'w', 'b'))) is None
    assert cdr.header_stamp_ns(serialize_message(fill_odometry(Odometry(), 7_000_000_123, s,
                                                               'w', 'b'))) == 7_000_000_123


def test_written_bytes_are_the_filled_message():
    """The nodes' bytes (msgs.*_bytes) deserialise to the message the fill_* functions make."""
    from geometry_msgs.msg import Vector3Stamped
    from rclpy.serialization import deserialize_message
    from quad_core.msgs import (ns_to_stamp, odometry_bytes, reference_bytes,
                                vector3_stamped_bytes, wrench_bytes)
    rng = np.random.default_rng(6)
    for k in range(32):
        t, s = int(rng.integers(0, 10 ** 12)), _state(rng)
        frame, child = FRAMES[k % 4], FRAMES[(k // 4) % 4] + 'base_link'
        assert deserialize_message(odometry_bytes(t, s, frame, child), Odometry) == \
            fill_odometry(Odometry(), t, s, frame, child)
        thrust, torque = rng.normal(), rng.normal(size=3)
        assert deserialize_message(wrench_bytes(t, thrust, torque, frame), WrenchStamped) == \
            fill_wrench(WrenchStamped(), t, thrust, torque, frame)
        vec = Vector3Stamped()
        ns_to_stamp(t, vec.header.stamp)
        vec.header.frame_id = frame
        vec.vector.x, vec.vector.y, vec.vector.z = torque.tolist()
        assert deserialize_message(vector3_stamped_bytes(t, torque, frame),
                                   Vector3Stamped) == vec
        ref = RefSample(*rng.normal(size=(5, 3)), *rng.normal(size=3))
        for information in ('extended', 'thesis'):
            assert deserialize_message(reference_bytes(t, ref, frame, information),
                                       JointTrajectory) == \
                fill_reference(JointTrajectory(), t, ref, frame, information)


def test_a_known_shape_is_read_in_one_step_to_the_same_values():
    """The one-step read equals the field-by-field read, for ours and rclpy's bytes."""
    from quad_core.msgs import REFERENCE_EXPECT, odometry_bytes, reference_bytes
    rng = np.random.default_rng(7)
    for k in range(32):
        t, s = int(rng.integers(0, 10 ** 12)), _state(rng)
        frame, child = FRAMES[k % 4], FRAMES[(k // 4) % 4] + 'base_link'
        ours = odometry_bytes(t, s, frame, child)
        theirs = serialize_message(fill_odometry(Odometry(), t, s, frame, child))
        for data in (ours, theirs):
            fast = cdr._odometry_fast(data)
            assert fast is not None and fast == cdr.odometry(data)
        ref = RefSample(*rng.normal(size=(5, 3)), *rng.normal(size=3))
        for information in ('extended', 'thesis'):
            ours = reference_bytes(t, ref, frame, information)
            theirs = serialize_message(fill_reference(JointTrajectory(), t, ref, frame,
                                                      information))
            for data in (ours, theirs):
                fast = cdr._joint_trajectory_fast(data, *REFERENCE_EXPECT)
                assert fast is not None and fast == cdr.joint_trajectory(data)


def test_another_shape_is_read_field_by_field():
    """Bytes that differ from a known shape in a constant are not read by it."""
    from quad_core.msgs import REFERENCE_EXPECT, reference_bytes
    ref = RefSample(*np.ones((5, 3)), 1.0, 2.0, 3.0)
    data = bytearray(reference_bytes(5, ref, 'world'))
    assert cdr._joint_trajectory_fast(bytes(data), *REFERENCE_EXPECT) is not None
    data[data.index(b'yaw')] = ord('r')                     # another joint: 'raw'
    assert cdr._joint_trajectory_fast(bytes(data), *REFERENCE_EXPECT) is None
    t_ns, joints, points = cdr.joint_trajectory(bytes(data), REFERENCE_EXPECT)
    assert joints == ['x', 'y', 'z', 'raw'] and points[0][0] == (1.0, 1.0, 1.0, 1.0)
    assert reference_from_msg(bytes(data)) is None
    bad = JointTrajectory()
    bad.joint_names = ['x', 'y', 'z', 'yaw']
    bad.points = [JointTrajectoryPoint(positions=[1.0, 2.0, 3.0])]    # 3 positions
    raw = serialize_message(bad)
    assert cdr._joint_trajectory_fast(raw, *REFERENCE_EXPECT) is None
    assert reference_from_msg(raw) is None and reference_from_msg(bad) is None


def test_a_wrench_is_read_in_one_step_to_the_same_values():
    """The one-step read of a WrenchStamped equals the field-by-field read."""
    from quad_core.msgs import wrench_bytes
    rng = np.random.default_rng(8)
    for k in range(16):
        t, thrust, torque = int(rng.integers(0, 10 ** 12)), rng.normal(), rng.normal(size=3)
        for data in (wrench_bytes(t, thrust, torque, FRAMES[k % 4]),
                     serialize_message(fill_wrench(WrenchStamped(), t, thrust, torque,
                                                   FRAMES[k % 4]))):
            fast = cdr._one_string_fast(data, 'wrench-read', 6)
            assert fast is not None and fast == cdr.wrench(data)
            r = cdr.Reader(data)
            assert fast == (r.stamp_ns(), (r.string(), r.f64(6))[1])
