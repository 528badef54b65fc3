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

"""Write and read the swarm's rosbag2 (MCAP) bags, with rosbags and mcap; no rclpy.

Bag layout (format ``swarm_clf.bag_format`` = "1")
-------------------------------------------------
A bag is a rosbag2 directory ``<name>/`` holding ``metadata.yaml`` (rosbag2 version 9)
and one MCAP file ``<name>.mcap`` (profile ros2, uncompressed chunks, CDR messages).

- ``/swarm/run_info`` (std_msgs/msg/String): exactly one message, the first of the
  bag, whose ``data`` is the run description as JSON (see below). It is written with
  the log time of the first recorded message (or ``start_time_ns``) and its chunk is
  flushed to disk at once, so the run description survives a killed writer.
- ``/<prefix>_<i>/pose`` (geometry_msgs/msg/PoseStamped), ``/<prefix>_<i>/mode``
  (std_msgs/msg/Bool), ``/swarm/switching_string``, ``/swarm/metrics``, ``/clock``:
  whatever the recorder subscribed to (names in swarm_ros.topics), written
  as the raw CDR bytes received. The log time is the recorder's choice: metrics_node uses
  the header stamp (simulated time in lockstep), so replay follows the recorded timing.
  A JSON ``/swarm/simulator_info`` (std_msgs/String) is read into
  ``RunData.run_info['simulator']``.
- ``metadata.yaml`` ``custom_data``: ``swarm_clf.run`` = the same run description JSON,
  ``swarm_clf.bag_format`` = "1". It is only written by `BagWriter.close` (or when
  writing failed, see below). ``metadata.yaml.reserve``: disk space held for it while
  the bag is open (random bytes; deleted when metadata.yaml is written).

The run description (``run_info``) is a JSON object chosen by the recorder. The reader
uses these keys when present: ``num_robots`` (int), ``robot_prefix`` (str, default
"robot"), ``strategy`` (str; else the strategy of the first recorded decision),
``seed`` (int), ``parameters`` (the ``SwarmParams.to_dict()`` mapping; ``params`` is
accepted too), ``duration`` [s], ``timing`` ("lockstep" or "realtime") and
``completeness`` (the recorder's account of what it missed, see
`swarm_analysis.bag_faults`); other keys are kept as they are. metadata.yaml may
hold keys the /swarm/run_info message lacks (what the recorder learnt after its first
message); a key of the message that metadata.yaml lacks, or holds with another value, is
warned about.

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
progress; `read_run` recovers such a bag record by record with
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
import re
from typing import Any, Callable, Iterable, Iterator, Mapping, NoReturn

from mcap.writer import CompressionType, LIBRARY_IDENTIFIER, Writer
import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.typesys import get_types_from_msg, get_typestore, Stores
from swarm_analysis import bag_faults
from swarm_analysis.bag_faults import BagStatus, LostChunk
from swarm_core.geometry import poses_from_fields
from swarm_core.params import SwarmClfError
from swarm_core.pose_sets import Offer, PoseCollector
from swarm_ros import topics
from swarm_ros.batched import pose_array_rows
from swarm_ros.cdr import POSE_ROW_DECODERS
import yaml

__all__ = [
    'BAG_FORMAT',
    'BagError',
    'BagStatus',
    'BagWriteError',
    'BagWriter',
    'CUSTOM_DATA_KEY',
    'DEFAULT_CHUNK_BYTES',
    'DEFAULT_CHUNK_PERIOD_NS',
    'FORMAT_KEY',
    'MetricsSeries',
    'RUN_INFO_TOPIC',
    'RUN_INFO_TYPE',
    'RawMessage',
    'METRIC_FLOAT_FIELDS',
    'RunData',
    'SwitchingSeries',
    'encode_run_info',
    'interface_msg_dir',
    'iter_bag_topics',
    'iter_raw_messages',
    'make_typestore',
    'read_run',
    'run_info_value',
]

#: Topic of the run description (one std_msgs/String, JSON, the first message of a bag).
RUN_INFO_TOPIC = '/swarm/run_info'
RUN_INFO_TYPE = 'std_msgs/msg/String'
#: metadata.yaml custom_data key holding the run description JSON.
CUSTOM_DATA_KEY = 'swarm_clf.run'
#: metadata.yaml custom_data key holding the bag layout version.
FORMAT_KEY = 'swarm_clf.bag_format'
BAG_FORMAT = '1'
#: A pending chunk is written out once it holds this many bytes ...
DEFAULT_CHUNK_BYTES = 256 * 1024
#: ... or once it spans this much log time [ns].
DEFAULT_CHUNK_PERIOD_NS = 1_000_000_000

_ROSBAG2_VERSION = 9
_ROS_DISTRO = 'jazzy'
_SERIALIZATION_FORMAT = 'cdr'
_LIBRARY = f'swarm_analysis.bag_io; {LIBRARY_IDENTIFIER}'
_YAML_WIDTH = 1 << 20  # no folding: the run description JSON stays on one line
#: Disk space held for metadata.yaml: this much, plus per topic twice its entry.
_RESERVE_BASE = 64 * 1024
_RESERVE_PER_TOPIC = 320

_INTERFACE_PACKAGE = 'swarm_interfaces'
_INTERFACE_TYPES = (topics.SWITCHING_STRING_TYPE, topics.METRICS_TYPE, topics.MODES_TYPE)
_POSE_TOPIC_RE = re.compile(
    r'^((?:/[A-Za-z][A-Za-z0-9_]*)*)/([A-Za-z][A-Za-z0-9_]*?)_(\d+)/pose$')


class BagError(SwarmClfError):
    """A bag is missing, empty, foreign, unreadable, or a writer was misused.

    The message names the bag path and what is wrong with it.
    """

    def __init__(self, message: str) -> None:
        """Build the error from its message."""
        super().__init__(message)


class BagWriteError(BagError):
    """Writing a bag failed (an OSError such as ENOSPC); raised once, then the writer is failed.

    The message names the bag, the OS error, and what the bag still holds.
    """


# -- type store -------------------------------------------------------------------------


def interface_msg_dir() -> Path:
    """Return the folder holding swarm_interfaces' .msg files.

    The installed share folder (ament_index) when the package is installed, else the
    source tree next to this package (``src/swarm_interfaces/msg``).

    Raises:
        BagError: If neither exists.

    """
    candidates = []
    try:
        from ament_index_python.packages import get_package_share_directory
        candidates.append(Path(get_package_share_directory(_INTERFACE_PACKAGE)) / 'msg')
    except Exception:  # noqa: BLE001 (not installed, or no ament_index: use the source)
        pass
    candidates.append(Path(__file__).resolve().parent.parent.parent / _INTERFACE_PACKAGE
                      / 'msg')
    for folder in candidates:
        if all((folder / f'{name.rsplit("/", 1)[1]}.msg').is_file()
               for name in _INTERFACE_TYPES):
            return folder
    raise BagError('cannot find the swarm_interfaces .msg files in '
                   + ' or '.join(str(c) for c in candidates))


def make_typestore() -> Any:
    """Return a rosbags Typestore: ROS 2 Jazzy plus the swarm_interfaces messages.

    Returns:
        A new ``rosbags.typesys.store.Typestore`` (callers may register more types).

    Raises:
        BagError: If the swarm_interfaces .msg files cannot be found.

    """
    store = get_typestore(Stores.ROS2_JAZZY)
    folder = interface_msg_dir()
    types: dict[str, Any] = {}
    for name in _INTERFACE_TYPES:
        text = (folder / f'{name.rsplit("/", 1)[1]}.msg').read_text(encoding='utf-8')
        types.update(get_types_from_msg(text, name))
    store.register(types)
    return store


@functools.lru_cache(maxsize=1)
def _writer_typestore() -> Any:
    """Return the typestore writers share (parsing the .msg files costs 0.1 s a run)."""
    return make_typestore()


def encode_run_info(run_info: Mapping[str, Any]) -> str:
    """Return the run description as compact, valid JSON.

    Args:
        run_info: JSON-serialisable mapping with string keys (no NaN or inf).

    Raises:
        BagError: If it is not a mapping or not JSON-serialisable.

    """
    if not isinstance(run_info, Mapping):
        raise BagError(f'run_info must be a dict, got {type(run_info).__name__}')
    try:
        return json.dumps(dict(run_info), allow_nan=False, sort_keys=True,
                          separators=(',', ':'))
    except (TypeError, ValueError) as err:
        raise BagError(f'run_info is not JSON-serialisable: {err}') from None


# -- writing ----------------------------------------------------------------------------


class _PlainDumper(yaml.SafeDumper):
    """A SafeDumper that writes a repeated object out again instead of an alias."""

    def ignore_aliases(self, data: Any) -> bool:
        """Return True: no anchors and aliases (``&id001``) in a bag's metadata."""
        return True


