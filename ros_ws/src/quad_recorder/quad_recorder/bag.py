"""
rosbag2 bags without ROS: the crash-safe writer and the one reader every report uses.

* :class:`BagWriter` writes a rosbag2 bag as ``ros2 bag record`` does (metadata.yaml + one
  MCAP file, or splits by duration or size; Jazzy message definitions and QoS profiles) with
  ``rosbags``, in small MCAP chunks: metadata.yaml is rewritten (atomically) after each, so a
  writer killed with SIGKILL loses at most the chunk in progress, and :func:`repair_bag` makes
  the cut file whole again.
* :func:`read_messages` reads any rosbag2 bag (this writer's, also one cut short, or
  ``ros2 bag record``'s, MCAP or SQLite3) and yields deserialised messages of the chosen
  topics; the reports turn them into arrays with the conversions of :mod:`quad_core.msgs`,
  which accept the deserialised messages as they accept rclpy's.
"""

import copy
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


def _writer_info(writer):
    """
    Return the rosbag2 metadata of what one MCAP file holds so far.

    :param writer: the file's writer (:func:`_writer_class`).
    :returns: dict (rosbag2's ``rosbag2_bagfile_information``).
    """
    count = sum(writer.counts.values())
    start = writer.min_timestamp if count else 0
    duration = max(0, writer.max_timestamp - writer.min_timestamp) if count else 0
    name = writer.storage.path.name
    return {
        'version': writer.version, 'storage_identifier': 'mcap',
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
             'message_count': writer.counts[c.id]}
            for c in writer.connections if isinstance(c.ext, ConnectionExtRosbag2)],
        'compression_format': '', 'compression_mode': '',
        'files': [{'path': name, 'starting_time': {'nanoseconds_since_epoch': start},
                   'duration': {'nanoseconds': duration}, 'message_count': count}],
        'custom_data': None, 'ros_distro': 'jazzy'}


def _writer_class():
    """
    Return a rosbags Writer whose metadata skips ruamel and that reports a file's metadata.

    rosbags' own ``close`` dumps metadata.yaml twice with ruamel (pure Python), and its
    ``add_connection`` dumps each topic's QoS profiles with ruamel again; under load that was
    most of the recorder's time. Here a file's metadata record (inside the MCAP file) and the
    bag's metadata.yaml are built from the same fields (rosbags 0.11, uncompressed) and dumped
    with libyaml, and a topic's QoS text is dumped once for the whole bag. The bag's
    metadata.yaml is written by :class:`BagWriter`.
    """
    class FileWriter(Writer):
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

        def info(self):
            """Return the rosbag2 metadata of what this file holds so far."""
            return _writer_info(self)

        def flush(self):
            """End the pending MCAP chunk and hand the file's bytes to the system."""
            storage = self.storage
            if storage.chunk.msgs:
                storage.close_chunk()
            storage.bio.flush()

        def close(self):
            info = self.info()
            storage, self.storage = self.storage, None
            storage.close(self.version, yaml.dump(info, Dumper=yaml.CSafeDumper).strip())
            return info
    return FileWriter


def merge_metadata(infos):
    """
    Return the metadata of a bag made of files (rosbag2's ``rosbag2_bagfile_information``).

    :param infos: the files' metadata dicts, in order (one file's as the writer reports it).
    :returns: dict.
    """
    m = copy.deepcopy(infos[0])
    counts = {t['topic_metadata']['name']: t for t in m['topics_with_message_count']}
    for info in infos[1:]:
        t0 = [i['starting_time']['nanoseconds_since_epoch'] for i in (m, info)
              if i['message_count']]
        t1 = [i['starting_time']['nanoseconds_since_epoch'] + i['duration']['nanoseconds']
              for i in (m, info) if i['message_count']]
        m['starting_time']['nanoseconds_since_epoch'] = min(t0) if t0 else 0
        m['duration']['nanoseconds'] = max(t1) - min(t0) if t0 else 0
        m['message_count'] += info['message_count']
        m['relative_file_paths'] += info['relative_file_paths']
        m['files'] += copy.deepcopy(info['files'])
        for t in info['topics_with_message_count']:
            name = t['topic_metadata']['name']
            if name in counts:
                counts[name]['message_count'] += t['message_count']
            else:
                counts[name] = copy.deepcopy(t)
                m['topics_with_message_count'].append(counts[name])
    return m


