# Copyright 2026 swarm_clf developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Tests of the bag writer, the bag layout, and reading good, cut and bad bags."""

from __future__ import annotations

from collections import defaultdict
import dataclasses
import json
import math
from pathlib import Path
import subprocess
import sys

from mcap.reader import make_reader
from mcap.records import Chunk
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory
import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from swarm_analysis.bag_errors import BagError
from swarm_analysis.bag_metadata import (BAG_FORMAT, CUSTOM_DATA_KEY, FORMAT_KEY,
                                         RUN_INFO_TOPIC, RUN_INFO_TYPE)
from swarm_analysis.bag_reader import iter_bag_topics, iter_raw_messages
from swarm_analysis.bag_writer import BagWriter, DEFAULT_CHUNK_PERIOD_NS
from swarm_analysis.run_data import read_run
from swarm_analysis.synthetic import shared_typestore as typestore, T_NS, write_run
from swarm_ros import topics
import yaml


def _by_topic(messages):
    out = defaultdict(list)
    for topic, t_ns, data in messages:
        out[topic].append((t_ns, bytes(data)))
    return dict(out)


def _mcap(path: Path) -> Path:
    return path / f'{path.name}.mcap'


def _messages_on_disk(path: Path) -> int:
    """Return how many messages an .mcap file still being written holds on disk."""
    count = 0
    with path.open('rb') as f:
        try:
            for record in StreamReader(f).records:
                count += type(record).__name__ == 'Message'
        except Exception:  # noqa: BLE001 (the file is still open: no footer yet)
            pass
    return count


def _same_message(ours, theirs) -> bool:
    """Return True if a rosbags message and an mcap_ros2 one hold the same values."""
    if dataclasses.is_dataclass(ours):
        return all(_same_message(getattr(ours, f.name), getattr(theirs, f.name))
                   for f in dataclasses.fields(ours) if not f.name.startswith('__'))
    if isinstance(ours, np.ndarray):
        return np.array_equal(ours, np.asarray(theirs), equal_nan=ours.dtype.kind == 'f')
    if isinstance(ours, float) and math.isnan(ours):
        return math.isnan(theirs)
    return ours == theirs


def _mode_bytes():
    ts = typestore()
    return ts.serialize_cdr(ts.types[topics.MODE_TYPE](data=True), topics.MODE_TYPE)


# -- type store ---------------------------------------------------------------------


def test_typestore_hashes_match_the_installed_interfaces():
    ament = pytest.importorskip('ament_index_python.packages')
    share = Path(ament.get_package_share_directory('swarm_interfaces'))
    store = typestore()
    for name in ('SwarmMetrics', 'SwitchingString'):
        doc = json.loads((share / 'msg' / f'{name}.json').read_text())
        installed = doc['type_hashes'][0]
        assert installed['type_name'] == f'swarm_interfaces/msg/{name}'
        assert store.hash_rihs01(f'swarm_interfaces/msg/{name}') == installed['hash_string']


def test_rclpy_serialized_messages_decode_with_the_typestore():
    serialization = pytest.importorskip('rclpy.serialization')
    from swarm_interfaces.msg import SwarmMetrics, SwitchingString
    msg = SwitchingString(modes=[True, False, True], g=[1.5, -2.0, float('nan')],
                          stale=[2], compute_time=0.25)
    msg.header.stamp.sec = 3
    msg.header.stamp.nanosec = 7
    out = typestore().deserialize_cdr(serialization.serialize_message(msg),
                                      topics.SWITCHING_STRING_TYPE)
    assert out.modes.tolist() == [True, False, True]
    assert out.g[:2].tolist() == [1.5, -2.0] and math.isnan(out.g[2])
    assert out.stale.tolist() == [2] and out.compute_time == 0.25
    assert (out.header.stamp.sec, out.header.stamp.nanosec) == (3, 7)
    met = SwarmMetrics(num_robots=6, strategy='sa', kappa=0.5, delta=197.4, collisions=3)
    out = typestore().deserialize_cdr(serialization.serialize_message(met),
                                      topics.METRICS_TYPE)
    assert (out.num_robots, out.strategy, out.kappa, out.delta, out.collisions) == \
        (6, 'sa', 0.5, 197.4, 3)


# -- writing and the bag layout ----------------------------------------------------------