def _open_new(path: Path) -> Any:
    """Return a new file opened for binary writing (tests replace it by a full disk)."""
    return path.open('xb')


def _dump_yaml(value: Any) -> str:
    """Return `value` as block-style YAML, keys in insertion order, one line per value."""
    return yaml.dump(value, Dumper=_PlainDumper, sort_keys=False, default_flow_style=False,
                     allow_unicode=True, width=_YAML_WIDTH)


def _parse_qos_profiles(topic: str, text: str) -> list[dict[str, Any]]:
    """Return the QoS profiles of a rosbag2 ``offered_qos_profiles`` YAML string.

    Args:
        topic: Topic name, for the error message.
        text: A YAML sequence of QoS mappings (rosbag2 version 9 layout); '' for none.

    Raises:
        BagError: If it is not a string holding a YAML list of mappings.

    """
    if not isinstance(text, str):
        raise BagError(f'offered_qos_profiles of {topic} must be a YAML string, got '
                       f'{type(text).__name__}')
    try:
        value = yaml.safe_load(text) if text.strip() else []
    except yaml.YAMLError as err:
        raise BagError(f'offered_qos_profiles of {topic} is not YAML: {err}') from None
    if value is None:
        value = []
    if not isinstance(value, list) or not all(isinstance(p, dict) for p in value):
        raise BagError(f'offered_qos_profiles of {topic} must be a YAML list of QoS '
                       f'mappings, got {text!r}')
    return value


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
            qos = _parse_qos_profiles(topic, offered_qos_profiles)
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
                topic=topic, message_encoding=_SERIALIZATION_FORMAT, schema_id=schema_id,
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
                    self._write_metadata_yaml(self._rosbag2_metadata(*self._on_disk))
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
            self._mcap.add_metadata('rosbag2', {'serialized_metadata': _dump_yaml(metadata)})
            self._mcap.finish()
            self._file.flush()
            self._file_end = self._file.tell()  # a finished file: nothing to cut back
            self._file.close()
            self._write_metadata_yaml(metadata)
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
            self._write_metadata_yaml(self._rosbag2_metadata(counts, t_min, t_max))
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

    def _write_metadata_yaml(self, metadata: dict[str, Any]) -> None:
        tmp = self._path / 'metadata.yaml.tmp'
        tmp.write_text(_dump_yaml({'rosbag2_bagfile_information': metadata}),
                       encoding='utf-8')
        tmp.replace(self._path / 'metadata.yaml')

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
        start = 0 if t_min is None else t_min
        duration = {'nanoseconds': t_max - start}
        starting_time = {'nanoseconds_since_epoch': start}
        total = sum(counts.values())
        return {
            'version': _ROSBAG2_VERSION,
            'storage_identifier': 'mcap',
            'duration': duration,
            'starting_time': starting_time,
            'message_count': total,
            'topics_with_message_count': [
                {'topic_metadata': {'name': name,
                                    'type': topic.msgtype,
                                    'serialization_format': _SERIALIZATION_FORMAT,
                                    'offered_qos_profiles': topic.qos_profiles,
                                    'type_description_hash': topic.type_hash},
                 'message_count': counts.get(name, 0)}
                for name, topic in self._topics.items()],
            'compression_format': '',
            'compression_mode': '',
            'relative_file_paths': [self._mcap_name],
            'files': [{'path': self._mcap_name, 'starting_time': starting_time,
                       'duration': duration, 'message_count': total}],
            'custom_data': {CUSTOM_DATA_KEY: self._info_json, FORMAT_KEY: BAG_FORMAT},
            'ros_distro': _ROS_DISTRO,
        }


