"""Reading the nodes' fields from serialized bytes equals reading the message (quad_core.cdr)."""

import numpy as np
import pytest
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from trajectory_msgs.msg import JointTrajectory

from quad_core import cdr
from quad_core.msgs import (fill_odometry, fill_reference, fill_wrench, odometry_to_state,
                            reference_from_msg, wrench_to_command)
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
