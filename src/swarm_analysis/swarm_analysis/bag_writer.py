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

"""Write the swarm's rosbag2 (MCAP) bags: `BagWriter`, with mcap and rosbags; no rclpy.

The bag layout and the run description are described in `swarm_analysis.bag_metadata`.

Chunking and killed writers
---------------------------
`BagWriter` writes the .mcap file with the mcap library's ``mcap.writer.Writer``, which
keeps the chunk in progress in memory. That writer finishes a chunk, and `BagWriter`
then flushes the file, once the chunk grows past ``chunk_bytes`` (the writer's
``chunk_size``); `BagWriter` finishes it itself, through the writer's public
``flush()``, once it spans ``chunk_period_ns`` of log time. The run_info message's
chunk (with the schemas and channels registered before it) is flushed at once. The
summary, the MCAP metadata record ``rosbag2`` (key ``serialized_metadata``, the same
metadata as metadata.yaml, as rosbag2 writes it) and metadata.yaml are written only by
`BagWriter.close`. A writer killed with SIGKILL therefore loses at most its chunk in
progress; `swarm_analysis.run_data.read_run` recovers such a bag record by record with
``mcap.stream_reader.StreamReader`` up to the cut, and says so in ``RunData.warnings``.
A chunk that fails its CRC check is skipped, and only it (`bag_faults.scan_mcap`).

A full disk
-----------
An OSError while writing (ENOSPC) makes `BagWriter.write`, `flush`, `add_topic` or
`close` raise one `BagWriteError`; the writer is then *failed* and closed: the .mcap is
cut back to its last complete chunk (readable record by record), the reserve file is
deleted and metadata.yaml written in its space, its run description saying
``"completeness": {"ended": "write failed: <reason>", ...}``. Every later call of
`write`, `write_msg`, `flush`, `add_topic` and `close` on it returns quietly and does
nothing (`BagWriter.failed` says why); `update_run_info` still merges into that
metadata.yaml (best effort), ``ended`` staying ``write failed: <reason>``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import json
import os
from pathlib import Path
from typing import Any, Iterator, Mapping, NoReturn

from mcap.writer import CompressionType, LIBRARY_IDENTIFIER, Writer
import numpy as np
from swarm_analysis import bag_faults
from swarm_analysis.bag_errors import BagError, BagWriteError
from swarm_analysis.bag_metadata import (dump_yaml, encode_run_info, parse_qos_profiles,
                                         rosbag2_metadata, RUN_INFO_TOPIC, RUN_INFO_TYPE,
                                         SERIALIZATION_FORMAT, topic_entry,
                                         write_metadata_yaml)
from swarm_analysis.bag_reader import make_typestore

__all__ = [
    'BagWriter',
    'DEFAULT_CHUNK_BYTES',
    'DEFAULT_CHUNK_PERIOD_NS',
]

#: A pending chunk is written out once it holds this many bytes ...
DEFAULT_CHUNK_BYTES = 256 * 1024
#: ... or once it spans this much log time [ns].
DEFAULT_CHUNK_PERIOD_NS = 1_000_000_000

_LIBRARY = f'swarm_analysis; {LIBRARY_IDENTIFIER}'
#: Disk space held for metadata.yaml: this much, plus per topic twice its entry.
_RESERVE_BASE = 64 * 1024
_RESERVE_PER_TOPIC = 320


@functools.lru_cache(maxsize=1)
def _writer_typestore() -> Any:
    """Return the typestore writers share (parsing the .msg files costs 0.1 s a run)."""
    return make_typestore()


def _open_new(path: Path) -> Any:
    """Return a new file opened for binary writing (tests replace it by a full disk)."""
    return path.open('xb')


@dataclasses.dataclass(frozen=True, eq=False)
class _Topic:
    """A registered topic: its MCAP channel and what metadata.yaml says of it."""

    channel_id: int
    msgtype: str
    type_hash: str
    qos_profiles: list[dict[str, Any]]


class BagWriter:
    """Record raw CDR messages into a new rosbag2 MCAP bag (see the module docstring).

    Use as a context manager, or call `close` yourself::

        with BagWriter('bags/exp/run_000', run_info={'strategy': 'clf_ca'}) as bag:
            bag.add_topic('/robot_0/pose', 'geometry_msgs/msg/PoseStamped')
            bag.write('/robot_0/pose', t_ns, raw_cdr)

    Not thread-safe: call it from one thread (e.g. a single-threaded executor).
    """

    def __init__(self, path: str | Path, *, run_info: Mapping[str, Any],
                 typestore: Any = None, start_time_ns: int | None = None,
                 chunk_bytes: int = DEFAULT_CHUNK_BYTES,
                 chunk_period_ns: int = DEFAULT_CHUNK_PERIOD_NS) -> None:
        """Create the bag directory and its .mcap file, and register ``/swarm/run_info``.

        Args:
            path: Bag directory to create; it must not exist (parents are created).
            run_info: Run description, JSON-serialisable (see the module docstring).
            typestore: rosbags Typestore knowing every type to record; default
                a shared `make_typestore()`.
            start_time_ns: Log time of the run_info message. None: the log time of the
                first message written (or 0 if none is).
            chunk_bytes: Write the pending chunk out once it grows past this many bytes
                (>= 1; the MCAP writer's ``chunk_size``).
            chunk_period_ns: ... or once it spans this much log time, ns (0: size only).

        Raises:
            BagError: Path exists or cannot be created, bad run_info or chunk options.

        """
        self._path = Path(path)
        self._info_json = encode_run_info(run_info)
        if isinstance(chunk_bytes, bool) or not isinstance(chunk_bytes, int) or \
                chunk_bytes < 1:
            raise BagError(f'invalid chunk_bytes={chunk_bytes!r}: allowed integer >= 1')
        if isinstance(chunk_period_ns, bool) or not isinstance(chunk_period_ns, int) or \
                chunk_period_ns < 0:
            raise BagError(
                f'invalid chunk_period_ns={chunk_period_ns!r}: allowed integer >= 0')
        if start_time_ns is not None and (not isinstance(start_time_ns, int)
                                          or start_time_ns < 0):
            raise BagError(
                f'invalid start_time_ns={start_time_ns!r}: allowed None or integer >= 0')
        if self._path.exists():
            raise BagError(f'{self._path}: exists already; a bag is never overwritten')
        self._typestore = _writer_typestore() if typestore is None else typestore
        self._chunk_period_ns = chunk_period_ns
        self._topics: dict[str, _Topic] = {}
        self._counts: dict[str, int] = {}
        self._schema_ids: dict[str, int] = {}
        self._written = 0
        self._flushed = 0
        self._chunk_t0: int | None = None
        self._t_min: int | None = None
        self._t_max = 0
        self._info_written = False
        self._closed = False
        self._failed: str | None = None
        self._file_end = 0
        self._on_disk: tuple[dict[str, int], int | None, int] = ({}, None, 0)
        self._reserved = 0
        self._reserve_need = _RESERVE_BASE
        self._mcap_name = f'{self._path.name}.mcap'
        try:
            self._path.mkdir(mode=0o755, parents=True)
            self._file = _open_new(self._path / self._mcap_name)
            self._reserved = bag_faults.grow_reserve(self._path, _RESERVE_BASE, 0)
        except OSError as err:
            raise BagError(f'{self._path}: cannot create the bag: {err}') from None
        self._mcap = Writer(self._file, chunk_size=chunk_bytes,
                            compression=CompressionType.NONE)
        with self._io():
            self._mcap.start(profile='ros2', library=_LIBRARY)
            self._flush()
        self.add_topic(RUN_INFO_TOPIC, RUN_INFO_TYPE)
        if start_time_ns is not None:
            with self._io():
                self._write_run_info(start_time_ns)

    # -- properties ----------------------------------------------------------------------

    @property
    def path(self) -> Path:
        """Return the bag directory."""
        return self._path

    @property
    def closed(self) -> bool:
        """Return True once `close` ran."""
        return self._closed

    @property
    def failed(self) -> str | None:
        """Return the OS error that failed the writer, or None while it has not."""
        return self._failed

    @property
    def messages_written(self) -> int:
        """Return the number of messages handed to `write`, run_info included."""
        return self._written

    @property
    def messages_flushed(self) -> int:
        """Return the number of messages on disk in complete chunks (they survive a kill)."""
        return self._flushed

    @property
    def topics(self) -> dict[str, str]:
        """Return the registered topics: name -> message type."""
        return {name: topic.msgtype for name, topic in self._topics.items()}

    # -- writing -------------------------------------------------------------------------

    def add_topic(self, topic: str, msgtype: str, *, offered_qos_profiles: str = '') -> None:
        """Register a topic; adding the same topic and type again does nothing.

        Args:
            topic: Topic name, e.g. ``/robot_0/pose``.
            msgtype: ROS 2 type name, e.g. ``geometry_msgs/msg/PoseStamped``.
            offered_qos_profiles: The publishers' QoS as rosbag2 stores it: a YAML list of
                mappings (history, depth, reliability, durability, deadline, lifespan,
                liveliness, liveliness_lease_duration, avoid_ros_namespace_conventions).
                '' (default): none recorded.

        Raises:
            BagError: Closed bag, unknown type, bad QoS YAML, or the topic exists with
                another type.
            BagWriteError: Writing failed (see the module docstring).

        """
        if self._failed is not None:
            return
        self._check_open()
        if topic in self._topics:
            known = self._topics[topic].msgtype
            if known != msgtype:
                raise BagError(f'{self._path}: topic {topic} is recorded as {known}, '
                               f'cannot add it again as {msgtype}')
            return
        if msgtype not in self._typestore.fielddefs:
            raise BagError(f'{self._path}: message type {msgtype!r} of {topic} is unknown '
                           'to the typestore (register it first)')
        try:
            qos = parse_qos_profiles(topic, offered_qos_profiles)
        except BagError as err:
            raise BagError(f'{self._path}: {err}') from None
        try:
            type_hash = self._typestore.hash_rihs01(msgtype)
            schema_id = self._schema_ids.get(msgtype)
            if schema_id is None:
                msgdef, _ = self._typestore.generate_msgdef(msgtype, ros_version=2)
                schema_id = self._mcap.register_schema(
                    name=msgtype, encoding='ros2msg', data=msgdef.encode('utf-8'))
                self._schema_ids[msgtype] = schema_id
        except Exception as err:  # noqa: BLE001 (rosbags TypesysError: a missing sub-type)
            raise BagError(f'{self._path}: cannot describe {msgtype} of {topic}: '
                           f'{err}') from None
        with self._io():
            channel_id = self._mcap.register_channel(
                topic=topic, message_encoding=SERIALIZATION_FORMAT, schema_id=schema_id,
                metadata={'offered_qos_profiles': offered_qos_profiles.strip() or '[]',
                          'topic_type_hash': type_hash})
            self._topics[topic] = _Topic(channel_id, msgtype, type_hash, qos)
            self._counts[topic] = 0
            # metadata.yaml lists every topic: hold room for its entry.
            self._reserve_need += 2 * (len(topic) + len(msgtype) + len(offered_qos_profiles)
                                       + _RESERVE_PER_TOPIC)
            if self._reserve_need > self._reserved:
                self._reserved = bag_faults.grow_reserve(
                    self._path, max(self._reserve_need, 2 * self._reserved), self._reserved)
            self._sync_chunk()

    def write(self, topic: str, t_ns: int, data: bytes | bytearray | memoryview) -> None:
        """Write one message as raw CDR bytes.

        Args:
            topic: A topic registered with `add_topic`.
            t_ns: Log (receive) time, integer ns >= 0.
            data: The serialized CDR message (e.g. from a raw rclpy subscription).

        Raises:
            BagError: Closed bag, unknown topic, bad time or data.
            BagWriteError: Writing failed (see the module docstring).

        """
        if self._failed is not None:
            return
        self._check_open()
        if topic not in self._topics:
            raise BagError(f'{self._path}: topic {topic} was not added (call add_topic)')
        if isinstance(t_ns, bool) or not isinstance(t_ns, (int, np.integer)) or t_ns < 0:
            raise BagError(f'{self._path}: invalid t_ns={t_ns!r} on {topic}: allowed '
                           'integer >= 0')
        if not isinstance(data, (bytes, bytearray, memoryview)):
            raise BagError(f'{self._path}: data on {topic} must be bytes, got '
                           f'{type(data).__name__}')
        t_ns = int(t_ns)
        with self._io():
            if not self._info_written:
                self._write_run_info(t_ns)
            self._put(topic, t_ns, bytes(data))

    def write_msg(self, topic: str, t_ns: int, msg: Any) -> None:
        """Serialize a rosbags message object with the typestore and `write` it."""
        if self._failed is not None:
            return
        self._check_open()
        known = self._topics.get(topic)
        if known is None:
            raise BagError(f'{self._path}: topic {topic} was not added (call add_topic)')
        self.write(topic, t_ns, self._typestore.serialize_cdr(msg, known.msgtype))

    def flush(self) -> None:
        """Write the pending chunk out and flush the file (no-op when nothing pends).

        Raises:
            BagError: Closed bag.
            BagWriteError: Writing failed (see the module docstring).

        """
        if self._failed is not None:
            return
        self._check_open()
        if self._written > self._flushed:
            with self._io():
                self._flush()

    def update_run_info(self, extra: Mapping[str, Any]) -> None:
        """Merge `extra` into the run description that metadata.yaml gets at close.

        The /swarm/run_info message, written with the first message, keeps what was known
        then; a recorder adds what it learns later (e.g. the simulator's seed).

        After a failure it still merges `extra` into the failed bag's metadata.yaml (best
        effort, quietly), keeping ``completeness.ended`` at ``write failed: <reason>``: so
        a recorder's completeness record reaches the bag that failed too.

        Raises:
            BagError: Closed bag, or the result is not JSON-serialisable.

        """
        if self._failed is not None:
            if isinstance(extra, Mapping):
                try:
                    self._failure_info(extra)
                    write_metadata_yaml(self._path, self._rosbag2_metadata(*self._on_disk))
                except (BagError, OSError):
                    pass
            return
        self._check_open()
        if not isinstance(extra, Mapping):
            raise BagError(f'{self._path}: update_run_info needs a dict, got '
                           f'{type(extra).__name__}')
        info = json.loads(self._info_json)
        info.update(extra)
        self._info_json = encode_run_info(info)

    def close(self) -> None:
        """Write the last chunk, the metadata, the MCAP summary and metadata.yaml; idempotent.

        Raises:
            BagWriteError: If writing fails (see the module docstring: the bag keeps its
                complete chunks and gets a metadata.yaml saying why it ended).
            BagError: Another failure (the bag then reads like one of a killed writer).

        """
        if self._closed:
            return
        bag_faults.release_reserve(self._path)  # its room is for the summary and metadata
        with self._io():
            if not self._info_written:
                self._write_run_info(0)
            self._flush()
        self._closed = True
        try:
            metadata = self._rosbag2_metadata()
            self._mcap.add_metadata('rosbag2', {'serialized_metadata': dump_yaml(metadata)})
            self._mcap.finish()
            self._file.flush()
            self._file_end = self._file.tell()  # a finished file: nothing to cut back
            self._file.close()
            write_metadata_yaml(self._path, metadata)
        except OSError as err:
            self._fail(err)
        except Exception as err:  # noqa: BLE001 (mcap errors)
            raise BagError(f'{self._path}: closing the bag failed: {err}') from None
        finally:
            self._file.close()

    def __enter__(self) -> BagWriter:
        """Return self (the bag is already open)."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Close the bag, also after an exception (keeping what was written)."""
        self.close()

    # -- internals -----------------------------------------------------------------------

    def _check_open(self) -> None:
        if self._closed:
            raise BagError(f'{self._path}: the bag is closed')

    @contextlib.contextmanager
    def _io(self) -> Iterator[None]:
        """Turn an OSError of the block into the writer's one `BagWriteError`."""
        try:
            yield
        except OSError as err:
            self._fail(err)

    def _fail(self, err: OSError) -> NoReturn:
        """Close the failed writer; keep its complete chunks; say why in metadata.yaml."""
        self._failed = reason = str(err)
        self._closed = True
        try:
            self._file.close()  # its buffered rest fails again; the descriptor is closed
        except OSError:
            pass
        mcap = self._path / self._mcap_name
        counts, t_min, t_max = self._on_disk
        kept = sum(counts.values())
        try:
            if mcap.stat().st_size > self._file_end:  # back to its last complete chunk
                os.truncate(mcap, self._file_end)
        except OSError as cut_err:
            reason_cut = f'; cutting the .mcap back to its last chunk failed: {cut_err}'
        else:
            reason_cut = ''
        bag_faults.release_reserve(self._path)
        self._failure_info({})
        try:
            write_metadata_yaml(self._path, self._rosbag2_metadata(counts, t_min, t_max))
            meta = 'metadata.yaml says why'
        except OSError as meta_err:
            meta = f'metadata.yaml could not be written either ({meta_err})'
        raise BagWriteError(
            f'{self._path}: writing the bag failed ({reason}); recording stopped. It keeps '
            f'the {kept} messages of its complete chunks' + (
                '' if t_min is None else f' (the first {(t_max - t_min) * 1e-9:.3f} s of '
                'log time)')
            + f'{reason_cut}; {meta}') from None

    def _failure_info(self, extra: Mapping[str, Any]) -> None:
        """Merge `extra` into the run description; completeness says the write failed."""
        info = json.loads(self._info_json)
        info.update(extra)
        before = info.get('completeness')
        info['completeness'] = {'final_step': None, 'expected_steps': None, 'missed': {},
                                **(before if isinstance(before, dict) else {}),
                                'ended': f'write failed: {self._failed}'}
        self._info_json = encode_run_info(info)

    def _write_run_info(self, t_ns: int) -> None:
        self._info_written = True
        msg = self._typestore.types[RUN_INFO_TYPE](data=self._info_json)
        self._put(RUN_INFO_TOPIC, t_ns, self._typestore.serialize_cdr(msg, RUN_INFO_TYPE))
        self._flush()

    def _put(self, topic: str, t_ns: int, data: bytes) -> None:
        self._mcap.add_message(channel_id=self._topics[topic].channel_id, log_time=t_ns,
                               data=data, publish_time=t_ns)
        self._written += 1
        self._counts[topic] += 1
        self._t_min = t_ns if self._t_min is None else min(self._t_min, t_ns)
        self._t_max = max(self._t_max, t_ns)
        if self._chunk_t0 is None:
            self._chunk_t0 = t_ns
        if not self._sync_chunk() and self._chunk_period_ns and \
                t_ns - self._chunk_t0 >= self._chunk_period_ns:
            self._flush()

    def _sync_chunk(self) -> bool:
        """Flush the file if the MCAP writer finished a chunk (past chunk_size) itself.

        The writer keeps the chunk in progress in memory and writes to the file only when
        it finishes one, so a longer file means every message so far is in a chunk.
        """
        if self._file.tell() == self._file_end:
            return False
        self._flush()
        return True

    def _flush(self) -> None:
        self._mcap.flush()
        self._file_end = self._file.tell()
        self._flushed = self._written
        self._chunk_t0 = None
        self._on_disk = (dict(self._counts), self._t_min, self._t_max)

    def _rosbag2_metadata(self, counts: Mapping[str, int] | None = None,
                          t_min: int | None = None, t_max: int = 0) -> dict[str, Any]:
        """Return the bag's rosbag2 metadata (version 9), as metadata.yaml holds it.

        Of every message written, or (after a failure) of those `counts` on disk.
        """
        if counts is None:
            counts, t_min, t_max = self._counts, self._t_min, self._t_max
        entries = [topic_entry(name, topic.msgtype, topic.qos_profiles, topic.type_hash,
                               counts.get(name, 0))
                   for name, topic in self._topics.items()]
        return rosbag2_metadata(entries, file_name=self._mcap_name,
                                run_info_json=self._info_json, t_min=t_min, t_max=t_max)