# -- reading: raw messages --------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class RawMessage:
    """One recorded message: topic, type, log time [ns] and raw CDR bytes."""

    topic: str
    msgtype: str
    t_ns: int
    data: bytes


@dataclasses.dataclass(frozen=True)
class _Source:
    """Where messages come from: the reader that worked and what to warn about."""

    kind: str
    complete: bool
    warnings: tuple[str, ...]
    custom_data: Mapping[str, str]
    messages: list[RawMessage]
    deserialize: Callable[[bytes, str], Any]
    damage: tuple[str, ...]
    lost: tuple[LostChunk, ...]


def _natural_key(path: Path) -> list[Any]:
    return [int(tok) if tok.isdigit() else tok for tok in re.split(r'(\d+)', path.name)]


def _mcap_files(bag: Path) -> list[Path]:
    return sorted((p for p in bag.glob('*.mcap') if p.is_file()), key=_natural_key)


def _custom_data(bag: Path) -> tuple[dict[str, str], str | None]:
    """Return (custom_data, problem) of a bag directory's metadata.yaml."""
    meta = bag / 'metadata.yaml'
    try:
        doc = yaml.safe_load(meta.read_text(encoding='utf-8'))
        info = doc['rosbag2_bagfile_information']
        custom = info.get('custom_data') or {}
        return {str(k): str(v) for k, v in custom.items()}, None
    except Exception as err:  # noqa: BLE001
        return {}, f'cannot read {meta}: {err}'


def _read_with_rosbags(paths: list[Path]) -> tuple[list[RawMessage], Callable]:
    with AnyReader(paths) as reader:
        msgs = [RawMessage(conn.topic, conn.msgtype, int(t_ns), bytes(raw))
                for conn, t_ns, raw in reader.messages()]
        store = reader.typestore
    return msgs, store.deserialize_cdr


def _read_with_scan(path: Path) -> tuple[list[RawMessage], Callable, Any]:
    """Read an .mcap chunk by chunk (`bag_faults.scan_mcap`); return (messages, deser, scan)."""
    scan = bag_faults.scan_mcap(path)
    msgs = [RawMessage(*m) for m in scan.messages]
    # Decode with the definitions stored in the file; fall back to the local ones.
    store = get_typestore(Stores.EMPTY)
    try:
        types: dict[str, Any] = {}
        for schema in scan.schemas.values():
            if schema.encoding != 'ros2msg':
                raise ValueError(f'schema encoding {schema.encoding!r}')
            types.update(get_types_from_msg(schema.data.decode('utf-8'), schema.name))
        store.register(types)
    except Exception:  # noqa: BLE001 (damaged or foreign definitions)
        store = make_typestore()
    return msgs, store.deserialize_cdr, scan


