"""
rosbag2 bags without ROS: the crash-safe split writer and the one reader every report uses.

* :class:`SplitBagWriter` writes a rosbag2 bag (metadata.yaml + MCAP, Jazzy message
  definitions and QoS profiles) with ``rosbags`` as consecutive complete MCAP splits;
  ``metadata.yaml`` is rewritten (atomically) after each, so a writer killed with SIGKILL loses
  at most the split in progress.
* :func:`read_messages` reads any rosbag2 bag (this writer's, also one cut short, or
  ``ros2 bag record``'s, MCAP or SQLite3) and yields deserialised messages of the chosen
  topics; the reports turn them into arrays with the conversions of :mod:`quad_core.msgs`,
  which accept the deserialised messages as they accept rclpy's.
"""

import os
import shutil
from pathlib import Path

import yaml
from rosbags.highlevel import AnyReader
from rosbags.interfaces import (Connection, ConnectionExtRosbag2, MessageDefinition,
                                MessageDefinitionFormat)
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.metadata import dump_qos_v9, parse_qos
from rosbags.typesys import Stores, get_typestore

from quad_core.config import ConfigError


def qos_dict(profile):
    """
    Return a QoS profile as the dict rosbag2 metadata uses.

    :param profile: rclpy QoSProfile (only its attributes are read).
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
    """
    Return a rosbags Writer whose close() skips ruamel and returns the split's metadata.

    rosbags' own ``close`` dumps metadata.yaml twice with ruamel (pure Python), and its
    ``add_connection`` dumps each topic's QoS profiles with ruamel again, once per split; under
    load that was most of the recorder's time. A split needs only the metadata record inside
    its MCAP file, built here from the same fields (rosbags 0.11, uncompressed) and dumped with
    libyaml, and a topic's QoS text is dumped once for the whole bag. The bag's metadata.yaml
    is written by :class:`SplitBagWriter`.
    """
    class SplitWriter(Writer):
        def add_connection_fast(self, topic, type_name, msgdef, rihs01, qos, qos_yaml):
            """Add a connection as ``add_connection`` does, its QoS YAML dumped once."""
            conn = Connection(id=len(self.connections) + 1, topic=topic, msgtype=type_name,
                              msgdef=MessageDefinition(MessageDefinitionFormat.MSG, msgdef),
                              digest=rihs01, msgcount=0,
                              ext=ConnectionExtRosbag2(serialization_format='cdr',
                                                       offered_qos_profiles=list(qos)),
                              owner=self)
            if type_name not in self.added_types:
                self.storage.add_msgtype(conn)
                self.added_types.add(type_name)
            self.storage.add_connection(conn, qos_yaml)
            self.connections.append(conn)
            self.counts[conn.id] = 0
            return conn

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
    """
    A rosbag2 bag written as consecutive complete MCAP splits.

    :param path: bag directory (must not exist).
    :raises ConfigError: when it exists.
    """

    def __init__(self, path):
        if os.path.exists(path):
            raise ConfigError('output_dir %r exists already' % path)
        os.makedirs(path)
        self.path = path
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        self.topics = {}          # topic -> (type, parsed QoS, msgdef, rihs01, QoS YAML)
        self.meta = None
        self.index = 0
        self.writer = None
        self.writer_class = _split_writer_class()
        self.conns = {}
        self._open()

    def _open(self):
        self.split_dir = os.path.join(self.path, '.split_%d' % self.index)
        self.writer = self.writer_class(self.split_dir, version=9,
                                        storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        self.conns = {}
        for topic in self.topics:
            self._connect(topic)
        self.count = 0

    def _connect(self, topic):
        type_name, qos, msgdef, rihs01, qos_yaml = self.topics[topic]
        self.conns[topic] = self.writer.add_connection_fast(topic, type_name, msgdef, rihs01,
                                                            qos, qos_yaml)

    def add_topic(self, topic, type_name, qos_dicts):
        """
        Declare a topic before writing it.

        :param topic: topic name.
        :param type_name: ROS type, e.g. ``nav_msgs/msg/Odometry``.
        :param qos_dicts: offered QoS profiles as dicts (:func:`qos_dict`).
        """
        msgdef, _ = self.typestore.generate_msgdef(type_name, ros_version=2)
        qos = parse_qos(qos_dicts)
        qos_yaml = yaml.dump(dump_qos_v9(qos), Dumper=yaml.CSafeDumper,
                             default_flow_style=False).strip()
        self.topics[topic] = (type_name, qos, msgdef, self.typestore.hash_rihs01(type_name),
                              qos_yaml)
        self._connect(topic)

    def write(self, topic, t_ns, data):
        """
        Write one serialized message.

        :param topic: topic name.
        :param t_ns: time stamp in ns.
        :param data: CDR bytes.
        """
        self.writer.write(self.conns[topic], int(t_ns), data)
        self.count += 1

    def split(self, final=False):
        """
        Close the current split, fold it into the bag's metadata, start the next one.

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


def read_messages(bag_dir, topics):
    """
    Yield ``(topic, bag time ns, message)`` of the chosen topics, in bag order.

    :param bag_dir: bag directory (metadata.yaml inside).
    :param topics: topic names to read (others are skipped without deserialising).
    :returns: iterator.
    """
    topics = set(topics)
    with AnyReader([Path(bag_dir)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as rd:
        conns = [c for c in rd.connections if c.topic in topics]
        for conn, t_bag, raw in rd.messages(connections=conns):
            yield conn.topic, t_bag, rd.deserialize(raw, conn.msgtype)


def bag_topics(bag_dir):
    """
    Return topic -> message count of a bag, from its metadata.

    :param bag_dir: bag directory.
    :returns: dict.
    """
    with AnyReader([Path(bag_dir)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as rd:
        return {c.topic: c.msgcount for c in rd.connections}
