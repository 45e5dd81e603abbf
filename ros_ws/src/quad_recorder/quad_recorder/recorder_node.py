"""
Recorder node: writes a rosbag2 bag (MCAP storage) from serialized messages.

``ros2 run quad_recorder recorder --ros-args -p topics:=[/quad1/odom] -p output_dir:=bag``


Subscribes each topic in ``topics`` with ``raw=True`` (no deserialisation), its type and QoS
taken from the publishers found in the graph (a transient-local publisher gets a
transient-local subscription, so latched messages are recorded too). Messages are stamped
with the node's clock (sim time with ``use_sim_time``). Written with ``rosbags``, with the
Jazzy message definitions and the offered QoS profiles.

Lock-step: the latest header stamp of each topic in ``ack_topics`` is read from the serialized
message (a std_msgs/Header opens the message: its stamp sits right after the 4-byte CDR
encapsulation), and ``/recorder/ack`` (rosgraph_msgs/Clock) carries the oldest of them; a clock
that waits for it cannot run ahead of the recorder, so the bag is complete however loaded the
machine is.

Crash safety: the bag is written in splits of ``split_s`` wall seconds (0.5); each split is a
complete MCAP file and ``metadata.yaml`` is rewritten (atomically) after each, so a recorder
killed with SIGKILL loses at most the split in progress. SIGINT closes the last split.
"""

import importlib
import struct
import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Empty

from quad_core import names
from quad_core.config import ConfigError, Param
from quad_core.node_utils import declare_table, run_node
from quad_core.qos import LATCHED_QOS, STATE_QOS

from .bag import SplitBagWriter, qos_dict

RECORDER_PARAMS = (
    Param('topics', [''], 'topics to record'),
    Param('output_dir', 'bag', 'bag directory to create'),
    Param('split_s', 0.5, 'wall seconds per bag split', lo=0.05),
    Param('ack_topics', [''], 'topics whose stamps /recorder/ack reports'),
)


def message_class(type_name):
    """
    Return the Python class of ``pkg/msg/Name``.

    :param type_name: ROS type string.
    :returns: class.
    """
    pkg, _, name = type_name.split('/')
    return getattr(importlib.import_module(pkg + '.msg'), name)


class RecorderNode(Node):
    """The recorder; see the module docstring."""

    def __init__(self):
        super().__init__('recorder')
        p = declare_table(self, RECORDER_PARAMS)
        self.wanted = [t for t in p['topics'] if t]
        out, split_s = p['output_dir'], p['split_s']
        self.ack_topics = [t for t in p['ack_topics'] if t]
        self.latest = {t: -1 for t in self.ack_topics}
        self.acked = -1
        self.ack_pub = self.create_publisher(ClockMsg, names.RECORDER_ACK, STATE_QOS)
        self.ack_msg = ClockMsg()
        if not self.wanted:
            raise ConfigError('parameter topics must list at least one topic')
        self.bag = SplitBagWriter(out)
        self.subs = {}
        self.received = {}
        self.ready = None
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.1, self.discover, clock=steady)
        self.create_timer(split_s, self._split, clock=steady)
        self.get_logger().info('recording %d topics to %s' % (len(self.wanted), out))

    def _split(self):
        t0 = time.monotonic()
        n = self.bag.count
        self.bag.split()
        self.get_logger().debug('split %d: %d messages, %.3f s'
                                % (self.bag.index - 1, n, time.monotonic() - t0))

    def discover(self):
        """
        Subscribe to wanted topics once they have a publisher; announce when all matched.

        ``/recorder/ready`` (std_msgs/Empty, latched) is published once every wanted topic is
        subscribed and matched, so a clock can wait for it before the first tick.
        """
        if self.ready is None and len(self.subs) == len(self.wanted) and all(
                s.get_publisher_count() > 0 for s in self.subs.values()):
            self.ready = self.create_publisher(Empty, names.RECORDER_READY, LATCHED_QOS)
            self.ready.publish(Empty())
        for topic in self.wanted:
            if topic in self.subs:
                continue
            infos = self.get_publishers_info_by_topic(topic)
            if not infos:
                continue
            type_name = infos[0].topic_type
            offered = infos[0].qos_profile
            # remote endpoints report no history policy: keep the last 100, and match the
            # publisher's reliability and durability (transient local gets latched samples)
            rel = offered.reliability
            if rel not in (ReliabilityPolicy.RELIABLE, ReliabilityPolicy.BEST_EFFORT):
                rel = ReliabilityPolicy.RELIABLE
            dur = offered.durability
            if dur not in (DurabilityPolicy.VOLATILE, DurabilityPolicy.TRANSIENT_LOCAL):
                dur = DurabilityPolicy.VOLATILE
            qos = QoSProfile(depth=100, history=HistoryPolicy.KEEP_LAST, reliability=rel,
                             durability=dur)
            self.bag.add_topic(topic, type_name, [qos_dict(i.qos_profile) for i in infos])
            self.subs[topic] = self.create_subscription(
                message_class(type_name), topic, self._writer(topic), qos, raw=True)

    def _writer(self, topic):
        ack = topic in self.latest

        def cb(data):
            self.received[topic] = self.received.get(topic, 0) + 1
            self.bag.write(topic, self.get_clock().now().nanoseconds, data)
            if ack:
                sec, nsec = struct.unpack_from('<iI', data, 4)
                self.latest[topic] = max(self.latest[topic], sec * 1_000_000_000 + nsec)
                oldest = min(self.latest.values())
                if oldest > self.acked:
                    self.acked = oldest
                    self.ack_msg.clock.sec = oldest // 1_000_000_000
                    self.ack_msg.clock.nanosec = oldest % 1_000_000_000
                    self.ack_pub.publish(self.ack_msg)
        return cb

    def destroy_node(self):
        """Close the last split, then destroy."""
        self.bag.split(final=True)
        self.get_logger().info('bag closed: %d splits; messages received per topic: %s'
                               % (self.bag.index, self.received))
        return super().destroy_node()


def main(args=None):
    """Entry point of ``ros2 run quad_bringup recorder``."""
    return run_node(RecorderNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