def test_round_trip_of_every_topic(tmp_path):
    run = write_run(tmp_path / 'run', n=3, steps=10, use_core=False, stale_robot=2)
    read, warnings = iter_raw_messages(run.path)
    assert warnings == ()
    assert read[0].topic == RUN_INFO_TOPIC
    got = _by_topic((m.topic, m.t_ns, m.data) for m in read[1:])
    assert got == _by_topic(run.messages)
    types = dict(iter_bag_topics(read))
    assert types[topics.qualify(topics.pose_topic(0))] == topics.POSE_TYPE
    assert types[topics.qualify(topics.METRICS_TOPIC)] == topics.METRICS_TYPE

    data = read_run(run.path)
    assert data.warnings == ()
    assert data.source == 'rosbag2' and data.complete
    assert data.num_robots == 3 and data.robot_prefix == 'robot'
    assert data.run_info['strategy'] == 'clf_ca'
    assert data.run_info['simulator']['seed'] == 0
    np.testing.assert_array_equal(data.pose_stamps_ns, run.stamps_ns)
    np.testing.assert_array_equal(data.poses, run.poses)  # bit for bit
    np.testing.assert_allclose(data.t, run.stamps_ns * 1e-9)
    sw = data.switching
    np.testing.assert_array_equal(sw.stamps_ns, run.stamps_ns)
    np.testing.assert_array_equal(sw.modes, run.modes)
    np.testing.assert_array_equal(sw.g, run.g)  # NaN where stale
    np.testing.assert_array_equal(sw.stale, run.stale)
    assert sw.stale.any()
    np.testing.assert_array_equal(sw.compute_time, run.compute_time)
    met = data.metrics
    np.testing.assert_array_equal(met.stamps_ns, run.stamps_ns)
    for name, values in run.metrics.items():
        np.testing.assert_array_equal(getattr(met, name), values, err_msg=name)
    assert met.strategy == ('clf_ca',) * 10
    assert data.mode_counts == {0: 10, 1: 10, 2: 10}
    assert data.topic_counts[topics.CLOCK_TOPIC] == 10
    assert data.topic_counts[RUN_INFO_TOPIC] == 1


def test_run_info_in_metadata_and_as_first_message(tmp_path):
    info = {'strategy': 'sa', 'num_robots': 3, 'seed': 42, 'params': {'r': 0.055},
            'target': None}
    run = write_run(tmp_path / 'run', n=3, steps=3, use_core=False, run_info=info)
    meta = yaml.safe_load((run.path / 'metadata.yaml').read_text())
    custom = meta['rosbag2_bagfile_information']['custom_data']
    assert json.loads(custom[CUSTOM_DATA_KEY]) == info
    assert custom[FORMAT_KEY] == BAG_FORMAT
    read, _ = iter_raw_messages(run.path)
    first = read[0]
    assert first.topic == RUN_INFO_TOPIC
    assert first.t_ns == run.messages[0][1]  # the time of the first recorded message
    ts = typestore()
    assert json.loads(ts.deserialize_cdr(first.data, RUN_INFO_TYPE).data) == info


@pytest.mark.parametrize('later,warned', [
    ({'strategy': 'clf_ca', 'seed': 3}, None),  # learnt after the first message: fine
    ({'num_robots': 4}, 'disagree on num_robots'),  # contradicts the message
])
def test_run_info_learnt_later_is_kept_and_only_a_conflict_is_warned(tmp_path, later,
                                                                     warned):
    run = write_run(tmp_path / 'run', n=3, steps=3, use_core=False,
                    run_info={'num_robots': 3}, close=False)
    run.writer.update_run_info(later)
    run.writer.close()
    data = read_run(run.path)
    assert {k: data.run_info[k] for k in ('num_robots', *later)} == {'num_robots': 3, **later}
    problems = [w for w in data.warnings if 'disagree' in w]
    assert (problems == []) if warned is None else (warned in problems[0])


def test_start_time_and_a_bag_with_only_its_run_info(tmp_path):
    with BagWriter(tmp_path / 'a', run_info={'x': 1}, typestore=typestore(),
                   start_time_ns=5) as bag:
        assert bag.messages_flushed == 1
    read, _ = iter_raw_messages(tmp_path / 'a')
    assert [(m.topic, m.t_ns) for m in read] == [(RUN_INFO_TOPIC, 5)]
    with pytest.raises(BagError, match=r'a: the bag holds no messages besides its run'):
        read_run(tmp_path / 'a')


