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
machine is. A topic that lags the newest of them by more than ``ack_lag_s`` of sim time (its
node hung or died) is left out of the acknowledgement until it catches up, with a warning
(:mod:`quad_recorder.ack` says why).

Snapshots for cheap observers: each topic in ``snapshot_topics`` (header-stamped) is
republished, serialized as received, on :func:`quad_core.names.snapshot_topic` (``/recorder/
snapshot/quad1/odom``) whenever its stamp is a multiple of ``snapshot_period_s`` of sim time. A
progress monitor subscribes to those instead of every 100 Hz topic: the recorder already holds
the bytes, so a line per second costs a few messages per second.

Files and crash safety: one MCAP file per bag, as ``ros2 bag record`` writes it, or a new file
past ``max_bag_duration_s`` of bag time or ``max_bag_size_mb`` (0: no limit). Every
``flush_period_s`` of wall time (0.5) the pending MCAP chunk is written and ``metadata.yaml``
rewritten (atomically), so a recorder killed with SIGKILL loses at most the last half second;
the readers make the cut file whole (:func:`quad_recorder.bag.repair_bag`). SIGINT closes the
file with its MCAP summary, after taking the messages still on their way (``DRAIN_S``).
"""

import importlib
import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Empty

from quad_core import names
from quad_core.diagnostics import Diagnostics
from quad_core.health import WARN
from quad_core.config import ConfigError, Param
from quad_core.liveness import Liveness
from quad_core.msgs import header_stamp_ns
from quad_core.node_utils import declare_table, held_publisher, make_executor, run_node
from quad_core.receivers import START_PARAMS
from quad_core.qos import LATCHED_QOS, STATE_QOS, STATUS_QOS

from .ack import acknowledged
from .bag import BagWriter, qos_dict
from .tf import TF_TYPE, TfMaker

RECORDER_PARAMS = (
    Param('topics', [''], 'topics to record'),
    Param('output_dir', 'bag', 'bag directory to create'),
    Param('flush_period_s', 0.5, 'wall seconds between MCAP chunks written to disk (what a '
          'SIGKILL can lose)', lo=0.05),
    Param('max_bag_duration_s', 0.0, 'bag seconds per MCAP file, then a new file (0: one '
          'file)', lo=0.0),
    Param('max_bag_size_mb', 0.0, 'megabytes per MCAP file, then a new file (0: one file)',
          lo=0.0),
    Param('ack_topics', [''], 'topics whose stamps /recorder/ack reports'),
    Param('ack_lag_s', 0.3, 'sim seconds an ack topic may lag the newest of them before it is '
          'left out of /recorder/ack until it catches up (a hung node; 0: never left out)',
          lo=0.0),
    Param('snapshot_topics', [''], 'header-stamped topics republished under '
          '/recorder/snapshot at each multiple of snapshot_period_s'),
    Param('snapshot_period_s', 1.0, 'sim seconds between snapshots', lo=0.001),
    Param('tf_from_odometry', False, 'also write /tf into the bag: world -> child_frame_id of '
          'every recorded Odometry, world -> leader from /leader/state'),
) + START_PARAMS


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
        out = p['output_dir']
        self.ack_topics = [t for t in p['ack_topics'] if t]
        self.latest = {t: -1 for t in self.ack_topics}
        self.acked = -1
        self.ack_lag_ns = int(round(p['ack_lag_s'] * 1e9))
        self.left_out = []
        self.ack_pub = held_publisher(self, ClockMsg, names.RECORDER_ACK, STATE_QOS, p)
        self.live = Liveness(self, on_change=self.discover)
        self.ack_msg = ClockMsg()
        if not self.wanted:
            raise ConfigError('parameter topics must list at least one topic')
        snap = [t for t in p['snapshot_topics'] if t]
        unknown = [t for t in snap if t not in self.wanted]
        if unknown:
            raise ConfigError('parameter snapshot_topics: %s not in topics' % unknown)
        self.snapshot_ns = int(round(p['snapshot_period_s'] * 1e9))
        self.snapshot_pubs = {}
        self.snapshot_topics = snap
        self.bag = BagWriter(out, p['max_bag_duration_s'], p['max_bag_size_mb'])
        self.tf = None
        self.tf_written = 0
        if p['tf_from_odometry']:
            self.tf = TfMaker()
            self.bag.add_topic(names.TF, TF_TYPE, [qos_dict(STATUS_QOS)])
        self.subs = {}
        self.received = {}
        self.ready = None
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.1, self.discover, clock=steady)
        self.create_timer(p['flush_period_s'], self._flush, clock=steady)
        self.not_acked = []
        self.diagnostics = Diagnostics(self, self._health, poll_s=0.1)
        self.get_logger().info('recording %d topics to %s' % (len(self.wanted), out))

    def _health(self):
        counters = {'messages_received': sum(self.received.values()),
                    'topics_subscribed': len(self.subs), 'topics_wanted': len(self.wanted),
                    'files_written': self.bag.files, 'tf_written': self.tf_written}
        cond = []
        missing = [t for t in self.wanted if t not in self.subs]
        if missing:
            cond.append((WARN, 'no publisher yet on %s' % missing))
        if self.not_acked:
            cond.append((WARN, 'publisher gone: %s' % self.not_acked))
        if self.left_out:
            cond.append((WARN, 'left out of the acknowledgement (lagging): %s' % self.left_out))
        return counters, cond

    def _flush(self):
        t0 = time.monotonic()
        self.bag.flush()
        self.get_logger().debug('flush: %d messages, %.3f s'
                                % (self.bag.count, time.monotonic() - t0))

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
        for topic in self.ack_topics:
            sub = self.subs.get(topic)
            if sub is not None and topic in self.latest and self.live.publishers(topic) == 0 \
                    and self.latest[topic] >= 0:
                del self.latest[topic]      # its publisher is gone: the ack no longer waits
                self.not_acked.append(topic)
                self.get_logger().warn('%s has no publisher any more: not acknowledged' % topic)
                self._ack()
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
            if topic in self.snapshot_topics:
                self.snapshot_pubs[topic] = self.create_publisher(
                    message_class(type_name), names.snapshot_topic(topic), STATUS_QOS)
            self.subs[topic] = self.create_subscription(
                message_class(type_name), topic, self._writer(topic), qos, raw=True)

    def _ack(self):
        if not self.latest:
            return
        oldest, left_out = acknowledged(self.latest, self.ack_lag_ns)
        if left_out != self.left_out:
            if left_out:
                self.get_logger().warn('acknowledging without %s (more than %.3f s behind)'
                                       % (left_out, self.ack_lag_ns * 1e-9))
            else:
                self.get_logger().info('every ack topic acknowledged again')
            self.left_out = left_out
        if oldest > self.acked:
            self.acked = oldest
            self.ack_msg.clock.sec = oldest // 1_000_000_000
            self.ack_msg.clock.nanosec = oldest % 1_000_000_000
            self.ack_pub.publish(self.ack_msg)

    def _writer(self, topic):
        ack = topic in self.ack_topics
        snap = topic in self.snapshot_topics
        received = self.received
        received[topic] = 0
        write = self.bag.write
        now = self.get_clock().now

        make_tf = None
        if self.tf is not None and topic == names.LEADER_STATE:
            make_tf = self.tf.leader
        elif self.tf is not None and self.bag.topics[topic][0] == 'nav_msgs/msg/Odometry':
            make_tf = self.tf.odometry

        def cb(data):
            received[topic] += 1
            t_bag = now().nanoseconds
            write(topic, t_bag, data)
            if make_tf is not None:
                tf = make_tf(data)
                if tf is not None:
                    write(names.TF, t_bag, tf)
                    self.tf_written += 1
            if ack or snap:
                t = header_stamp_ns(data)
                if snap and t % self.snapshot_ns == 0:
                    self.snapshot_pubs[topic].publish(data)
                if ack and topic in self.latest and t > self.latest[topic]:
                    self.latest[topic] = t
                    self._ack()
        return cb

    def destroy_node(self):
        """Close the bag, then destroy."""
        self.bag.close()
        self.get_logger().info('bag closed: %d MCAP file(s); messages received per topic: %s'
                               % (self.bag.files, self.received))
        return super().destroy_node()


#: after SIGINT, the recorder takes what is still on its way while the graph stops (wall s at
#: most; it stops as soon as 0.05 s pass without a message)
DRAIN_S = 0.4


def spin_then_drain(node, stopped):
    """
    Spin until a signal, then take the messages still on their way for up to :data:`DRAIN_S`.

    The harness stops every node at once after a Ctrl-C: the messages they sent last are in
    flight when the recorder's signal arrives.

    :param node: the recorder node.
    :param stopped: callable, true once a signal arrived.
    """
    executor = make_executor()
    executor.add_node(node)
    while not stopped():
        executor.spin_once(timeout_sec=0.1)
    end = time.monotonic() + DRAIN_S
    seen = -1
    while time.monotonic() < end and sum(node.received.values()) != seen:
        seen = sum(node.received.values())
        quiet = time.monotonic() + 0.05
        while time.monotonic() < quiet:
            executor.spin_once(timeout_sec=0.01)


def main(args=None):
    """Entry point of ``ros2 run quad_recorder recorder``."""
    return run_node(RecorderNode, args, spin=spin_then_drain)


if __name__ == '__main__':
    raise SystemExit(main())