def _open_source(path: Path) -> _Source:
    """Read every message of a bag directory or .mcap file, falling back as needed."""
    if not path.exists():
        raise BagError(f'{path}: no such bag (the path does not exist)')
    if path.is_dir():
        mcaps = _mcap_files(path)
        has_meta = (path / 'metadata.yaml').is_file()
        if not has_meta and not mcaps:
            content = sorted(p.name for p in path.iterdir())
            if not content:
                raise BagError(f'{path}: empty directory, not a bag (no metadata.yaml, '
                               'no .mcap file)')
            raise BagError(f'{path}: not a bag: no metadata.yaml and no .mcap file '
                           f'(found: {", ".join(content[:8])})')
    elif path.suffix == '.mcap':
        mcaps, has_meta = [path], False
    else:
        raise BagError(f'{path}: not a bag: expected a rosbag2 directory or an .mcap file')
    warnings: list[str] = []
    custom: dict[str, str] = {}
    if has_meta:
        custom, problem = _custom_data(path)
        try:
            msgs, deser = _read_with_rosbags([path])
            return _Source('rosbag2', True, (), custom, msgs, deser, (), ())
        except Exception as err:  # noqa: BLE001 (rosbags errors, OSError, ...)
            reason = f'rosbags cannot read it ({type(err).__name__}: {err})'
            if problem:
                reason = problem
            if not mcaps:
                raise BagError(f'{path}: {reason}, and it holds no .mcap file') from None
            warnings.append(f'{path}: {reason}; reading the .mcap chunk by chunk')
    elif path.is_dir():
        warnings.append(f'{path}: metadata.yaml is missing (the writer did not close '
                        'the bag); reading the .mcap file directly')
    msgs_all: list[RawMessage] = []
    deser_all: Callable | None = None
    damage: list[str] = []
    lost_all: list[LostChunk] = []
    kind = 'mcap'
    for mcap in mcaps:
        if not has_meta:
            try:
                msgs, deser = _read_with_rosbags([mcap])
                msgs_all.extend(msgs)
                deser_all = deser_all or deser
                continue
            except Exception:  # noqa: BLE001 (no summary, or a bad chunk)
                pass
        try:
            msgs, deser, scan = _read_with_scan(mcap)
        except Exception as err:  # noqa: BLE001 (e.g. not an MCAP file at all)
            raise BagError(f'{mcap}: not a readable MCAP file '
                           f'({type(err).__name__}: {err})') from None
        msgs_all.extend(msgs)
        deser_all = deser_all or deser
        kind = kind if scan.indexed else 'mcap-stream'
        t0 = scan.start_ns or 0
        for lost in scan.lost:
            damage.append(f'{mcap.name}: {lost.describe(t0)}')
            warnings.append(f'{mcap}: {lost.describe(t0)}')
        lost_all.extend(scan.lost)
        if scan.cut or not scan.finished:
            end = max((m.t_ns for m in msgs), default=None)
            upto = '' if end is None else f' up to log time {(end - t0) * 1e-9:.3f} s'
            why = scan.cut or 'it ends before its summary and footer'
            damage.append(f'{mcap.name} is cut short ({why}): what came after log time '
                          f'{0.0 if end is None else (end - t0) * 1e-9:.3f} s is lost')
            warnings.append(
                f'{mcap}: truncated, the writer did not finish it: {why}; recovered '
                f'{len(msgs)} messages{upto} (from its complete chunks)')
    if deser_all is None:
        deser_all = make_typestore().deserialize_cdr
    msgs_all.sort(key=lambda m: m.t_ns)
    return _Source(kind, not damage, tuple(warnings), custom, msgs_all, deser_all,
                   tuple(damage), tuple(lost_all))


def iter_raw_messages(path: str | Path) -> tuple[list[RawMessage], tuple[str, ...]]:
    """Return every readable message of a bag in log-time order, and the warnings.

    Reads rosbag2 directories with rosbags; a bag without metadata.yaml or with a cut
    .mcap is read record by record up to the cut (see `read_run`).

    Args:
        path: Bag directory or .mcap file.

    Raises:
        BagError: Missing path, not a bag, unreadable file.

    """
    source = _open_source(Path(path))
    return list(source.messages), source.warnings


# -- reading: the run -------------------------------------------------------------------


@dataclasses.dataclass(frozen=True, eq=False)
class SwitchingSeries:
    """The recorded /swarm/switching_string messages, sorted by stamp.

    Attributes:
        stamps_ns: (K',) int64 header stamps, ns.
        t: (K',) float64 stamps, s.
        modes: (K', N) bool Sigma, True = mode 1.
        g: (K', N) float64 coefficients g_i (NaN where not decided).
        stale: (K', N) bool, True where robot i was stale at that decision.
        compute_time: (K',) float64 controller compute time, s.
        v: (K',) float64 V of the decision, as the controller computed it (NaN in bags
            whose SwitchingString has no V).
        v_dot: (K',) float64 V-dot of the decision, likewise.
        strategy: (K',) the strategy of each decision ('' where not recorded).

    """

    stamps_ns: np.ndarray
    t: np.ndarray
    modes: np.ndarray
    g: np.ndarray
    stale: np.ndarray
    compute_time: np.ndarray
    v: np.ndarray
    v_dot: np.ndarray
    strategy: tuple[str, ...]

    def __len__(self) -> int:
        """Return the number of decisions K'."""
        return int(self.t.shape[0])


#: Float fields of swarm_interfaces/msg/SwarmMetrics, in message order.
METRIC_FLOAT_FIELDS = ('kappa', 'delta', 'delta_tilde', 'eta', 'delta_star', 'v', 'v_dot',
                       'min_distance')


