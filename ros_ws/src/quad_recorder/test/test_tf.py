"""The bag's messages: /tf from odometry and leader samples, references as rosbags reads them."""

import math

import numpy as np
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from rosbags.typesys import Stores, get_typestore

from quad_core.msgs import fill_odometry, odometry_bytes, reference_bytes, reference_from_msg
from quad_core.state import QuadState
from quad_core.trajectories import RefSample
from quad_recorder.tf import LEADER_FRAME, TF_TYPE, TfMaker


def _transform(ts, data):
    m = ts.deserialize_cdr(data, TF_TYPE)
    assert len(m.transforms) == 1
    tr = m.transforms[0]
    t, r = tr.transform.translation, tr.transform.rotation
    return ((tr.header.stamp.sec, tr.header.stamp.nanosec), tr.header.frame_id,
            tr.child_frame_id, (t.x, t.y, t.z, r.x, r.y, r.z, r.w))


def test_odometry_gives_its_transform():
    """Each odometry (ours and rclpy's bytes) gives world -> body at its stamp and pose."""
    ts = get_typestore(Stores.ROS2_JAZZY)
    rng = np.random.default_rng(1)
    q = rng.normal(size=4)
    s = QuadState(rng.normal(size=3), rng.normal(size=3), q / np.linalg.norm(q),
                  rng.normal(size=3))
    for data in (odometry_bytes(7_250_000_001, s, 'world', 'quad2/base_link'),
                 serialize_message(fill_odometry(Odometry(), 7_250_000_001, s, 'world',
                                                 'quad2/base_link'))):
        odom = ts.deserialize_cdr(data, 'nav_msgs/msg/Odometry')
        p, o = odom.pose.pose.position, odom.pose.pose.orientation
        assert _transform(ts, TfMaker().odometry(data)) == (
            (7, 250_000_001), 'world', 'quad2/base_link', (p.x, p.y, p.z, o.x, o.y, o.z, o.w))
    assert TfMaker().odometry(b'\x00\x01\x00\x00\x05') is None


def test_a_leader_sample_gives_the_leaders_transform():
    """The leader's position and yaw, as a rotation about z; a sample without one: none."""
    ts = get_typestore(Stores.ROS2_JAZZY)
    ref = RefSample(np.array([1.0, -2.0, 3.0]), *np.zeros((4, 3)), 0.7, 0.0, 0.0)
    for information in ('extended', 'thesis'):
        got = _transform(ts, TfMaker().leader(reference_bytes(1_500_000_000, ref, 'world',
                                                              information)))
        assert got == ((1, 500_000_000), 'world', LEADER_FRAME,
                       (1.0, -2.0, 3.0, 0.0, 0.0, math.sin(0.35), math.cos(0.35)))
    bad = RefSample(np.array([math.nan, 0.0, 0.0]), *np.zeros((4, 3)), 0.0, 0.0, 0.0)
    assert TfMaker().leader(reference_bytes(1, bad, 'world')) is None
    assert TfMaker().leader(b'\x00\x01\x00\x00') is None


def test_a_reference_read_from_a_bag_converts_too():
    """A reference as rosbags reads it from a bag (numpy sequences) converts alike."""
    ts = get_typestore(Stores.ROS2_JAZZY)
    ref = RefSample(*np.arange(15.0).reshape(5, 3), 0.5, 0.25, 0.125)
    for information in ('extended', 'thesis'):
        data = reference_bytes(9, ref, 'world', information)
        m = ts.deserialize_cdr(data, 'trajectory_msgs/msg/JointTrajectory')
        a, b = reference_from_msg(m), reference_from_msg(data)
        assert a[0] == b[0] == 9
        for f in ('p', 'v', 'a', 'j', 's', 'psi', 'psi_d1', 'psi_d2'):
            assert np.array_equal(getattr(a[1], f), getattr(b[1], f))