def test_writer_refuses_bad_use(tmp_path):
    ts = typestore()
    with pytest.raises(BagError, match='JSON'):
        BagWriter(tmp_path / 'a', run_info={'x': float('nan')}, typestore=ts)
    with pytest.raises(BagError, match='must be a dict'):
        BagWriter(tmp_path / 'a', run_info=[1, 2], typestore=ts)
    with pytest.raises(BagError, match='chunk_bytes'):
        BagWriter(tmp_path / 'a', run_info={}, typestore=ts, chunk_bytes=0)
    with pytest.raises(BagError, match='chunk_period_ns'):
        BagWriter(tmp_path / 'a', run_info={}, typestore=ts, chunk_period_ns=-1)
    assert not (tmp_path / 'a').exists()
    bag = BagWriter(tmp_path / 'a', run_info={}, typestore=ts)
    with pytest.raises(BagError, match='exists already'):
        BagWriter(tmp_path / 'a', run_info={}, typestore=ts)
    with pytest.raises(BagError, match='was not added'):
        bag.write('/nope', 0, b'\x00\x01\x00\x00')
    with pytest.raises(BagError, match='unknown'):
        bag.add_topic('/x', 'nope_msgs/msg/Nope')
    bag.add_topic('/m', topics.MODE_TYPE)
    bag.add_topic('/m', topics.MODE_TYPE)  # same again: fine
    with pytest.raises(BagError, match='cannot add it again'):
        bag.add_topic('/m', topics.POSE_TYPE)
    with pytest.raises(BagError, match='t_ns'):
        bag.write('/m', -1, b'')
    with pytest.raises(BagError, match='bytes'):
        bag.write('/m', 0, 'text')
    raw = ts.serialize_cdr(ts.types[topics.MODE_TYPE](data=True), topics.MODE_TYPE)
    bag.write('/m', 10, memoryview(raw))
    bag.close()
    bag.close()  # idempotent
    assert bag.closed and bag.messages_written == 2 and bag.messages_flushed == 2
    with pytest.raises(BagError, match='closed'):
        bag.write('/m', 11, raw)
    assert bag.topics == {RUN_INFO_TOPIC: RUN_INFO_TYPE, '/m': topics.MODE_TYPE}


def test_small_chunks_reach_the_disk_while_writing(tmp_path):
    run = write_run(tmp_path / 'run', n=3, steps=40, use_core=False, chunk_bytes=2048,
                    close=False)
    writer = run.writer
    assert 0 < writer.messages_flushed <= writer.messages_written
    chunks = messages = 0
    with _mcap(run.path).open('rb') as f:
        try:
            for record in StreamReader(f, emit_chunks=True).records:
                chunks += isinstance(record, Chunk)
        except Exception:  # noqa: BLE001 (the file is still open: no footer yet)
            pass
    with _mcap(run.path).open('rb') as f:
        try:
            for record in StreamReader(f).records:
                messages += type(record).__name__ == 'Message'
        except Exception:  # noqa: BLE001
            pass
    assert chunks >= 5
    assert messages == writer.messages_flushed
    writer.close()
    assert read_run(run.path).complete


def test_chunk_period_closes_chunks_by_log_time(tmp_path):
    ts = typestore()
    raw = ts.serialize_cdr(ts.types[topics.MODE_TYPE](data=True), topics.MODE_TYPE)
    with BagWriter(tmp_path / 'a', run_info={}, typestore=ts,
                   chunk_period_ns=10 * T_NS) as bag:
        bag.add_topic('/m', topics.MODE_TYPE)
        for k in range(25):
            bag.write('/m', k * T_NS, raw)
            if k == 11:
                # run_info chunk, then one chunk closed once it spanned 10 periods
                assert bag.messages_flushed == 1 + 11
    with _mcap(tmp_path / 'a').open('rb') as f:
        chunks = sum(isinstance(r, Chunk) for r in StreamReader(f, emit_chunks=True).records)
    assert chunks == 4  # run_info, [0..10], [11..21], [22..24]


