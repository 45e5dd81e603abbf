"""Recorder node: writes a rosbag2 bag (MCAP storage) from serialized messages.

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
import os
import shutil
import struct

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from quad_core.node_utils import ConfigError, declare, run_node


def message_class(type_name):
    """Return the Python class of ``pkg/msg/Name``.

    :param type_name: ROS type string.
    :returns: class.
    """
    pkg, _, name = type_name.split('/')
    return getattr(importlib.import_module(pkg + '.msg'), name)


def qos_dict(profile):
    """Return a rclpy QoSProfile as the dict rosbag2 metadata uses.

    :param profile: rclpy QoSProfile.
    :returns: dict.
    """
    def t(d):
        ns = d.nanoseconds
        return {'sec': ns // 1_000_000_000, 'nsec': ns % 1_000_000_000}
    return {'history': int(profile.history), 'depth': int(profile.depth),
            'reliability': int(profile.reliability), 'durability': int(profile.durability),
            'deadline': t(profile.deadline), 'lifespan': t(profile.lifespan),
            'liveliness': int(profile.liveliness),
            'liveliness_lease_duration': t(profile.liveliness_lease_duration),
            'avoid_ros_namespace_conventions': bool(profile.avoid_ros_namespace_conventions)}


def _split_writer_class():
    """Return a rosbags Writer whose close() skips ruamel and returns the split's metadata.

    rosbags' own ``close`` dumps metadata.yaml twice with ruamel (pure Python), which made up
    most of the recorder's time under load; a split needs only the metadata record inside its
    MCAP file, built here from the same fields (rosbags 0.11, uncompressed) and dumped with
    libyaml. The bag's metadata.yaml is written by :class:`SplitBagWriter`.
    """
    import yaml
    from rosbags.interfaces import ConnectionExtRosbag2
    from rosbags.rosbag2 import Writer
    from rosbags.rosbag2.metadata import dump_qos_v9

    class SplitWriter(Writer):
        def close(self):
            storage, self.storage = self.storage, None
            start = self.min_timestamp if self.counts and sum(self.counts.values()) else 0
            duration = max(0, self.max_timestamp - self.min_timestamp) if start else 0
            count = sum(self.counts.values())
            name = storage.path.name
            info = {
                'version': self.version, 'storage_identifier': 'mcap',
                'relative_file_paths': [name],
                'duration': {'nanoseconds': duration},
                'starting_time': {'nanoseconds_since_epoch': start},
                'message_count': count,
                'topics_with_message_count': [
                    {'topic_metadata': {
                        'name': c.topic, 'type': c.msgtype,
                        'serialization_format': c.ext.serialization_format,
                        'offered_qos_profiles': dump_qos_v9(c.ext.offered_qos_profiles),
                        'type_description_hash': c.digest},
                     'message_count': self.counts[c.id]}
                    for c in self.connections if isinstance(c.ext, ConnectionExtRosbag2)],
                'compression_format': '', 'compression_mode': '',
                'files': [{'path': name, 'starting_time': {'nanoseconds_since_epoch': start},
                           'duration': {'nanoseconds': duration}, 'message_count': count}],
                'custom_data': None, 'ros_distro': 'jazzy'}
            storage.close(self.version, yaml.dump(info, Dumper=yaml.CSafeDumper).strip())
            return info
    return SplitWriter


class SplitBagWriter:
    """A rosbag2 bag written as consecutive complete MCAP splits.

    :param path: bag directory (must not exist).
    """

    def __init__(self, path):
        from rosbags.typesys import Stores, get_typestore
        if os.path.exists(path):
            raise ConfigError('output_dir %r exists already' % path)
        os.makedirs(path)
        self.path = path
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        self.topics = {}          # topic -> (type, parsed QoS, msgdef, rihs01)
        self.meta = None
        self.index = 0
        self.writer = None
        self.writer_class = _split_writer_class()
        self.conns = {}
        self._open()

    def _open(self):
        from rosbags.rosbag2 import StoragePlugin
        self.split_dir = os.path.join(self.path, '.split_%d' % self.index)
        self.writer = self.writer_class(self.split_dir, version=9,
                                        storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        self.conns = {}
        for topic in self.topics:
            self._connect(topic)
        self.count = 0

    def _connect(self, topic):
        type_name, qos, msgdef, rihs01 = self.topics[topic]
        self.conns[topic] = self.writer.add_connection(
            topic, type_name, msgdef=msgdef, rihs01=rihs01, offered_qos_profiles=qos)

    def add_topic(self, topic, type_name, qos_dicts):
        """Declare a topic before writing it.

        :param topic: topic name.
        :param type_name: ROS type, e.g. ``nav_msgs/msg/Odometry``.
        :param qos_dicts: offered QoS profiles as dicts (:func:`qos_dict`).
        """
        from rosbags.rosbag2.metadata import parse_qos
        msgdef, _ = self.typestore.generate_msgdef(type_name, ros_version=2)
        self.topics[topic] = (type_name, parse_qos(qos_dicts), msgdef,
                              self.typestore.hash_rihs01(type_name))
        self._connect(topic)

    def write(self, topic, t_ns, data):
        """Write one serialized message.

        :param topic: topic name.
        :param t_ns: time stamp in ns.
        :param data: CDR bytes.
        """
        self.writer.write(self.conns[topic], int(t_ns), data)
        self.count += 1

    def split(self, final=False):
        """Close the current split, fold it into the bag's metadata, start the next one.

        :param final: do not start another split.
        """
        info = self.writer.close()
        name = 'bag_%d.mcap' % self.index
        src = os.path.join(self.split_dir, info['relative_file_paths'][0])
        if info['message_count'] > 0 or self.meta is None:
            os.replace(src, os.path.join(self.path, name))
            info['relative_file_paths'] = [name]
            info['files'][0]['path'] = name
            self._merge(info)
        shutil.rmtree(self.split_dir)
        self.index += 1
        if not final:
            self._open()

    def _merge(self, info):
        import yaml
        if self.meta is None:
            self.meta = info
        else:
            m = self.meta
            start = min(m['starting_time']['nanoseconds_since_epoch'],
                        info['starting_time']['nanoseconds_since_epoch'])
            end = max(m['starting_time']['nanoseconds_since_epoch'] +
                      m['duration']['nanoseconds'],
                      info['starting_time']['nanoseconds_since_epoch'] +
                      info['duration']['nanoseconds'])
            m['starting_time']['nanoseconds_since_epoch'] = start
            m['duration']['nanoseconds'] = end - start
            m['message_count'] += info['message_count']
            m['relative_file_paths'] += info['relative_file_paths']
            m['files'] += info['files']
            counts = {t['topic_metadata']['name']: t for t in m['topics_with_message_count']}
            for t in info['topics_with_message_count']:
                name = t['topic_metadata']['name']
                if name in counts:
                    counts[name]['message_count'] += t['message_count']
                else:
                    m['topics_with_message_count'].append(t)
        tmp = os.path.join(self.path, 'metadata.yaml.tmp')
        with open(tmp, 'w') as f:
            yaml.dump({'rosbag2_bagfile_information': self.meta}, f, Dumper=yaml.CSafeDumper)
        os.replace(tmp, os.path.join(self.path, 'metadata.yaml'))


class RecorderNode(Node):
    """The recorder; see the module docstring."""

    def __init__(self):
        super().__init__('recorder')
        self.wanted = [t for t in declare(self, 'topics', [''], 'topics to record') if t]
        out = declare(self, 'output_dir', 'bag', 'bag directory to create')
        split_s = declare(self, 'split_s', 0.5, 'wall seconds per bag split', lo=0.05)
        self.ack_topics = [t for t in declare(self, 'ack_topics', [''],
                                              'topics whose stamps /recorder/ack reports') if t]
        self.latest = {t: -1 for t in self.ack_topics}
        self.acked = -1
        from rosgraph_msgs.msg import Clock as ClockMsg

        from quad_core.qos import STATE_QOS
        self.ack_pub = self.create_publisher(ClockMsg, '/recorder/ack', STATE_QOS)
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
        import time
        t0 = time.monotonic()
        n = self.bag.count
        self.bag.split()
        self.get_logger().debug('split %d: %d messages, %.3f s'
                                % (self.bag.index - 1, n, time.monotonic() - t0))

    def discover(self):
        """Subscribe to wanted topics once they have a publisher; announce when all matched.

        ``/recorder/ready`` (std_msgs/Empty, latched) is published once every wanted topic is
        subscribed and matched, so a clock can wait for it before the first tick.
        """
        if self.ready is None and len(self.subs) == len(self.wanted) and all(
                s.get_publisher_count() > 0 for s in self.subs.values()):
            from std_msgs.msg import Empty

            from quad_core.qos import LATCHED_QOS
            self.ready = self.create_publisher(Empty, '/recorder/ready', LATCHED_QOS)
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
