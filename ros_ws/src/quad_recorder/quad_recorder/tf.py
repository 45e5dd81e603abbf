"""
``/tf`` for the bag, made from what the graph publishes (pure: no rclpy).

Every recorded ``nav_msgs/Odometry`` gives one ``tf2_msgs/TFMessage`` with the transform from
its ``header.frame_id`` (``world``) to its ``child_frame_id`` (``quadN/base_link``) at its
stamp; every ``/leader/state`` sample one from ``world`` to ``leader`` (its position and yaw).
Read and written with :mod:`quad_core.cdr` (the bytes rosbags' Jazzy typestore reads as that
message, tested), so MCAP viewers show moving frames on replay.
"""

import math

from quad_core import cdr, names
from quad_core.msgs import REFERENCE_EXPECT

TF_TYPE = 'tf2_msgs/msg/TFMessage'
#: the leader's frame
LEADER_FRAME = 'leader'


class TfMaker:
    """
    Turn serialized odometry and leader samples into serialized TF messages.

    :param world: the fixed frame of the leader's transform.
    """

    def __init__(self, world=names.WORLD_FRAME):
        self.world = world

    def odometry(self, data):
        """
        Return the TF message of a serialized Odometry, or None if it does not parse.

        :param data: CDR bytes.
        :returns: CDR bytes or None.
        """
        try:
            t_ns, frame, child, pose = cdr.odometry_pose(data)
        except cdr.CdrError:
            return None
        return cdr.tf_message_shape(frame, child).pack(t_ns, pose)

    def leader(self, data):
        """
        Return the TF message of a serialized leader sample, or None if it has no position.

        :param data: CDR bytes of a trajectory_msgs/JointTrajectory (x, y, z, yaw).
        :returns: CDR bytes or None.
        """
        try:
            t_ns, _joints, points = cdr.joint_trajectory(data, REFERENCE_EXPECT)
        except cdr.CdrError:
            return None
        if not points or len(points[0][0]) != 4:
            return None
        x, y, z, yaw = points[0][0]
        if not all(math.isfinite(v) for v in (x, y, z, yaw)):
            return None
        return cdr.tf_message_shape(self.world, LEADER_FRAME).pack(
            t_ns, (x, y, z, 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)))