def write_metadata(bag_dir, info):
    """
    Write a bag's ``metadata.yaml`` atomically (a reader never sees half a file).

    :param bag_dir: bag directory.
    :param info: ``rosbag2_bagfile_information`` dict.
    """
    tmp = os.path.join(bag_dir, 'metadata.yaml.tmp')
    with open(tmp, 'w') as f:
        yaml.dump({'rosbag2_bagfile_information': info}, f, Dumper=yaml.CSafeDumper)
    os.replace(tmp, os.path.join(bag_dir, 'metadata.yaml'))


class BagWriter:
    """
    A rosbag2 bag written as ``ros2 bag record`` writes one, and safe against SIGKILL.

    One MCAP file (``<bag>_0.mcap``, rosbag2's name), or a new file whenever the current one
    holds more than ``max_duration_s`` of bag time or ``max_size_mb`` (as rosbag2's
    ``--max-bag-duration`` / ``--max-bag-size``; 0: no limit). :meth:`flush` ends the pending
    MCAP chunk and rewrites metadata.yaml (atomically) for what is on disk, so a writer
    killed with SIGKILL loses at most what came after the last flush; the cut file (no MCAP
    summary) is made whole by :func:`repair_bag`, which the readers here run.

    :param path: bag directory (must not exist).
    :param max_duration_s: bag seconds per file (0: no limit).
    :param max_size_mb: megabytes per file (0: no limit).
    :raises ConfigError: when it exists.
    """

    def __init__(self, path, max_duration_s=0.0, max_size_mb=0.0):
        if os.path.exists(path):
            raise ConfigError('output_dir %r exists already' % path)
        os.makedirs(path)
        self.path = path
        self.max_duration_ns = int(round(max_duration_s * 1e9))
        self.max_size_b = int(max_size_mb * 1e6)
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        self.topics = {}          # topic -> (type, parsed QoS, msgdef, rihs01, QoS YAML)
        self.closed = []          # metadata of the files closed so far
        self.index = 0
        self.writer = None
        self.writer_class = _writer_class()
        self.conns = {}
        self.count = 0
        self._flushed = None
        self._open()

    def _open(self):
        # rosbags makes a directory and <dir>/<dir>.mcap; the file is moved into the bag
        # while open (the open descriptor follows it) and written there from the start
        tmp = os.path.join(self.path, '.open_%d' % self.index)
        self.writer = self.writer_class(tmp, version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        storage = self.writer.storage
        final = Path(self.path) / ('%s_%d.mcap' % (os.path.basename(
            os.path.normpath(self.path)), self.index))
        os.replace(storage.path, final)
        os.rmdir(tmp)
        storage.path = final
        self.conns = {}
        for topic in self.topics:
            self._connect(topic)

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

    @property
    def files(self):
        """Return the number of MCAP files begun."""
        return self.index + 1

    def flush(self):
        """End the pending chunk, rewrite metadata.yaml; start the next file past a limit."""
        w = self.writer
        if self._flushed != self.count:
            w.flush()
            self._flushed = self.count
            info = w.info()         # (fresh: one file's needs no merged copy)
            write_metadata(self.path, merge_metadata(self.closed + [info]) if self.closed
                           else info)
        held = (w.max_timestamp - w.min_timestamp) if sum(w.counts.values()) else 0
        if (self.max_duration_ns and held >= self.max_duration_ns) or (
                self.max_size_b and w.storage.bio.tell() >= self.max_size_b):
            self.closed.append(w.close())
            self.index += 1
            self._open()

    def close(self):
        """Close the last file (with its MCAP summary) and write the final metadata.yaml."""
        if self.writer is not None:
            self.closed.append(self.writer.close())
            self.writer = None
            write_metadata(self.path, merge_metadata(self.closed))


MCAP_MAGIC = b'\x89MCAP0\r\n'


def _whole(path):
    """Return True when an MCAP file ends with its footer and magic (it was closed)."""
    with open(path, 'rb') as f:
        f.seek(0, os.SEEK_END)
        if f.tell() < 2 * len(MCAP_MAGIC):
            return False
        f.seek(-len(MCAP_MAGIC), os.SEEK_END)
        return f.read() == MCAP_MAGIC


def _rewrite_cut(path, wf, typestore):
    """
    Rewrite a cut MCAP file whole, with its records up to the last complete chunk.

    :param path: the file.
    :param wf: the writer class (:func:`_writer_class`).
    :param typestore: rosbags type store (for the message definitions' hashes).
    :returns: the rewritten file's rosbag2 metadata.
    """
    from mcap.stream_reader import StreamReader
    from mcap.records import Channel, Message, Schema

    bag_dir = os.path.dirname(path)
    schemas, channels, msgs = {}, {}, []
    with open(path, 'rb') as f:
        try:
            for rec in StreamReader(f, skip_magic=False).records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                elif isinstance(rec, Message):
                    msgs.append(rec)
        except Exception:       # noqa: B902 -- the cut: whatever the reader trips on
            pass
    tmp = os.path.join(bag_dir, '.repair')
    w = wf(tmp, version=9, storage_plugin=StoragePlugin.MCAP)
    w.open()
    conns = {}
    for cid, ch in sorted(channels.items()):
        sch = schemas[ch.schema_id]
        qos_yaml = ch.metadata.get('offered_qos_profiles', '')
        conns[cid] = w.add_connection_fast(
            ch.topic, sch.name, sch.data.decode(), typestore.hash_rihs01(sch.name),
            parse_qos(yaml.safe_load(qos_yaml) or []), qos_yaml)
    for m in msgs:
        w.write(conns[m.channel_id], m.log_time, m.data)
    w.storage.path = Path(path)
    info = w.close()
    os.replace(os.path.join(tmp, '.repair.mcap'), path)
    shutil.rmtree(tmp)
    return info


def repair_bag(bag_dir):
    """
    Make the bag's cut MCAP files whole (as ``ros2 bag reindex`` does for rosbag2's).

    A file of a writer killed with SIGKILL has its complete chunks but no summary and footer.
    Its schemas, channels and messages up to the last complete chunk are read back
    (``mcap``'s stream reader), written to a whole file that replaces it, and metadata.yaml is
    rewritten with what the bag then holds.

    :param bag_dir: bag directory.
    :returns: list of the repaired files' names (empty when every file was whole).
    """
    meta_path = os.path.join(bag_dir, 'metadata.yaml')
    if os.path.exists(meta_path + '.tmp'):
        # a rewrite of metadata.yaml cut by the kill (written aside, then renamed over it):
        # the metadata.yaml beside it is the previous whole one
        os.remove(meta_path + '.tmp')
    if not os.path.exists(meta_path):
        return []
    with open(meta_path) as f:
        meta = yaml.load(f, Loader=yaml.CSafeLoader)['rosbag2_bagfile_information']
    names = meta['relative_file_paths']
    if meta.get('storage_identifier') != 'mcap' or all(
            _whole(os.path.join(bag_dir, n)) for n in names):
        return []
    typestore = get_typestore(Stores.ROS2_JAZZY)
    repaired, infos = [], []
    wf = _writer_class()
    for name in names:
        path = os.path.join(bag_dir, name)
        if _whole(path):
            infos.append(_file_info(path))
            continue
        info = _rewrite_cut(path, wf, typestore)
        infos.append(info)
        repaired.append(name)
    write_metadata(bag_dir, merge_metadata(infos))
    return repaired


def _file_info(path):
    """Return the rosbag2 metadata a whole MCAP file of this writer holds about itself."""
    from mcap.reader import make_reader
    with open(path, 'rb') as f:
        for rec in make_reader(f).iter_metadata():
            if rec.name == 'rosbag2':
                return yaml.load(rec.metadata['serialized_metadata'], Loader=yaml.CSafeLoader)
    raise ConfigError('%s: no rosbag2 metadata record in the MCAP file' % path)


def read_messages(bag_dir, topics):
    """
    Yield ``(topic, bag time ns, message)`` of the chosen topics, in bag order.

    :param bag_dir: bag directory (metadata.yaml inside).
    :param topics: topic names to read (others are skipped without deserialising).
    :returns: iterator.
    """
    topics = set(topics)
    repair_bag(bag_dir)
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
    repair_bag(bag_dir)
    with AnyReader([Path(bag_dir)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as rd:
        return {c.topic: c.msgcount for c in rd.connections}
