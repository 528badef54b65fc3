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

"""The run model: one bag's run as arrays (`RunData`, `read_run`); no rclpy.

`read_run` reads a bag's messages (`swarm_analysis.bag_reader`, which recovers cut and
damaged bags), its run description (`swarm_analysis.bag_metadata`, which describes the
bag layout), and joins them into a `RunData`: the complete pose sets (every robot's pose
at one stamp, joined by the graph's one pose-set join, `PoseCollector`), the controller's
decisions (`SwitchingSeries`), the recorder's metrics (`MetricsSeries`) and, from a
physics plant, the physical contacts between robot bodies (`PhysicalContacts`). What could
not be read or joined is in ``RunData.warnings`` and ``RunData.damage``;
``RunData.status`` (`swarm_analysis.bag_faults`) says whether the bag holds the whole
run.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
import re
from typing import Any, Callable, Mapping

import numpy as np
from swarm_analysis import bag_faults
from swarm_analysis.bag_errors import BagError
from swarm_analysis.bag_faults import BagStatus, LostChunk
from swarm_analysis.bag_metadata import (read_run_info, RUN_INFO_TOPIC, RUN_INFO_TYPE,
                                         run_info_value)
from swarm_analysis.bag_reader import RawMessage, read_bag
from swarm_core.geometry import poses_from_fields
from swarm_core.pose_sets import Offer, PoseCollector
from swarm_ros import topics
from swarm_ros.batched import pose_array_rows
from swarm_ros.cdr import POSE_ROW_DECODERS

__all__ = [
    'METRIC_FLOAT_FIELDS',
    'MetricsSeries',
    'PhysicalContacts',
    'RunData',
    'SwitchingSeries',
    'read_run',
]

_POSE_TOPIC_RE = re.compile(
    r'^((?:/[A-Za-z][A-Za-z0-9_]*)*)/([A-Za-z][A-Za-z0-9_]*?)_(\d+)/pose$')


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


@dataclasses.dataclass(frozen=True)
class PhysicalContacts:
    """The physical contacts between robot bodies of a run, as its plant reported them.

    A physics plant (mujoco_plant) counts the contacts its engine finds between robot
    discs and reports them in ``/swarm/simulator_info`` (under ``<plant>.contacts``, e.g.
    ``mujoco.contacts``, or ``contacts``); the last description of the run holds them
    all. A kinematic plant (simulator_node, rps) reports none: its runs have no such
    record, only the distance-based collisions of the poses.

    Attributes:
        count: Contact onsets: a pair that touches at a physics step and did not at the
            step before counts once.
        steps: Physics steps at which any pair touched.
        first_time: Time of the first contact [s, run time from step 0], None if none.
        pairs: (i, j, first time [s]) of each pair (i < j) that ever touched.

    """

    count: int
    steps: int
    first_time: float | None
    pairs: tuple[tuple[int, int, float], ...]

    @classmethod
    def from_record(cls, record: Any) -> PhysicalContacts:
        """Return the contacts of a plant's record (``Contacts.as_dict()`` of swarm_mujoco).

        Raises:
            ValueError: `record` is not such a record.

        """
        if not isinstance(record, Mapping):
            raise ValueError(f'not a mapping: {record!r:.60}')
        count, steps, first = record.get('count'), record.get('steps', 0), \
            record.get('first_time')
        for name, value in (('count', count), ('steps', steps)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ValueError(f'{name} = {value!r:.60} is not a count')
        if first is not None and (isinstance(first, bool) or not isinstance(
                first, (int, float)) or not np.isfinite(first)):
            raise ValueError(f'first_time = {first!r:.60} is not a time')
        pairs = []
        for pair in record.get('pairs', ()):
            if not (isinstance(pair, (list, tuple)) and len(pair) == 3
                    and all(isinstance(i, int) and not isinstance(i, bool) for i in pair[:2])
                    and isinstance(pair[2], (int, float)) and not isinstance(pair[2], bool)):
                raise ValueError(f'pair {pair!r:.60} is not [i, j, first time]')
            pairs.append((int(pair[0]), int(pair[1]), float(pair[2])))
        assert isinstance(count, int) and isinstance(steps, int)  # checked above
        return cls(count, steps, None if first is None else float(first), tuple(pairs))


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
        contacts: The physical contacts between robot bodies, from the last
            ``/swarm/simulator_info`` that reports them; None when the plant reported
            none (a kinematic plant).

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
    contacts: PhysicalContacts | None = None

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


def _contacts_record(info: Mapping[str, Any]) -> Any:
    """Return the contacts record of a plant's description (None: it has none)."""
    plant = info.get('plant')
    for section in (info, info.get(plant) if isinstance(plant, str) else None):
        if isinstance(section, Mapping) and section.get('contacts') is not None:
            return section['contacts']
    return None


def _physical_contacts(msgs: list[RawMessage], deser: Callable, topic: str,
                       warnings: list[str], path: Path) -> PhysicalContacts | None:
    """Return the contacts of the last description on `topic` that reports them."""
    for m in reversed(msgs):
        if m.topic != topic:
            continue
        try:
            info = json.loads(deser(m.data, m.msgtype).data)
        except Exception:  # noqa: BLE001 (not JSON: not ours)
            continue
        record = _contacts_record(info) if isinstance(info, dict) else None
        if record is None:
            continue
        try:
            return PhysicalContacts.from_record(record)
        except ValueError as err:
            warnings.append(f'{path}: the contacts in {topic} are unreadable ({err}); '
                            'physical contacts unknown')
            return None
    return None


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
    source = read_bag(path)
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
    run_info = read_run_info(source.custom_data, msgs, source.deserialize, warnings, path)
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
    contacts = _physical_contacts(msgs, source.deserialize,
                                  names[topics.SIMULATOR_INFO_TOPIC], warnings, path)
    return RunData(
        path=path, run_info=run_info, num_robots=n, robot_prefix=prefix, namespace=namespace,
        pose_stamps_ns=stamps, t=stamps * 1e-9, poses=poses, switching=switching,
        metrics=metrics, mode_counts=mode_counts, topic_counts=topic_counts,
        source=source.kind, complete=not damage, warnings=tuple(warnings),
        completeness=run_info.get('completeness'), damage=tuple(damage),
        lost_chunks=source.lost, contacts=contacts)


def _expected_types(names: Mapping[str, str], pose_topics: Mapping[str, int],
                    namespace: str) -> dict[str, tuple[str, ...]]:
    """Return topic -> the types the reader can use, for every topic it reads."""
    expected: dict[str, tuple[str, ...]] = {
        RUN_INFO_TOPIC: (RUN_INFO_TYPE,),
        names[topics.SIMULATOR_INFO_TOPIC]: (topics.SIMULATOR_INFO_TYPE,),
        names[topics.SWITCHING_STRING_TOPIC]: (topics.SWITCHING_STRING_TYPE,),
        names[topics.METRICS_TOPIC]: (topics.METRICS_TYPE,),
        topics.qualify(topics.POSES_TOPIC, namespace): (topics.POSES_TYPE,)}
    expected.update((t, tuple(POSE_ROW_DECODERS)) for t in pose_topics)
    return expected