@dataclasses.dataclass(frozen=True, eq=False)
class MetricsSeries:
    """The recorded /swarm/metrics messages, sorted by stamp (one array per field).

    Attributes:
        stamps_ns: (M,) int64 header stamps, ns.
        t: (M,) float64 stamps, s.
        kappa, delta, delta_tilde, eta, delta_star, v, v_dot, min_distance: (M,) float64
            (units as in SwarmMetrics.msg).
        collisions: (M,) int64 overlapping pairs.
        num_robots: (M,) int64.
        strategy: (M,) the strategy string of each message.

    """

    stamps_ns: np.ndarray
    t: np.ndarray
    kappa: np.ndarray
    delta: np.ndarray
    delta_tilde: np.ndarray
    eta: np.ndarray
    delta_star: np.ndarray
    v: np.ndarray
    v_dot: np.ndarray
    min_distance: np.ndarray
    collisions: np.ndarray
    num_robots: np.ndarray
    strategy: tuple[str, ...]

    def __len__(self) -> int:
        """Return the number of metrics messages M."""
        return int(self.t.shape[0])


@dataclasses.dataclass(frozen=True, eq=False)
class RunData:
    """Everything `read_run` recovered from one bag.

    Attributes:
        path: The bag read.
        run_info: The run description (empty dict if none was found).
        num_robots: N (from run_info, else from the pose topics).
        robot_prefix: Robot namespace prefix used to find the per-robot topics.
        namespace: ROS namespace of the graph ('/' or e.g. '/lab1'): the run
            description's, else the one of the pose topics.
        pose_stamps_ns: (K,) int64 stamps at which every robot has a pose, sorted.
        t: (K,) float64 the same stamps, s.
        poses: (K, N, 3) float64 [x, y, theta] (theta from the quaternion, wrapped).
        switching: The /swarm/switching_string series.
        metrics: The /swarm/metrics series.
        mode_counts: Robot index -> number of /<prefix>_<i>/mode messages.
        topic_counts: Topic -> number of messages read.
        source: 'rosbag2' (complete bag), 'mcap' (.mcap read through its summary,
            chunk by chunk: without metadata.yaml, or where rosbags failed) or
            'mcap-stream' (record by record: a file without summary, e.g. cut).
        complete: False if part of the bag could not be read (see `damage`).
        warnings: One line per problem found (missing metadata, truncation, incomplete
            stamps, ...); empty for a clean bag.
        completeness: The recorder's completeness record (``run_info["completeness"]``,
            see `bag_faults`), or None if the bag has none.
        damage: What was lost on reading, one phrase each: lost chunks (with their
            time ranges), a cut file, topics of the wrong type.
        lost_chunks: The chunks that could not be read.

    """

    path: Path
    run_info: dict[str, Any]
    num_robots: int
    robot_prefix: str
    namespace: str
    pose_stamps_ns: np.ndarray
    t: np.ndarray
    poses: np.ndarray
    switching: SwitchingSeries
    metrics: MetricsSeries
    mode_counts: dict[int, int]
    topic_counts: dict[str, int]
    source: str
    complete: bool
    warnings: tuple[str, ...]
    completeness: dict[str, Any] | None = None
    damage: tuple[str, ...] = ()
    lost_chunks: tuple[LostChunk, ...] = ()

    @property
    def status(self) -> BagStatus:
        """Return whether the bag holds the whole run, and what it misses (`bag_faults`).

        ``status.complete`` is False for a bag with missed steps, lost chunks, a cut
        file, a topic of the wrong type or no sample; ``status.state`` is 'unknown' for
        a sound bag without a completeness record; ``status.describe()`` is one line.
        """
        samples = len(self.metrics) or int(self.poses.shape[0])
        return bag_faults.bag_status(self.completeness, self.damage, samples)

    @property
    def strategy(self) -> str:
        """Return the strategy of run_info, else of the first decision or metrics, else ''."""
        value = self.run_info.get('strategy')
        if isinstance(value, str):
            return value
        for recorded in (self.switching.strategy, self.metrics.strategy):
            if recorded and recorded[0]:
                return recorded[0]
        return ''

    @property
    def seed(self) -> int | None:
        """Return the run's random seed: run_info, else the simulator's description, or None."""
        value = run_info_value(self.run_info, 'seed')
        return value if isinstance(value, int) and not isinstance(value, bool) else None


def _stamp_ns(header: Any) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def _pose_topic_indices(topic_types: Mapping[str, str], prefix: str,
                        namespace: str) -> dict[str, int]:
    out = {}
    for topic, msgtype in topic_types.items():
        match = _POSE_TOPIC_RE.match(topic)
        if match and (match.group(1) or '/') == namespace and match.group(2) == prefix:
            out[topic] = int(match.group(3))
    return out


def _guess(topic_types: Mapping[str, str], group: int) -> str | None:
    """Return the one namespace (group 1) or prefix (group 2) of the pose topics, or None."""
    found = {m.group(group) or '/' for t in topic_types if (m := _POSE_TOPIC_RE.match(t))}
    return found.pop() if len(found) == 1 else None


def _namespace(run_info: Mapping[str, Any], topic_types: Mapping[str, str]) -> str:
    """Return the graph's namespace: the run description's, else the pose topics', else /."""
    recorded = run_info.get('namespace')
    if isinstance(recorded, str):
        try:
            return topics.check_namespace(recorded)
        except ValueError:
            pass
    return _guess(topic_types, 1) or '/'


