"""
``/tf`` for the bag, made from what the graph publishes (pure: no rclpy).

Every recorded ``nav_msgs/Odometry`` gives one ``tf2_msgs/TFMessage`` with the transform from
its ``header.frame_id`` (``world``) to its ``child_frame_id`` (``quadN/base_link``) at its
stamp; every ``/leader/state`` sample one from ``world`` to ``leader`` (its position and yaw).
Serialized with rosbags' Jazzy typestore, so MCAP viewers show moving frames on replay.
"""

import math

from quad_core import names

TF_TYPE = 'tf2_msgs/msg/TFMessage'
#: the leader's frame
LEADER_FRAME = 'leader'


class TfMaker:
    """
    Turn serialized odometry and leader samples into serialized TF messages.

    :param typestore: a rosbags typestore (Jazzy).
    :param world: the fixed frame of the leader's transform.
    """

    def __init__(self, typestore, world=names.WORLD_FRAME):
        self.ts = typestore
        self.world = world
        t = typestore.types
        self._tf, self._ts = t[TF_TYPE], t['geometry_msgs/msg/TransformStamped']
        self._tr, self._v3 = t['geometry_msgs/msg/Transform'], t['geometry_msgs/msg/Vector3']
        self._q = t['geometry_msgs/msg/Quaternion']

    def _message(self, header, child, p, q):
        tr = self._ts(header=header, child_frame_id=child, transform=self._tr(
            translation=self._v3(x=p[0], y=p[1], z=p[2]),
            rotation=self._q(x=q[0], y=q[1], z=q[2], w=q[3])))
        return self.ts.serialize_cdr(self._tf(transforms=[tr]), TF_TYPE)

    def odometry(self, data):
        """
        Return the TF message of a serialized Odometry.

        :param data: CDR bytes.
        :returns: CDR bytes.
        """
        m = self.ts.deserialize_cdr(bytes(data), 'nav_msgs/msg/Odometry')
        pp, po = m.pose.pose.position, m.pose.pose.orientation
        return self._message(m.header, m.child_frame_id, (pp.x, pp.y, pp.z),
                             (po.x, po.y, po.z, po.w))

    def leader(self, data):
        """
        Return the TF message of a serialized leader sample, or None if it has no position.

        :param data: CDR bytes of a trajectory_msgs/JointTrajectory (x, y, z, yaw).
        :returns: CDR bytes or None.
        """
        m = self.ts.deserialize_cdr(bytes(data), 'trajectory_msgs/msg/JointTrajectory')
        if not m.points or len(m.points[0].positions) != 4:
            return None
        x, y, z, yaw = (float(v) for v in m.points[0].positions)
        if not all(math.isfinite(v) for v in (x, y, z, yaw)):
            return None
        header = type(m.header)(stamp=m.header.stamp, frame_id=self.world)
        return self._message(header, LEADER_FRAME, (x, y, z),
                             (0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)))
