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

"""Missed data is never silent: damaged chunks, mistyped topics, empty runs, full disks."""

from __future__ import annotations

import errno
import io
import json
import os
from pathlib import Path
import shutil
import subprocess

from mcap.reader import make_reader
import numpy as np
import pytest
from swarm_analysis import bag_faults, bag_writer
from swarm_analysis.analyze_cli import EXIT_INCOMPLETE, main as analyze
from swarm_analysis.bag_errors import BagWriteError
from swarm_analysis.bag_metadata import CUSTOM_DATA_KEY
from swarm_analysis.bag_reader import iter_raw_messages
from swarm_analysis.bag_writer import BagWriter
from swarm_analysis.run_data import read_run
from swarm_analysis.synthetic import shared_typestore as typestore, T_NS, write_run
from swarm_ros import topics
import yaml

REFERENCE = Path(__file__).resolve().parents[3] / 'bags' / 'reference' / 'clf_ca_n6_seed1'
_CHUNK_DATA = 9 + 8 + 8 + 8 + 4 + 4 + 8  # chunk record header up to its records ('')


def _mcap(path: Path) -> Path:
    return path / f'{path.name}.mcap'


def _chunks(path: Path) -> list:
    with _mcap(path).open('rb') as f:
        return sorted(make_reader(f).get_summary().chunk_indexes,
                      key=lambda c: c.chunk_start_offset)


def _flip(path: Path, offset: int, count: int, mask: int = 0xFF) -> None:
    with _mcap(path).open('r+b') as f:
        f.seek(offset)
        data = f.read(count)
        f.seek(offset)
        f.write(bytes(b ^ mask for b in data))