def _parse_run_info(custom: Mapping[str, str], msgs: list[RawMessage],
                    deser: Callable, warnings: list[str], path: Path) -> dict[str, Any]:
    from_meta = None
    if CUSTOM_DATA_KEY in custom:
        try:
            from_meta = json.loads(custom[CUSTOM_DATA_KEY])
        except ValueError as err:
            warnings.append(f'{path}: custom_data {CUSTOM_DATA_KEY} is not JSON ({err})')
    from_topic = None
    infos = [m for m in msgs if m.topic == RUN_INFO_TOPIC]
    if infos:
        try:
            from_topic = json.loads(deser(infos[0].data, RUN_INFO_TYPE).data)
        except Exception as err:  # noqa: BLE001
            warnings.append(f'{path}: {RUN_INFO_TOPIC} is not a JSON String ({err})')
    if isinstance(from_meta, dict) and isinstance(from_topic, dict):
        # metadata.yaml may add what the recorder learnt after the first message.
        conflicts = sorted(k for k in from_topic if k in from_meta
                           and from_meta[k] != from_topic[k])
        missing = sorted(k for k in from_topic if k not in from_meta)
        if conflicts or missing:
            warnings.append(f'{path}: metadata custom_data and {RUN_INFO_TOPIC} disagree '
                            f'on {", ".join(conflicts + missing)}; using metadata.yaml')
    info = from_meta if from_meta is not None else from_topic
    if info is None:
        warnings.append(f'{path}: no run description ({RUN_INFO_TOPIC} and custom_data '
                        f'{CUSTOM_DATA_KEY} missing)')
        return {}
    if not isinstance(info, dict):
        warnings.append(f'{path}: the run description is not a JSON object; ignored')
        return {}
    return info


def _simulator_info(msgs: list[RawMessage], deser: Callable,
                    topic: str) -> dict[str, Any] | None:
    for m in msgs:
        if m.topic == topic:
            try:
                info = json.loads(deser(m.data, m.msgtype).data)
            except Exception:  # noqa: BLE001 (not JSON: not ours)
                return None
            return info if isinstance(info, dict) else None
    return None


def run_info_value(run_info: Mapping[str, Any], key: str, default: Any = None) -> Any:
    """Return run_info[key], else run_info['simulator'][key], else `default`.

    Args:
        run_info: A run description as in `RunData.run_info`.
        key: Key to look up, e.g. 'num_robots', 'seed', 'robot_prefix'.
        default: Returned when neither holds the key.

    """
    if key in run_info and run_info[key] is not None:
        return run_info[key]
    sim = run_info.get('simulator')
    if isinstance(sim, Mapping) and sim.get(key) is not None:
        return sim[key]
    return default


def _empty_switching(n: int) -> SwitchingSeries:
    return SwitchingSeries(np.zeros(0, np.int64), np.zeros(0), np.zeros((0, n), bool),
                           np.zeros((0, n)), np.zeros((0, n), bool), np.zeros(0),
                           np.zeros(0), np.zeros(0), ())


def _switching_series(msgs: list[RawMessage], deser: Callable, n: int,
                      warnings: list[str], path: Path) -> SwitchingSeries:
    rows = []
    bad = 0
    for m in msgs:
        try:
            msg = deser(m.data, m.msgtype)
        except Exception:  # noqa: BLE001
            bad += 1
            continue
        modes = np.asarray(msg.modes, dtype=bool)
        g = np.asarray(msg.g, dtype=np.float64)
        if modes.shape != (n,) or g.shape not in ((n,), (0,)):
            bad += 1
            continue
        stale = np.zeros(n, dtype=bool)
        idx = np.asarray(msg.stale, dtype=np.int64)
        stale[idx[(idx >= 0) & (idx < n)]] = True
        rows.append((_stamp_ns(msg.header), modes,
                     g if g.size else np.full(n, np.nan), stale, float(msg.compute_time),
                     float(getattr(msg, 'v', np.nan)), float(getattr(msg, 'v_dot', np.nan)),
                     str(getattr(msg, 'strategy', ''))))
    if bad:
        warnings.append(f'{path}: {bad} {topics.SWITCHING_STRING_TOPIC} messages were '
                        f'undecodable or not of length N={n}; left out')
    if not rows:
        return _empty_switching(n)
    rows.sort(key=lambda r: r[0])
    stamps = np.array([r[0] for r in rows], dtype=np.int64)
    return SwitchingSeries(stamps, stamps * 1e-9, np.array([r[1] for r in rows]),
                           np.array([r[2] for r in rows]), np.array([r[3] for r in rows]),
                           np.array([r[4] for r in rows]), np.array([r[5] for r in rows]),
                           np.array([r[6] for r in rows]), tuple(r[7] for r in rows))