def test_chunk_period_flushes_to_disk_before_close(tmp_path):
    raw = _mode_bytes()
    bag = BagWriter(tmp_path / 'a', run_info={}, typestore=typestore(), chunk_bytes=1 << 30,
                    chunk_period_ns=10**9)
    bag.add_topic('/m', topics.MODE_TYPE)
    for k in range(5):
        bag.write('/m', k * 10**8, raw)  # 0 .. 0.4 s: less than a period
    assert bag.messages_written == 6 and bag.messages_flushed == 1  # run_info only
    assert _messages_on_disk(_mcap(bag.path)) == 1
    bag.write('/m', 10**9, raw)  # the chunk now spans 1 s
    assert bag.messages_flushed == bag.messages_written == 7
    assert _messages_on_disk(_mcap(bag.path)) == 7
    bag.write('/m', 11 * 10**8, raw)
    assert bag.messages_flushed == 7
    assert not (bag.path / 'metadata.yaml').exists()
    bag.close()
    assert bag.messages_flushed == 8
    read, warnings = iter_raw_messages(tmp_path / 'a')
    assert warnings == ()
    assert [m.t_ns for m in read] == [0, 0, 10**8, 2 * 10**8, 3 * 10**8, 4 * 10**8, 10**9,
                                      11 * 10**8]


def test_rosbags_and_the_mcap_library_read_the_same_bag(tmp_path):
    run = write_run(tmp_path / 'run', n=3, steps=6, use_core=False, stale_robot=1,
                    chunk_bytes=2048)
    ts = typestore()
    with AnyReader([run.path]) as reader:
        ours = sorted((conn.topic, conn.msgtype, t_ns, bytes(raw))
                      for conn, t_ns, raw in reader.messages())
        digests = {conn.topic: conn.digest for conn in reader.connections}
        assert reader.duration == run.stamps_ns[-1] + 1
    assert len(ours) == len(run.messages) + 1
    with _mcap(run.path).open('rb') as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        assert summary is not None and summary.statistics.message_count == len(ours)
        assert len(summary.chunk_indexes) >= 3
        assert {c.compression for c in summary.chunk_indexes} == {''}
        theirs = []
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            assert schema.encoding == 'ros2msg' and channel.message_encoding == 'cdr'
            theirs.append((channel.topic, schema.name, message.log_time, bytes(message.data)))
            assert _same_message(ts.deserialize_cdr(message.data, schema.name), decoded), \
                channel.topic
    assert sorted(theirs) == ours
    assert {name for name, *_ in theirs} == set(digests)
    for channel in summary.channels.values():
        msgtype = summary.schemas[channel.schema_id].name
        assert channel.metadata['topic_type_hash'] == ts.hash_rihs01(msgtype)
        assert digests[channel.topic] == ts.hash_rihs01(msgtype)
        assert channel.metadata['offered_qos_profiles'] == '[]'


def test_metadata_yaml_is_rosbag2_version_9(tmp_path):
    raw = _mode_bytes()
    info = {'strategy': 'sa', 'num_robots': 1}
    with BagWriter(tmp_path / 'bag', run_info=info, typestore=typestore()) as bag:
        bag.add_topic('/a', topics.MODE_TYPE)
        bag.add_topic('/b', topics.MODE_TYPE)
        bag.write('/a', 7 * 10**9, raw)  # run_info gets this log time
        bag.write('/b', 3 * 10**9, raw)  # the earliest
        bag.write('/a', 9 * 10**9, raw)
        bag.update_run_info({'seed': 4})
    text = (tmp_path / 'bag' / 'metadata.yaml').read_text()
    assert '&' not in text  # no YAML anchors and aliases
    doc = yaml.safe_load(text)['rosbag2_bagfile_information']
    assert list(doc) == ['version', 'storage_identifier', 'duration', 'starting_time',
                         'message_count', 'topics_with_message_count',
                         'compression_format', 'compression_mode', 'relative_file_paths',
                         'files', 'custom_data', 'ros_distro']
    assert doc['version'] == 9 and doc['storage_identifier'] == 'mcap'
    assert doc['starting_time'] == {'nanoseconds_since_epoch': 3 * 10**9}
    assert doc['duration'] == {'nanoseconds': 6 * 10**9}
    assert doc['message_count'] == 4
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in doc['topics_with_message_count']}
    assert counts == {RUN_INFO_TOPIC: 1, '/a': 2, '/b': 1}
    ts = typestore()
    for topic in doc['topics_with_message_count']:
        meta_topic = topic['topic_metadata']
        assert meta_topic['serialization_format'] == 'cdr'
        assert meta_topic['offered_qos_profiles'] == []
        assert meta_topic['type_description_hash'] == ts.hash_rihs01(meta_topic['type'])
    assert doc['compression_format'] == '' and doc['compression_mode'] == ''
    assert doc['relative_file_paths'] == ['bag.mcap']
    assert doc['files'] == [{'path': 'bag.mcap',
                             'starting_time': {'nanoseconds_since_epoch': 3 * 10**9},
                             'duration': {'nanoseconds': 6 * 10**9}, 'message_count': 4}]
    assert json.loads(doc['custom_data'][CUSTOM_DATA_KEY]) == {**info, 'seed': 4}
    assert doc['custom_data'][FORMAT_KEY] == BAG_FORMAT
    assert doc['ros_distro'] == 'jazzy'
    with _mcap(tmp_path / 'bag').open('rb') as f:
        records = [m for m in make_reader(f).iter_metadata() if m.name == 'rosbag2']
    assert len(records) == 1
    assert yaml.safe_load(records[0].metadata['serialized_metadata']) == doc
    read, _ = iter_raw_messages(tmp_path / 'bag')
    assert [(m.topic, m.t_ns) for m in read] == [
        ('/b', 3 * 10**9), (RUN_INFO_TOPIC, 7 * 10**9), ('/a', 7 * 10**9),
        ('/a', 9 * 10**9)]