def _analyze(capsys, *argv) -> tuple[int, str, str]:
    status = analyze([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert 'Traceback' not in out + err
    return status, out, err


def _poses_agree(data, run) -> None:
    """Every pose set read is the one written at its stamp (no corrupt value used)."""
    index = {int(s): k for k, s in enumerate(run.stamps_ns)}
    rows = [index[int(s)] for s in data.pose_stamps_ns]
    np.testing.assert_array_equal(data.poses, run.poses[rows])


# -- a corrupt chunk ---------------------------------------------------------------------


@pytest.mark.parametrize('keep_metadata', [True, False])
@pytest.mark.parametrize('flipped,mask', [(64, 0xFF), (1, 0x01)])
def test_a_corrupt_chunk_costs_only_its_own_messages(tmp_path, keep_metadata, flipped,
                                                     mask, capsys):
    # Before: 64 flipped bytes lost everything after the chunk ("the writer was
    # probably killed"); a 1-bit flip gave a "complete bag", rc 0.
    run = write_run(tmp_path / 'run', n=3, steps=60, seed=1, chunk_bytes=4096)
    chunks = _chunks(run.path)
    bad = len(chunks) // 2
    chunk = chunks[bad]
    _flip(run.path, chunk.chunk_start_offset + _CHUNK_DATA + 200, flipped, mask)
    if not keep_metadata:
        (run.path / 'metadata.yaml').unlink()
    data = read_run(run.path)
    assert not data.complete and not data.status.complete
    assert data.status.state == 'incomplete'
    (lost,) = data.lost_chunks
    assert (lost.index, lost.total) == (bad, len(chunks))
    assert (lost.start_ns, lost.end_ns) == (chunk.message_start_time, chunk.message_end_time)
    assert sum(lost.messages.values()) == sum(
        len(m) for m in _index_entries(run.path, chunk).values())
    text = '\n'.join(data.warnings)
    assert 'probably killed' not in text and 'truncated' not in text
    when = (f'log time {chunk.message_start_time * 1e-9:.3f}-'
            f'{chunk.message_end_time * 1e-9:.3f} s')
    assert f'chunk {bad + 1} of {len(chunks)} ({when}' in data.status.describe()
    assert 'CRC check failed' in data.status.describe()
    # Everything outside the chunk's time range is read, and read right.
    outside = [int(s) for s in run.stamps_ns
               if not chunk.message_start_time <= s <= chunk.message_end_time]
    assert set(outside) <= set(data.pose_stamps_ns.tolist())
    assert int(data.metrics.stamps_ns[-1]) == int(run.stamps_ns[-1])
    _poses_agree(data, run)
    status, out, err = _analyze(capsys, run.path)
    assert status == EXIT_INCOMPLETE
    assert 'INCOMPLETE bag: ' in out and f'chunk {bad + 1} of {len(chunks)}' in err
    assert _analyze(capsys, run.path, '--accept-incomplete')[0] == 0


def _index_entries(path: Path, chunk) -> dict:
    from mcap.data_stream import ReadDataStream
    from mcap.records import MessageIndex
    out = {}
    with _mcap(path).open('rb') as f:
        for channel, offset in chunk.message_index_offsets.items():
            f.seek(offset + 9)
            out[channel] = MessageIndex.read(ReadDataStream(f)).records
    return out


def test_a_cut_file_is_read_past_a_corrupt_chunk(tmp_path):
    # No summary: the file is read record by record, and a bad chunk is skipped, not the
    # end of reading (before: nothing after the bad chunk was read).
    run = write_run(tmp_path / 'run', n=3, steps=60, seed=1, chunk_bytes=4096)
    chunks = _chunks(run.path)
    bad = chunks[3]
    _flip(run.path, bad.chunk_start_offset + _CHUNK_DATA + 100, 8)
    with _mcap(run.path).open('r+b') as f:
        f.truncate(chunks[-2].chunk_start_offset + 10)
    (run.path / 'metadata.yaml').unlink()
    data = read_run(run.path)
    assert data.source == 'mcap-stream' and not data.status.complete
    (lost,) = data.lost_chunks
    assert (lost.index, lost.total) == (3, None)
    assert sum(lost.messages.values()) > 0
    assert int(data.pose_stamps_ns[-1]) > chunks[-3].message_start_time
    _poses_agree(data, run)
    text = data.status.describe()
    assert 'chunk 4 (log time' in text and 'is cut short' in text
    assert 'in the middle of a record' in text


def test_a_corrupt_summary_is_not_trusted_and_the_chunks_are_read_in_order(tmp_path):
    run = write_run(tmp_path / 'run', n=3, steps=30, seed=1, chunk_bytes=4096)
    whole = bag_faults.scan_mcap(_mcap(run.path))
    assert whole.indexed and whole.finished and not whole.lost
    with _mcap(run.path).open('rb') as f:
        reader = make_reader(f)
        reader.get_summary()
        f.seek(-(8 + 29), os.SEEK_END)  # the footer: opcode, length, summary_start, ...
        start = int.from_bytes(f.read(17)[9:17], 'little')
    _flip(run.path, start + 20, 1)
    scan = bag_faults.scan_mcap(_mcap(run.path))
    assert not scan.indexed and scan.finished and not scan.lost and not scan.cut
    assert sorted(scan.messages) == sorted(whole.messages)


# -- what the recorder says it missed ----------------------------------------------------


MISSED = {'final_step': 59, 'expected_steps': 60, 'log_time': 'receive_time',
          'ended': 'missed steps',
          'missed': {'/robot_0/pose': {'expected': 60, 'recorded': 45,
                                       'steps': [[0, 13], [40, 40]], 'estimated': True}}}
COMPLETE = {'final_step': 11, 'expected_steps': 12, 'log_time': 'header_stamp',
            'ended': 'complete', 'missed': {}}


def _with_record(path: Path, record: dict | None, **kwargs):
    run = write_run(path, n=3, close=False, **kwargs)
    if record is not None:
        run.writer.update_run_info({'completeness': record})
    run.writer.close()
    return run


def test_the_completeness_record_is_read_and_described(tmp_path):
    data = read_run(_with_record(tmp_path / 'missed', MISSED).path)
    assert data.completeness == MISSED and data.complete  # every byte read
    assert not data.status.complete
    assert data.status.describe() == (
        'INCOMPLETE bag: /robot_0/pose: 15 of 60 steps missed (steps 0-13, 40, '
        'estimated from time gaps)')
    good = read_run(_with_record(tmp_path / 'good', COMPLETE).path)
    assert good.status.state == 'complete' and good.status.describe() == 'complete bag'
    stopped = read_run(_with_record(tmp_path / 'stopped',
                                    {**COMPLETE, 'ended': 'stopped'}).path)
    assert stopped.status.problems == ('recording was stopped before the last step '
                                       '(step 11)',)
    old = read_run(_with_record(tmp_path / 'old', None).path)
    assert old.completeness is None and old.status.state == 'unknown'
    assert old.status.complete and 'completeness unknown' in old.status.describe()


def test_the_reference_bag_has_unknown_completeness_and_stays_usable(capsys):
    data = read_run(REFERENCE)
    assert data.completeness is None and data.status.state == 'unknown'
    status, out, _ = _analyze(capsys, REFERENCE, '--no-check')
    assert status == 0 and 'completeness unknown' in out


def test_swarm_analyze_reports_missed_steps_and_exits_non_zero(tmp_path, capsys):
    bag = _with_record(tmp_path / 'missed', MISSED).path
    status, out, err = _analyze(capsys, bag, '--json', tmp_path / 's.json',
                                '--runs-csv', tmp_path / 'r.csv')
    assert status == EXIT_INCOMPLETE
    assert 'INCOMPLETE bag: /robot_0/pose: 15 of 60 steps missed' in out
    assert f'{bag}: INCOMPLETE bag: /robot_0/pose' in err
    doc = json.loads((tmp_path / 's.json').read_text())
    (row,) = doc['runs']
    assert row['complete'] is False and row['completeness'] == 'incomplete'
    assert row['missing'].startswith('/robot_0/pose: 15 of 60 steps missed')
    assert 'completeness,missing' in (tmp_path / 'r.csv').read_text().splitlines()[0]
    status, out, err = _analyze(capsys, bag, '--accept-incomplete')
    assert status == 0 and 'INCOMPLETE bag' in out and '--accept-incomplete' in err


def test_an_incomplete_bag_is_refused_from_its_group(tmp_path, capsys):
    root = tmp_path / 'exp'
    for i in range(1, 4):
        _with_record(root / f'run_{i}', MISSED if i == 2 else COMPLETE, steps=12, seed=i)
    status, out, err = _analyze(capsys, root, '--json', tmp_path / 's.json')
    assert status == EXIT_INCOMPLETE
    assert 'clf_ca, N = 3: 2 runs (0 incomplete' in out
    assert '1 incomplete bag(s) refused from their group' in out
    assert (f'{root / "run_2"}: refused from the group clf_ca N=3: INCOMPLETE bag: '
            '/robot_0/pose: 15 of 60 steps missed') in err
    doc = json.loads((tmp_path / 's.json').read_text())
    assert [r['name'] for r in doc['runs']] == ['run_1', 'run_3']
    assert len(doc['refused']) == 1 and 'run_2' in doc['refused'][0]
    status, out, _ = _analyze(capsys, root, '--accept-incomplete')
    assert status == 0 and 'clf_ca, N = 3: 3 runs (1 incomplete' in out


# -- an empty run and mistyped topics ----------------------------------------------------


def test_a_bag_without_samples_is_not_complete(tmp_path, capsys):
    # The recorder that started after the run: its run description and the simulator's
    # description only. Before: "complete bag", rc 0.
    ts = typestore()
    info = ts.serialize_cdr(ts.types['std_msgs/msg/String'](data=json.dumps(
        {'num_robots': 3, 'seed': 0})), 'std_msgs/msg/String')
    with BagWriter(tmp_path / 'late', run_info={'num_robots': 3, 'strategy': 'clf_ca'},
                   typestore=ts) as bag:
        bag.add_topic(topics.qualify(topics.SIMULATOR_INFO_TOPIC), 'std_msgs/msg/String')
        bag.add_topic(topics.qualify(topics.METRICS_TOPIC), topics.METRICS_TYPE)
        bag.write(topics.qualify(topics.SIMULATOR_INFO_TOPIC), 0, info)
    data = read_run(tmp_path / 'late')
    assert not data.status.complete
    assert data.status.problems == ('no sample (no metrics message and no complete pose '
                                    'set)',)
    status, out, _ = _analyze(capsys, tmp_path / 'late')
    assert status == EXIT_INCOMPLETE and 'run late: 0 samples' in out
    assert 'INCOMPLETE bag: no sample' in out


def _pose(k: int, x: float):
    T = typestore().types
    return T[topics.POSE_TYPE](
        header=T['std_msgs/msg/Header'](
            stamp=T['builtin_interfaces/msg/Time'](sec=0, nanosec=k * T_NS), frame_id='w'),
        pose=T['geometry_msgs/msg/Pose'](
            position=T['geometry_msgs/msg/Point'](x=x, y=0.0, z=0.0),
            orientation=T['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0, w=1.0)))


def _mistyped_bag(path: Path, wrong: str) -> None:
    """Three robots at four stamps; `wrong` is recorded as a std_msgs/String."""
    ts = typestore()
    text = ts.types['std_msgs/msg/String']
    with BagWriter(path, run_info={'num_robots': 3, 'strategy': 'clf_ca'},
                   typestore=ts) as bag:
        names = [topics.qualify(topics.pose_topic(i)) for i in range(3)]
        names.append(topics.qualify(topics.METRICS_TOPIC))
        for name in names:
            bag.add_topic(name, 'std_msgs/msg/String' if name == wrong else
                          topics.METRICS_TYPE if 'metrics' in name else topics.POSE_TYPE)
        for k in range(4):
            for i, name in enumerate(names):
                if name == wrong:
                    bag.write_msg(name, k * T_NS, text(data=f'not a {name} {k}'))
                elif 'metrics' not in name:
                    bag.write_msg(name, k * T_NS, _pose(k, float(i)))


def test_a_topic_of_the_wrong_type_is_named_and_the_rest_is_read(tmp_path, capsys):
    # Before: "unreadable (AttributeError: ... no attribute 'header')", the bag refused.
    metrics = topics.qualify(topics.METRICS_TOPIC)
    _mistyped_bag(tmp_path / 'bag', metrics)
    data = read_run(tmp_path / 'bag')
    assert data.poses.shape == (4, 3, 3) and len(data.metrics) == 0
    phrase = f'{metrics} has type std_msgs/msg/String, expected {topics.METRICS_TYPE}'
    assert any(phrase in w and '4 messages were left out' in w for w in data.warnings)
    assert data.status.problems == (phrase,)
    status, out, err = _analyze(capsys, tmp_path / 'bag')
    assert status == EXIT_INCOMPLETE and 'run bag: 4 samples' in out and phrase in err


def test_a_pose_topic_of_the_wrong_type_is_reported_as_such(tmp_path):
    # Before: "no pose message at all for robot(s) 1".
    pose = topics.qualify(topics.pose_topic(1))
    _mistyped_bag(tmp_path / 'bag', pose)
    data = read_run(tmp_path / 'bag')
    text = '\n'.join(data.warnings)
    assert (f'{pose} has type std_msgs/msg/String, expected {topics.POSE_TYPE} or '
            'nav_msgs/msg/Odometry; its 4 messages were left out') in text
    assert 'no pose message at all' not in text
    assert data.num_robots == 3 and data.poses.shape[0] == 0
    assert not data.status.complete


def test_odometry_pose_topics_are_read_as_poses(tmp_path):
    # pose_type:=nav_msgs/msg/Odometry records odometry (before: "no pose message at all").
    T = typestore().types
    with BagWriter(tmp_path / 'odom', run_info={'num_robots': 2}, typestore=typestore()) as bag:
        for i in range(2):
            bag.add_topic(topics.qualify(topics.pose_topic(i)), 'nav_msgs/msg/Odometry')
        for k in range(3):
            for i in range(2):
                pose = _pose(k, float(i) + k)
                odom = T['nav_msgs/msg/Odometry'](
                    header=pose.header, child_frame_id='base',
                    pose=T['geometry_msgs/msg/PoseWithCovariance'](
                        pose=pose.pose, covariance=np.zeros(36)),
                    twist=T['geometry_msgs/msg/TwistWithCovariance'](
                        twist=T['geometry_msgs/msg/Twist'](
                            linear=T['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0),
                            angular=T['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0)),
                        covariance=np.zeros(36)))
                bag.write_msg(topics.qualify(topics.pose_topic(i)), k * T_NS, odom)
    data = read_run(tmp_path / 'odom')
    assert data.warnings == () and data.poses.shape == (3, 2, 3)
    np.testing.assert_array_equal(data.poses[:, :, 0], [[0, 1], [1, 2], [2, 3]])


# -- a full disk -------------------------------------------------------------------------


class _Disk(io.RawIOBase):
    """A file that takes `room` more bytes (a partial write, then ENOSPC), or any number."""

    def __init__(self, path: Path, room: int | None) -> None:
        self.file = path.open('xb', buffering=0)
        self.room = room

    def writable(self) -> bool:
        return True

    def seekable(self) -> bool:
        return True

    def tell(self) -> int:
        return self.file.tell()

    def seek(self, *args) -> int:
        return self.file.seek(*args)

    def write(self, data) -> int:
        if self.room is None:
            return self.file.write(data)
        take = min(len(data), self.room)
        if not take:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        self.room -= take
        return self.file.write(bytes(data[:take]))

    def close(self) -> None:
        self.file.close()
        super().close()


@pytest.fixture
def disk(monkeypatch):
    disks = []

    def open_new(path):
        disks.append(_Disk(path, None))
        return io.BufferedWriter(disks[-1])

    monkeypatch.setattr(bag_writer, '_open_new', open_new)
    return disks


def _custom_run(path: Path) -> dict:
    meta = yaml.safe_load((path / 'metadata.yaml').read_text())
    return json.loads(meta['rosbag2_bagfile_information']['custom_data'][
        CUSTOM_DATA_KEY])


def _check_failed_bag(bag: BagWriter, written: list, flushed: int) -> None:
    assert bag.closed and 'No space left on device' in bag.failed
    assert not (bag.path / bag_faults.RESERVE_NAME).exists()
    record = _custom_run(bag.path)['completeness']
    assert record['ended'] == f'write failed: {bag.failed}'
    data = read_run(bag.path)
    assert sum(data.topic_counts.values()) == flushed  # every complete chunk, no more
    assert not data.status.complete
    assert f'recording ended early: write failed: [Errno {errno.ENOSPC}]' in \
        data.status.describe()
    assert 'in the middle of a record' not in data.status.describe()  # cut at a chunk
    kept = written[:flushed - 1]
    assert [(m.t_ns, m.data) for m in data_messages(bag.path)][1:] == kept


def data_messages(path: Path) -> list:
    """Return every message of the bag, in log-time order."""
    return iter_raw_messages(path)[0]


def _fill(bag: BagWriter, steps: int) -> tuple[list, int | None]:
    """Write mode messages until the writer fails; return (written, flushed at failure)."""
    raw = bytes(typestore().serialize_cdr(typestore().types[topics.MODE_TYPE](data=True),
                                          topics.MODE_TYPE))
    written = []
    for k in range(steps):
        data = raw + k.to_bytes(4, 'little')  # each message its own bytes
        try:
            bag.write('/m', k * T_NS, data)
        except BagWriteError:
            return written, bag.messages_flushed
        written.append((k * T_NS, data))
    return written, None


def test_a_full_disk_fails_the_writer_once_and_keeps_its_chunks(tmp_path, disk):
    # Before: the OSError went up to the caller (a ROS callback) and the bag had no
    # metadata.yaml.
    bag = BagWriter(tmp_path / 'full', run_info={'num_robots': 1}, typestore=typestore(),
                    chunk_bytes=1024)
    bag.add_topic('/m', topics.MODE_TYPE)
    assert (bag.path / bag_faults.RESERVE_NAME).stat().st_size >= 64 * 1024
    disk[0].room = 20_000 - disk[0].tell()  # the .mcap may grow to 20 kB
    written, flushed = _fill(bag, 5000)
    assert flushed is not None and 0 < flushed < len(written) + 2
    # Every later call returns quietly.
    bag.write('/m', 10**12, b'\x00\x01\x00\x00')
    bag.flush()
    bag.add_topic('/n', topics.MODE_TYPE)
    # The recorder's record still reaches metadata.yaml; it cannot say "complete".
    bag.update_run_info({'completeness': {**COMPLETE, 'missed': MISSED['missed']}})
    bag.close()
    assert bag.messages_flushed == flushed and '/n' not in bag.topics
    _check_failed_bag(bag, written, flushed)
    record = _custom_run(bag.path)['completeness']
    assert record['missed'] == MISSED['missed'] and record['final_step'] == 11
    assert read_run(bag.path).status.problems[:2] == (
        f'recording ended early: write failed: {bag.failed}',
        '/robot_0/pose: 15 of 60 steps missed (steps 0-13, 40, estimated from time gaps)')


def test_a_full_disk_at_close_still_leaves_a_readable_bag(tmp_path, disk):
    bag = BagWriter(tmp_path / 'full', run_info={'num_robots': 1}, typestore=typestore(),
                    chunk_bytes=1 << 20, chunk_period_ns=10 * T_NS)
    bag.add_topic('/m', topics.MODE_TYPE)
    written, flushed = _fill(bag, 25)  # chunks of 10 periods: 2 on disk, 1 pending
    assert flushed is None and 1 < bag.messages_flushed < len(written) + 1
    flushed = bag.messages_flushed
    disk[0].room = 0
    with pytest.raises(BagWriteError, match=r'full: writing the bag failed \(\[Errno 28'):
        bag.close()
    bag.close()  # once only
    _check_failed_bag(bag, written, flushed)


def test_a_closed_bag_has_no_reserve_and_the_same_metadata(tmp_path):
    bag = BagWriter(tmp_path / 'ok', run_info={'num_robots': 1}, typestore=typestore())
    assert (bag.path / bag_faults.RESERVE_NAME).is_file()
    bag.close()
    assert sorted(p.name for p in bag.path.iterdir()) == ['metadata.yaml', 'ok.mcap']
    assert bag.failed is None and 'completeness' not in _custom_run(bag.path)


@pytest.fixture
def tmpfs(tmp_path):
    """Mount a 2 MiB tmpfs for the test, unmount it after (needs root, else skipped)."""
    where = tmp_path / 'tmpfs'
    where.mkdir()
    if shutil.which('mount') is None:
        pytest.skip('no mount command')
    done = subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=2m', 'tmpfs', str(where)],
                          capture_output=True, text=True)
    if done.returncode:
        pytest.skip(f'cannot mount a tmpfs here: {done.stderr.strip()}')
    try:
        yield where
    finally:
        if subprocess.run(['umount', str(where)], capture_output=True).returncode:
            subprocess.run(['umount', '-l', str(where)], check=False)  # busy: detach it


def test_a_real_full_disk(tmpfs):
    bag = BagWriter(tmpfs / 'full', run_info={'num_robots': 1}, typestore=typestore(),
                    chunk_bytes=16 * 1024)
    bag.add_topic('/m', topics.MODE_TYPE)
    raw = bytes(typestore().serialize_cdr(typestore().types[topics.MODE_TYPE](data=True),
                                          topics.MODE_TYPE)) + bytes(200)
    written = []
    with pytest.raises(BagWriteError, match=r'No space left on device'):
        for k in range(100_000):  # 20 MB: ten times the disk
            bag.write('/m', k * T_NS, raw + k.to_bytes(4, 'little'))
            written.append((k * T_NS, raw + k.to_bytes(4, 'little')))
    flushed = bag.messages_flushed
    bag.write('/m', 0, raw)
    bag.close()
    assert flushed > 1000
    _check_failed_bag(bag, written, flushed)