def _metrics_series(msgs: list[RawMessage], deser: Callable, warnings: list[str],
                    path: Path) -> MetricsSeries:
    rows = []
    bad = 0
    for m in msgs:
        try:
            rows.append(deser(m.data, m.msgtype))
        except Exception:  # noqa: BLE001
            bad += 1
    if bad:
        warnings.append(f'{path}: {bad} {topics.METRICS_TOPIC} messages were undecodable')
    rows.sort(key=lambda msg: _stamp_ns(msg.header))
    stamps = np.array([_stamp_ns(msg.header) for msg in rows], dtype=np.int64)
    fields = {name: np.array([float(getattr(msg, name)) for msg in rows], dtype=np.float64)
              for name in METRIC_FLOAT_FIELDS}
    return MetricsSeries(
        stamps_ns=stamps, t=stamps * 1e-9, **fields,
        collisions=np.array([int(msg.collisions) for msg in rows], dtype=np.int64),
        num_robots=np.array([int(msg.num_robots) for msg in rows], dtype=np.int64),
        strategy=tuple(str(msg.strategy) for msg in rows))


def _poses(msgs_by_robot: dict[int, list[RawMessage]], frames: list[RawMessage], n: int,
           warnings: list[str], path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Join the recorded poses into the stamps at which all N robots have one.

    Each message is decoded by the graph's one pose decoder (or, when the bag holds pose
    frames, /swarm/poses, each frame by the batched decoder) and joined by its one
    pose-set join (`PoseCollector`, offered in stamp order, waiting for every robot).
    """
    offers = []
    bad = 0
    invalid = 0
    for m in frames:
        try:
            stamp, rows, robots = pose_array_rows(m.data, n)
        except ValueError:
            bad += 1
            continue
        invalid += n - robots.size
        offers += [(stamp, int(i), row) for i, row in zip(robots, rows)]
    for index, msgs in ({} if frames else msgs_by_robot).items():
        for m in msgs:
            try:
                stamp, row = POSE_ROW_DECODERS[m.msgtype](m.data)
            except ValueError as err:
                if str(err).startswith(('not a CDR', 'truncated CDR')):
                    bad += 1
                else:
                    invalid += 1
                continue
            offers.append((stamp, index, row))
    offers.sort(key=lambda offer: (offer[0], offer[1]))
    # No clock offline: a set closes when complete or superseded, the last one at the end.
    collector = PoseCollector(n, timeout=0.0, max_ahead_ns=2**62, skip_absent=False)
    sets = []
    duplicates = 0
    for stamp, index, row in offers:
        fate, closed = collector.offer(index, stamp, row, 0.0)
        sets += closed
        if fate is not Offer.ACCEPTED:
            duplicates += 1
    final = collector.poll(1.0)
    if final is not None:
        sets.append(final)
    if bad:
        warnings.append(f'{path}: {bad} pose messages were undecodable; left out')
    if invalid:
        warnings.append(f'{path}: {invalid} pose messages with a non-finite field or a '
                        'non-unit quaternion were left out (the controller rejects them)')
    if duplicates:
        warnings.append(f'{path}: {duplicates} duplicate pose messages (same robot and '
                        'stamp) were ignored')
    complete = [s for s in sets if s.present.size == n]
    incomplete = len(sets) - len(complete)
    if incomplete:
        warnings.append(f'{path}: {incomplete} of {len(sets)} pose stamps are incomplete '
                        f'(not all {n} robots have a pose) and were left out')
    stamps = np.array([s.stamp_ns for s in complete], dtype=np.int64)
    if not complete:
        return stamps, np.zeros((0, n, 3))
    return stamps, poses_from_fields(np.stack([s.rows for s in complete]))


def read_run(path: str | Path) -> RunData:
    """Read one run's bag into arrays.

    A complete rosbag2 bag is read with rosbags' AnyReader. Without metadata.yaml, or
    where rosbags fails, the .mcap file is read chunk by chunk with the mcap library
    (`bag_faults.scan_mcap`): a chunk failing its CRC check is skipped alone, a cut
    file is read up to the cut, and the message definitions stored in the file decode
    it. A topic of the wrong type (e.g. /swarm/metrics as a String) is left out. Every
    such fallback, loss, and every incomplete or undecodable part, adds a line to
    ``RunData.warnings``; what was lost is in ``RunData.damage``, and
    ``RunData.status`` says whether the bag holds the whole run.

    Args:
        path: Bag directory (or its .mcap file).

    Returns:
        The run (see `RunData`).

    Raises:
        BagError: The path is missing, empty, not a bag, holds no message, or is a
            foreign bag (neither /swarm/* topics nor /<prefix>_<i>/pose topics).

    """
    path = Path(path)
    source = _open_source(path)
    warnings = list(source.warnings)
    msgs = source.messages
    lost = '' if source.complete else f' ({"; ".join(source.damage)})'
    if not msgs:
        raise BagError(f'{path}: the bag holds no messages{lost}')
    if all(m.topic == RUN_INFO_TOPIC for m in msgs):
        raise BagError(f'{path}: the bag holds no messages besides its run '
                       f'description{lost}')
    topic_types: dict[str, str] = {}
    topic_counts: dict[str, int] = {}
    for m in msgs:
        topic_types.setdefault(m.topic, m.msgtype)
        topic_counts[m.topic] = topic_counts.get(m.topic, 0) + 1
    run_info = _parse_run_info(source.custom_data, msgs, source.deserialize, warnings, path)
    namespace = _namespace(run_info, topic_types)
    names = {name: topics.qualify(name, namespace) for name in (
        topics.SIMULATOR_INFO_TOPIC, topics.SWITCHING_STRING_TOPIC, topics.METRICS_TOPIC)}
    sim_info = _simulator_info(msgs, source.deserialize, names[topics.SIMULATOR_INFO_TOPIC])
    if sim_info is not None:
        run_info.setdefault('simulator', sim_info)
    prefix = run_info_value(run_info, 'robot_prefix')
    if not isinstance(prefix, str) or not prefix:
        prefix = topics.DEFAULT_PREFIX
        if not _pose_topic_indices(topic_types, prefix, namespace):
            prefix = _guess(topic_types, 2) or prefix
    pose_topics = _pose_topic_indices(topic_types, prefix, namespace)
    msgs, mistyped = bag_faults.drop_mistyped(
        msgs, _expected_types(names, pose_topics, namespace), warnings, path)
    damage = list(source.damage) + mistyped
    swarm_topics = [t for t in topic_types
                    if t.startswith(topics.qualify('swarm/', namespace))]
    if not swarm_topics and not pose_topics:
        shown = ', '.join(sorted(topic_types)[:8])
        raise BagError(f'{path}: not a swarm_clf bag: no {topics.qualify("swarm", namespace)}'
                       f'/* topic and no {topics.qualify(prefix, namespace)}_<i>/pose topic '
                       f'(it holds: {shown})')
    n = run_info_value(run_info, 'num_robots')
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        if run_info:
            warnings.append(f'{path}: run description has no valid num_robots; N comes '
                            'from the pose topics')
        n = max(pose_topics.values()) + 1 if pose_topics else 0
        if not n:
            sw = [m for m in msgs if m.topic == names[topics.SWITCHING_STRING_TOPIC]]
            if sw:
                n = len(source.deserialize(sw[0].data, sw[0].msgtype).modes)
    extra = sorted(t for t, i in pose_topics.items() if i >= n)
    if extra:
        warnings.append(f'{path}: pose topics beyond N={n} ignored: {", ".join(extra)}')
    by_robot: dict[int, list[RawMessage]] = {i: [] for i in range(n)}
    switching_msgs: list[RawMessage] = []
    metrics_msgs: list[RawMessage] = []
    mode_counts = dict.fromkeys(range(n), 0)
    for m in msgs:
        index = pose_topics.get(m.topic)
        if index is not None:
            if index < n:
                by_robot[index].append(m)
        elif m.topic == names[topics.SWITCHING_STRING_TOPIC]:
            switching_msgs.append(m)
        elif m.topic == names[topics.METRICS_TOPIC]:
            metrics_msgs.append(m)
        else:
            mode_index = topics.robot_index(m.topic, prefix, namespace)
            if mode_index is not None and m.topic.endswith('/mode') and mode_index < n:
                mode_counts[mode_index] += 1
    missing = [i for i in range(n) if not by_robot[i] and all(
        not m.startswith(f'{t} ') for m in mistyped for t, j in pose_topics.items() if j == i)]
    if missing and n and topics.qualify(topics.POSES_TOPIC, namespace) not in topic_types:
        warnings.append(f'{path}: no pose message at all for robot(s) '
                        f'{", ".join(map(str, missing[:10]))}')
    frames = [m for m in msgs if m.topic == topics.qualify(topics.POSES_TOPIC, namespace)
              and m.msgtype == topics.POSES_TYPE]
    stamps, poses = _poses(by_robot, frames, n, warnings, path)
    switching = _switching_series(switching_msgs, source.deserialize, n, warnings, path)
    metrics = _metrics_series(metrics_msgs, source.deserialize, warnings, path)
    return RunData(
        path=path, run_info=run_info, num_robots=n, robot_prefix=prefix, namespace=namespace,
        pose_stamps_ns=stamps, t=stamps * 1e-9, poses=poses, switching=switching,
        metrics=metrics, mode_counts=mode_counts, topic_counts=topic_counts,
        source=source.kind, complete=not damage, warnings=tuple(warnings),
        completeness=run_info.get('completeness'), damage=tuple(damage),
        lost_chunks=source.lost)


def _expected_types(names: Mapping[str, str], pose_topics: Mapping[str, int],
                    namespace: str) -> dict[str, tuple[str, ...]]:
    """Return topic -> the types the reader can use, for every topic it reads."""
    expected = {RUN_INFO_TOPIC: (RUN_INFO_TYPE,),
                names[topics.SIMULATOR_INFO_TOPIC]: (topics.SIMULATOR_INFO_TYPE,),
                names[topics.SWITCHING_STRING_TOPIC]: (topics.SWITCHING_STRING_TYPE,),
                names[topics.METRICS_TOPIC]: (topics.METRICS_TYPE,),
                topics.qualify(topics.POSES_TOPIC, namespace): (topics.POSES_TYPE,)}
    expected.update((t, tuple(POSE_ROW_DECODERS)) for t in pose_topics)
    return expected


def iter_bag_topics(messages: Iterable[RawMessage]) -> Iterator[tuple[str, str]]:
    """Yield (topic, msgtype) of the given messages once each, in first-seen order."""
    seen = set()
    for m in messages:
        if m.topic not in seen:
            seen.add(m.topic)
            yield m.topic, m.msgtype