def test_offered_qos_profiles_are_recorded_per_topic(tmp_path):
    profile = {'history': 'keep_last', 'depth': 10, 'reliability': 'reliable',
               'durability': 'transient_local', 'deadline': {'sec': 0, 'nsec': 0},
               'lifespan': {'sec': 0, 'nsec': 0}, 'liveliness': 'automatic',
               'liveliness_lease_duration': {'sec': 0, 'nsec': 0},
               'avoid_ros_namespace_conventions': False}
    text = yaml.safe_dump([profile], sort_keys=False)
    ts = typestore()
    with BagWriter(tmp_path / 'bag', run_info={}, typestore=ts) as bag:
        with pytest.raises(BagError, match=r'bag: offered_qos_profiles of /m .*YAML list'):
            bag.add_topic('/m', topics.MODE_TYPE, offered_qos_profiles='depth: 10')
        with pytest.raises(BagError, match='is not YAML'):
            bag.add_topic('/m', topics.MODE_TYPE, offered_qos_profiles='[: bad')
        assert '/m' not in bag.topics
        bag.add_topic('/m', topics.MODE_TYPE, offered_qos_profiles=text)
        bag.write('/m', 1, _mode_bytes())
    meta = yaml.safe_load((tmp_path / 'bag' / 'metadata.yaml').read_text())
    by_name = {t['topic_metadata']['name']: t['topic_metadata']
               for t in meta['rosbag2_bagfile_information']['topics_with_message_count']}
    assert by_name['/m']['offered_qos_profiles'] == [profile]
    with AnyReader([tmp_path / 'bag']) as reader:
        conn = next(c for c in reader.connections if c.topic == '/m')
        (qos,) = conn.ext.offered_qos_profiles
        assert (qos.depth, qos.reliability.name, qos.durability.name) == \
            (10, 'RELIABLE', 'TRANSIENT_LOCAL')
        assert [t for c, t, _ in reader.messages() if c.topic == '/m'] == [1]


# -- reading damaged and foreign bags ----------------------------------------------------


