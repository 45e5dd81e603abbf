"""
The bag writer and readers.

One MCAP file as ``ros2 bag record`` writes it, splits by duration or size, chunks on disk
after every flush, a cut file made whole, and independent MCAP readers.
"""

import os
import shutil

import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.typesys import Stores, get_typestore

from quad_recorder.bag import BagWriter, bag_topics, qos_dict, read_messages, repair_bag

QOS = {'history': 1, 'depth': 10, 'reliability': 1, 'durability': 2,
       'deadline': {'sec': 0, 'nsec': 0}, 'lifespan': {'sec': 0, 'nsec': 0},
       'liveliness': 1, 'liveliness_lease_duration': {'sec': 0, 'nsec': 0},
       'avoid_ros_namespace_conventions': False}


def _string(ts, text):
    msg = ts.types['std_msgs/msg/String'](data=text)
    return ts.serialize_cdr(msg, 'std_msgs/msg/String')


def _write(path, n, flush_every=10, close=True, **limits):
    ts = get_typestore(Stores.ROS2_JAZZY)
    w = BagWriter(str(path), **limits)
    w.add_topic('/a', 'std_msgs/msg/String', [QOS])
    w.add_topic('/b', 'std_msgs/msg/String', [QOS])
    for k in range(n):
        w.write('/a' if k % 2 == 0 else '/b', 10_000_000 * (k + 1), _string(ts, 'm%d' % k))
        if (k + 1) % flush_every == 0:
            w.flush()
    if close:
        w.close()
    return w


def _meta(path):
    with open(os.path.join(path, 'metadata.yaml')) as f:
        return yaml.safe_load(f)['rosbag2_bagfile_information']


def test_one_mcap_file_with_rosbag2_metadata_read_by_rosbags_and_mcap(tmp_path):
    bag = tmp_path / 'run_bag'
    _write(bag, 200)
    assert sorted(os.listdir(bag)) == ['metadata.yaml', 'run_bag_0.mcap']
    m = _meta(bag)
    assert m['relative_file_paths'] == ['run_bag_0.mcap'] and m['message_count'] == 200
    assert m['storage_identifier'] == 'mcap' and m['version'] == 9
    assert m['starting_time']['nanoseconds_since_epoch'] == 10_000_000
    assert m['duration']['nanoseconds'] == 199 * 10_000_000
    assert {t['topic_metadata']['name']: t['message_count']
            for t in m['topics_with_message_count']} == {'/a': 100, '/b': 100}
    assert bag_topics(str(bag)) == {'/a': 100, '/b': 100}
    got = [(t, msg.data) for t, _, msg in read_messages(str(bag), ['/a', '/b'])]
    assert got == [('/a' if k % 2 == 0 else '/b', 'm%d' % k) for k in range(200)]
    # the mcap + mcap-ros2-support readers, independent of rosbags
    with open(bag / 'run_bag_0.mcap', 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == 'ros2'
        decoded = [(ch.topic, msg.data, m.log_time)
                   for _, ch, m, msg in reader.iter_decoded_messages()]
        stats = reader.get_summary().statistics
    assert decoded == [('/a' if k % 2 == 0 else '/b', 'm%d' % k, 10_000_000 * (k + 1))
                       for k in range(200)]
    assert stats.message_count == 200 and stats.chunk_count == 20


def test_splits_by_duration_and_size_as_ros2_bag_record(tmp_path):
    _write(tmp_path / 'd', 200, max_duration_s=0.5)     # 0.01 s apart, flushed every 0.1 s
    m = _meta(tmp_path / 'd')
    assert m['relative_file_paths'] == ['d_%d.mcap' % k for k in range(4)]
    assert [f['message_count'] for f in m['files']] == [60, 60, 60, 20]
    assert m['message_count'] == 200
    assert bag_topics(str(tmp_path / 'd')) == {'/a': 100, '/b': 100}
    assert [msg.data for _, _, msg in read_messages(str(tmp_path / 'd'), ['/a', '/b'])] == [
        'm%d' % k for k in range(200)]
    _write(tmp_path / 's', 2000, max_size_mb=0.02)
    files = _meta(tmp_path / 's')['relative_file_paths']
    assert len(files) > 2
    assert all(os.path.getsize(tmp_path / 's' / f) < 30_000 for f in files[:-1])
    assert sum(1 for _ in read_messages(str(tmp_path / 's'), ['/a', '/b'])) == 2000


def _killed(tmp_path, n, **kw):
    """Return a copy of a bag as a SIGKILL leaves it: its files now, the writer never closed."""
    live = tmp_path / 'live'
    w = _write(live, n, close=False, **kw)
    shutil.copytree(live, tmp_path / 'cut')
    w.close()
    return str(tmp_path / 'cut')


def test_a_writer_killed_loses_at_most_the_chunk_after_the_last_flush(tmp_path):
    cut = _killed(tmp_path, 255, flush_every=50)
    assert _meta(cut)['message_count'] == 250
    assert repair_bag(cut) == ['live_0.mcap']
    assert repair_bag(cut) == []                   # whole now
    assert [msg.data for _, _, msg in read_messages(cut, ['/a', '/b'])] == [
        'm%d' % k for k in range(250)]
    assert _meta(cut)['message_count'] == 250 and bag_topics(cut) == {'/a': 125, '/b': 125}
    with open(os.path.join(cut, 'live_0.mcap'), 'rb') as f:
        assert make_reader(f).get_summary().statistics.message_count == 250


def test_a_cut_split_bag_keeps_its_whole_files(tmp_path):
    cut = _killed(tmp_path, 195, max_duration_s=0.5)
    assert repair_bag(cut) == ['live_3.mcap']
    m = _meta(cut)
    assert [f['message_count'] for f in m['files']] == [60, 60, 60, 10]
    assert sum(1 for _ in read_messages(cut, ['/a'])) == 95


def test_qos_dict_is_the_rosbag2_metadata_form():
    from rclpy.qos import QoSProfile
    d = qos_dict(QoSProfile(depth=7))
    assert d['depth'] == 7 and set(d) == set(QOS)


def test_an_existing_bag_folder_is_refused(tmp_path):
    from quad_core.config import ConfigError
    with pytest.raises(ConfigError, match='exists already'):
        BagWriter(str(tmp_path))