def test_sigkilled_writer_bag_is_read_up_to_its_last_chunk(tmp_path):
    path = tmp_path / 'killed'
    proc = subprocess.Popen([sys.executable, '-m', 'swarm_analysis.synthetic', str(path), '60'],
                            stdout=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline().split()
    finally:
        proc.kill()
        proc.wait()
    assert line[0] == 'flushed', line
    flushed, written = int(line[1]), int(line[3])
    assert 0 < flushed < written
    assert not (path / 'metadata.yaml').exists()
    data = read_run(path)
    assert data.source == 'mcap-stream' and not data.complete
    text = '\n'.join(data.warnings)
    assert 'metadata.yaml is missing' in text and 'truncated' in text
    assert str(path) in text
    assert sum(data.topic_counts.values()) == flushed
    assert data.run_info['recorder'] == 'test'  # recovered from /swarm/run_info
    assert data.num_robots == 3
    assert 0 < len(data.t) < 60
    expected = write_run(tmp_path / 'again', n=3, steps=60, use_core=False)
    k = len(data.t)
    np.testing.assert_array_equal(data.poses, expected.poses[:k])
    assert len(data.metrics) >= k - 1


def test_a_sigkilled_writer_loses_at_most_one_chunk_period_of_log_time(tmp_path):
    # Chunks too big to fill: only the 1 s period sends them to disk.
    path = tmp_path / 'killed'
    steps = 300  # 9.9 s of log time at T = 33 ms
    proc = subprocess.Popen([sys.executable, '-m', 'swarm_analysis.synthetic', str(path),
                             str(steps), str(10**9)], stdout=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline().split()
    finally:
        proc.kill()
        proc.wait()
    assert line[0] == 'flushed' and 0 < int(line[1]) < int(line[3]), line
    data = read_run(path)
    assert not data.complete
    last_written = (steps - 1) * 33_000_000
    lost = last_written - int(data.pose_stamps_ns[-1])
    assert 0 < lost <= DEFAULT_CHUNK_PERIOD_NS + 33_000_000


@pytest.mark.parametrize('keep_metadata', [False, True])
def test_cut_mcap_is_read_until_the_cut(tmp_path, keep_metadata):
    run = write_run(tmp_path / 'run', n=3, steps=60, use_core=False, chunk_bytes=4096)
    mcap = _mcap(run.path)
    size = mcap.stat().st_size
    with mcap.open('r+b') as f:
        f.truncate(size // 2)
    if not keep_metadata:
        (run.path / 'metadata.yaml').unlink()
    data = read_run(run.path)
    assert not data.complete and data.source == 'mcap-stream'
    text = '\n'.join(data.warnings)
    assert 'truncated' in text
    assert ('rosbags cannot read it' in text) == keep_metadata
    assert ('metadata.yaml is missing' in text) == (not keep_metadata)
    k = len(data.t)
    assert 10 < k < 60
    np.testing.assert_array_equal(data.poses, run.poses[:k])
    if keep_metadata:
        assert data.run_info == {**run.run_info, 'simulator': data.run_info['simulator']}


def test_complete_mcap_without_metadata(tmp_path):
    run = write_run(tmp_path / 'run', n=3, steps=8, use_core=False)
    (run.path / 'metadata.yaml').unlink()
    for path in (run.path, _mcap(run.path)):
        data = read_run(path)
        assert data.source == 'mcap' and data.complete
        assert data.run_info['recorder'] == 'test'
        np.testing.assert_array_equal(data.poses, run.poses)
    assert any('metadata.yaml is missing' in w for w in read_run(run.path).warnings)


def test_missing_empty_and_foreign_paths(tmp_path):
    with pytest.raises(BagError, match=r'nowhere.*does not exist'):
        read_run(tmp_path / 'nowhere')
    (tmp_path / 'empty').mkdir()
    with pytest.raises(BagError, match=r'empty.*empty directory'):
        read_run(tmp_path / 'empty')
    (tmp_path / 'other').mkdir()
    (tmp_path / 'other' / 'notes.txt').write_text('hi')
    with pytest.raises(BagError, match=r'not a bag.*notes\.txt'):
        read_run(tmp_path / 'other')
    (tmp_path / 'junk').mkdir()
    (tmp_path / 'junk' / 'junk.mcap').write_bytes(b'this is not an mcap file at all')
    with pytest.raises(BagError, match=r'junk\.mcap.*not a readable MCAP'):
        read_run(tmp_path / 'junk')
    (tmp_path / 'file.txt').write_text('x')
    with pytest.raises(BagError, match='not a bag'):
        read_run(tmp_path / 'file.txt')
    ts = typestore()
    with Writer(tmp_path / 'foreign', version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conn = w.add_connection('/chatter', 'std_msgs/msg/String', typestore=ts)
        w.write(conn, 1, ts.serialize_cdr(ts.types['std_msgs/msg/String'](data='hi'),
                                          'std_msgs/msg/String'))
    with pytest.raises(BagError, match=r'foreign.*not a swarm_clf bag.*/chatter'):
        read_run(tmp_path / 'foreign')
    with Writer(tmp_path / 'nomsg', version=9, storage_plugin=StoragePlugin.MCAP) as w:
        w.add_connection(topics.qualify(topics.METRICS_TOPIC), topics.METRICS_TYPE, typestore=ts)
    with pytest.raises(BagError, match=r'nomsg.*holds no messages'):
        read_run(tmp_path / 'nomsg')


def test_incomplete_and_duplicate_pose_stamps_are_counted(tmp_path):
    ts = typestore()
    T = ts.types

    def pose(k, x):
        return T[topics.POSE_TYPE](
            header=T['std_msgs/msg/Header'](
                stamp=T['builtin_interfaces/msg/Time'](sec=k, nanosec=0), frame_id='w'),
            pose=T['geometry_msgs/msg/Pose'](
                position=T['geometry_msgs/msg/Point'](x=x, y=0.0, z=0.0),
                orientation=T['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0, w=1.0)))

    with BagWriter(tmp_path / 'a', run_info={'num_robots': 2}, typestore=ts) as bag:
        for i in range(2):
            bag.add_topic(topics.qualify(topics.pose_topic(i)), topics.POSE_TYPE)
        for k in range(4):
            bag.write_msg(topics.qualify(topics.pose_topic(0)), k * 10**9, pose(k, 0.0))
            if k != 2:
                bag.write_msg(topics.qualify(topics.pose_topic(1)), k * 10**9, pose(k, 1.0))
        # duplicate stamp 3
        bag.write_msg(topics.qualify(topics.pose_topic(1)), 5 * 10**9, pose(3, 9.0))
    data = read_run(tmp_path / 'a')
    np.testing.assert_array_equal(data.pose_stamps_ns, np.array([0, 1, 3]) * 10**9)
    assert data.poses.shape == (3, 2, 3)
    np.testing.assert_array_equal(data.poses[:, 1, 0], [1.0, 1.0, 1.0])  # first one kept
    text = '\n'.join(data.warnings)
    assert '1 of 4 pose stamps are incomplete' in text
    assert '1 duplicate pose messages' in text
    assert len(data.metrics) == 0 and len(data.switching) == 0


def test_prefix_and_n_are_inferred_without_run_info(tmp_path):
    ts = typestore()
    with Writer(tmp_path / 'bare', version=9, storage_plugin=StoragePlugin.MCAP) as w:
        T = ts.types
        for i in range(2):
            conn = w.add_connection(f'/bot_{i}/pose', topics.POSE_TYPE, typestore=ts)
            msg = T[topics.POSE_TYPE](
                header=T['std_msgs/msg/Header'](
                    stamp=T['builtin_interfaces/msg/Time'](sec=1, nanosec=0), frame_id=''),
                pose=T['geometry_msgs/msg/Pose'](
                    position=T['geometry_msgs/msg/Point'](x=float(i), y=0.0, z=0.0),
                    orientation=T['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0,
                                                                  w=1.0)))
            w.write(conn, 1, ts.serialize_cdr(msg, topics.POSE_TYPE))
    data = read_run(tmp_path / 'bare')
    assert data.robot_prefix == 'bot' and data.num_robots == 2 and data.run_info == {}
    assert data.poses.shape == (1, 2, 3)
    assert any('no run description' in w for w in data.warnings)


def test_invalid_poses_are_left_out_like_the_controller_does(tmp_path):
    ts = typestore()
    T = ts.types

    def pose(k, x, qw=1.0):
        return T[topics.POSE_TYPE](
            header=T['std_msgs/msg/Header'](
                stamp=T['builtin_interfaces/msg/Time'](sec=k, nanosec=0), frame_id='w'),
            pose=T['geometry_msgs/msg/Pose'](
                position=T['geometry_msgs/msg/Point'](x=x, y=0.0, z=0.0),
                orientation=T['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0, w=qw)))

    with BagWriter(tmp_path / 'a', run_info={'num_robots': 2}, typestore=ts) as bag:
        for i in range(2):
            bag.add_topic(topics.qualify(topics.pose_topic(i)), topics.POSE_TYPE)
        for k in range(3):
            bag.write_msg(topics.qualify(topics.pose_topic(0)), k,
                          pose(k, float('nan') if k == 1 else 0.0))
            bag.write_msg(topics.qualify(topics.pose_topic(1)), k,
                          pose(k, 1.0, qw=0.5 if k == 2 else 1.0))
    data = read_run(tmp_path / 'a')
    np.testing.assert_array_equal(data.pose_stamps_ns, [0])
    assert np.isfinite(data.poses).all()
    text = '\n'.join(data.warnings)
    assert '2 pose messages with a non-finite field or a non-unit quaternion' in text
    assert '2 of 3 pose stamps are incomplete' in text
