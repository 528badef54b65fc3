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

"""metrics_node: per-step swarm metrics, and the recorder of the run's MCAP bag.

At every step the controller decided (its switching string, and the poses of that stamp
of every robot it did not list as stale) it computes what follows from the poses: kappa,
delta, delta~, eta (against delta*(N)), the minimum distance and the collision count. It
publishes them on ``/swarm/metrics`` together with the strategy, V and V-dot of the
controller's decision, as the controller computed them (the law is never evaluated
again here). Poses are joined into sets of one stamp by the same
`swarm_core.pose_sets.PoseCollector` the controller uses.

It records every pose, mode bit, switching string, metrics message, marker array
(markers_node) and the simulator's description to a rosbag2 bag in MCAP storage under
``<bag_dir>/<run_name>/``, taking raw CDR from raw subscriptions. In lockstep each
message is stored at its header stamp (one without a header: at the newest stamp seen),
so a lockstep bag's timing is exactly the simulated time, while a live (realtime) bag
logs at receive time, as rosbag2 does; the run description says which (``log_time``).
The run record, the bag's first message, waits for the simulator's description and the
controller's first decision (at most HOLD_S), so every bag's record is complete. SIGINT
or SIGTERM close the bag cleanly (with its metadata.yaml). Topics are recorded under
their fully qualified names (in a namespace: ``/lab1/robot_0/pose``), as rosbag2 records
them, and the run record holds the namespace.

The recorder knows the run's extent from the plant: /swarm/simulator_info says the last
step K (and, in realtime, the stamp of step 0). Every topic that carries one message per
step (poses, bits, switching strings, metrics) is tallied; the recorder closes the bag
and exits once it holds step K of every one of them, or ``end_timeout`` after the end
was due. metadata.yaml then says, under ``completeness``, which steps of which topic it
missed, and the node exits with status 1 if it missed any (``exit_at_end``; without a
plant's extent, e.g. on real robots, it records until stopped).

One bag holds one run. A new run (a restarted simulator: its poses go back in time
together, or its /swarm/simulator_info has a new run id) closes the bag and opens the
next one; a bag is never overwritten, so the next free name of ``<run_name>``,
``<run_name>_2``, ``<run_name>_3``, ... is taken (also by a restarted metrics node).
"""

from __future__ import annotations

import json
import os
import sys
import time
from typing import Callable

from geometry_msgs.msg import PoseArray, PoseStamped
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message, serialize_message
from rclpy.subscription import Subscription
from std_msgs.msg import Bool, String
from swarm_analysis.bag_errors import BagError, BagWriteError
from swarm_analysis.bag_writer import BagWriter
from swarm_core.clocked import clocked_poses, SentBits
from swarm_core.completeness import completeness, RunExtent, StepTally
from swarm_core.geometry import poses_from_fields
from swarm_core.health import Level
from swarm_core.metrics import compute_metrics
from swarm_core.packing import delta_star
from swarm_core.pose_sets import Offer, StampGuard
from swarm_interfaces.msg import ModeFrame, SwarmMetrics, SwitchingString
from swarm_recorder.specs import node_specs
from swarm_ros import topics
from swarm_ros.batched import decode_mode_frame, pose_array_header
from swarm_ros.cdr import decode_pose
from swarm_ros.diagnostics import NodeHealth
from swarm_ros.messages import ns_from_time, time_from_ns
from swarm_ros.node_base import SwarmNode
from swarm_ros.node_main import run_node
from swarm_ros.pose_intake import PoseIntake
from swarm_ros.qos import DATA_QOS, INFO_QOS, rosbag2_offered_qos
from swarm_ros.transport import pose_subscription
from swarm_ros.wiring import robot_params
from visualization_msgs.msg import MarkerArray

NODE_NAME = 'metrics_node'

#: Pose sets, and decisions, that wait for their counterpart, at most (seconds of steps).
MAX_PENDING = 256

#: Wall time the recorder holds messages back, at most, until the run record is complete.
HOLD_S = 2.0
#: At most this long after a signal, once the plant finished, to complete the bag [s].
LINGER_S = 4.0

#: Poses (robots x stamps) the recorder keeps for decisions still to come, at most.
ROW_BUDGET = 200_000

#: Wall time after the poses resume from a pause in which a new run id is taken [s].
RESUME_WINDOW_S = 3.0


class MetricsNode(SwarmNode):
    """Metrics and recorder; see the module docstring."""

    def __init__(self, **kwargs) -> None:
        super().__init__(NODE_NAME, **kwargs)
        v = self.take_parameters(node_specs(NODE_NAME))
        n, prefix = self.num_robots, self.prefix
        self.delta_star = delta_star(n)
        transport = v['transport']
        self._pose_class, qos, decode = pose_subscription(v)
        #: Poses in: joined, or (decide_on clock) the latest of each robot; an undecodable
        #: one is recorded as it came and left out, without a warning (the controller warns).
        self.poses_in = PoseIntake(self, v, decode, verb=None)
        self.collector = self.poses_in.collector
        self._foreign_info = False
        #: Runs begun after the first (a restarted simulator), each in a bag of its own.
        self.runs = 0
        self.metrics_count = 0
        #: Exit status: 1 when the bag misses steps of its run.
        self.exit_code = 0
        #: Topics with one message per step: True where the message carries its stamp.
        self._per_step: dict[str, bool] = {}
        self.last_metrics: SwarmMetrics | None = None
        self._recorded: list[tuple[str, str, QoSProfile]] = []
        self._early: dict[int, tuple[SwitchingString, float]] = {}
        self._went_back: dict[int, tuple[int, bytes, np.ndarray]] = {}
        self._pending_info: bytes | None = None
        self._last_pose_wall: float | None = None
        self._resumed_at: float | None = None
        self._reset_run()
        self._metrics_pub = self.create_publisher(SwarmMetrics, topics.METRICS_TOPIC, DATA_QOS)
        self.bag: BagWriter | None = None
        self.bag_path: str | None = None
        self._bag_base: str | None = None
        self._metrics_name = self.resolve_topic_name(topics.METRICS_TOPIC)
        self._recorded.append((self._metrics_name, topics.METRICS_TYPE, DATA_QOS))
        if v['record']:
            # A plain name: a bag never lands outside bag_dir (../x, /abs/path refused).
            name = topics.check_run_name(v['run_name']) if v['run_name'] else \
                time.strftime('run_%Y%m%d_%H%M%S')
            self._bag_base = os.path.join(v['bag_dir'], name)
            self._open_bag(self._bag_base)
        self._subs: list[Subscription] = []
        self.clocked = self.poses_in.clocked
        # A clock ahead of this node's by more than max_pose_age is not "fresh".
        self.latest = self.poses_in.latest
        self.sent = SentBits(n)
        # The plant's description first: discovery announces this reader before the pose
        # readers that a lockstep plant waits for, so the run's id is not lost.
        self._raw(topics.SIMULATOR_INFO_TOPIC, topics.SIMULATOR_INFO_TYPE, self._on_info,
                  INFO_QOS)
        # Poses are joined from the frame when there is one; every message is recorded.
        if topics.per_robot(transport):
            for i in range(n):
                self._raw(topics.pose_topic(i, prefix), v['pose_type'],
                          _pose_stamp if topics.batched(transport) else self._on_pose(i),
                          qos, per_step=True)
                self._raw(topics.mode_topic(i, prefix), topics.MODE_TYPE, None,
                          per_step=True)
        self._raw(topics.MARKERS_TOPIC, topics.MARKERS_TYPE, _markers_stamp)
        if topics.batched(transport):
            self._raw(topics.POSES_TOPIC, topics.POSES_TYPE, self._on_pose_frame,
                      per_step=True)
            self._raw(topics.MODES_TOPIC, topics.MODES_TYPE,
                      lambda data: decode_mode_frame(data)[0], per_step=True)
        self._raw(topics.SWITCHING_STRING_TOPIC, topics.SWITCHING_STRING_TYPE,
                  self._on_string, per_step=True)
        self._per_step[self._metrics_name] = True
        #: A topic only the plant publishes: it is gone when that topic has no publisher.
        self._plant_topic = self.resolve_topic_name(topics.SIMULATOR_INFO_TOPIC)
        if self.clocked:
            # Decisions on a clock of their own: not one per plant step.
            for topic in (self._metrics_name,
                          self.resolve_topic_name(topics.SWITCHING_STRING_TOPIC)):
                self._per_step.pop(topic, None)
        # Health on /diagnostics: the time to measure and record each step.
        self.health = NodeHealth(self, 'metrics', self.params.T)
        self.health.idle(True)
        self._timer = self.create_timer(min(0.05, v['pose_timeout'] / 2), self._expire,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f'{n} robots, delta*({n}) = {self.delta_star:.4f}, recording to '
            f'{self.bag_path or "(not recording)"}')

    def _reset_run(self) -> None:
        """Forget everything of the current run (not the pose collector)."""
        #: Poses by stamp and robot, until the decision of that stamp is measured: a keyed
        #: join, since a recorder out of the lockstep loop may get one robot's poses late.
        self._rows: dict[int, dict[int, np.ndarray]] = {}
        #: The newest stamp of each robot's poses: its topic is in order, so a robot past
        #: a stamp will never bring that stamp's pose.
        self._robot_newest = np.full(self.num_robots, np.iinfo(np.int64).min, dtype=np.int64)
        self._strategy: str | None = None
        self._timing: str | None = None
        self._run_id: str | None = None
        #: 'header_stamp' or 'receive_time' once the run record is complete, else None.
        self.log_time: str | None = None
        self._held: list[tuple[str, int | None, int, bytes]] = []
        self._hold_since = 0.0
        self._strings: dict[int, tuple[SwitchingString, float]] = {}
        # Decisions are guarded against the newest decision, not against the metrics
        # written: the recorder may lag the controller by many steps of simulated time.
        self._string_guard = StampGuard(self.collector.max_ahead_ns)
        self.newest_string_ns: int | None = None
        self.last_stamp_ns = 0
        self.written_stamp_ns = -1
        self.bag_metrics = 0
        #: The plant's run (from its description), or None while none came.
        self.extent: RunExtent | None = None
        self._tallies: dict[str, StepTally] = {}
        self._end_due: float | None = None
        self._plant_gone: float | None = None
        self._complete_since: float | None = None
        self._plant_seen = False
        #: The completeness record of the bag, once its run ended.
        self.completeness: dict | None = None
        self.done = False

    def _open_bag(self, path: str) -> None:
        """Record from now on to a new bag at `path`, else at the first free `path`_<k>."""
        free, k = path, 1
        while os.path.exists(free):
            k += 1
            free = f'{path}_{k}'
        if free != path:
            self.get_logger().warn(f'{path} exists (a bag is never overwritten): recording '
                                   f'to {free}')
        self.bag_path = free
        try:
            self.bag = BagWriter(free, run_info=self.run_info())
            for topic, msgtype, qos in self._recorded:
                self.bag.add_topic(topic, msgtype,
                                   offered_qos_profiles=rosbag2_offered_qos(qos))
        except BagError as exc:  # e.g. a full disk: no bag, but the metrics go on
            self.get_logger().error(f'cannot record to {free}: {exc}; metrics go on being '
                                    'published')
            self.bag = None

    def _new_run(self, why: str) -> None:
        """Close the run's bag and begin the next run, in a bag of its own."""
        recording = self.bag is not None
        old = self.bag_path
        self.close(ended='a new run began')
        self.runs += 1
        self._reset_run()
        # Decisions that arrived stamped before the last run's newest step belong here.
        self._strings, self._early = self._early, {}
        if recording and self._bag_base is not None:  # a base is set where one records
            self._open_bag(self._bag_base)
        self.get_logger().info(
            f'new run: {why}' + (f'; {old} closed, recording to {self.bag_path}'
                                 if recording else ''), throttle_duration_sec=5.0)
        pending, self._pending_info = self._pending_info, None
        if pending is not None:
            self._on_info(pending)  # the description that came before its poses

    def run_info(self) -> dict:
        """Return what this node knows of the run, stored in the bag's metadata."""
        v = self._values
        return {
            'num_robots': v['num_robots'], 'robot_prefix': v['robot_prefix'],
            'namespace': self.get_namespace(), 'transport': v['transport'],
            'parameters': self.params.to_dict(),
            'delta_star': delta_star(v['num_robots']), 'recorder': NODE_NAME,
        }

    def _apply(self, candidate: dict) -> None:
        self.params = robot_params(candidate)

    def _raw(self, topic: str, msgtype: str, handler, qos=DATA_QOS, *,
             per_step: bool = False) -> None:
        """Subscribe raw to `topic`, record every message, then hand it to `handler`.

        `handler(data)` decodes what it needs and returns the message's stamp [ns] (or
        None when it has none); a message without a stamp is stored at the newest stamp
        seen. Whatever arrives is recorded, even if it cannot be decoded.
        """
        # Recorded under the fully qualified name, as rosbag2 records (/lab1/robot_0/pose).
        name = self.resolve_topic_name(topic)
        self._recorded.append((name, msgtype, qos))
        if self.bag is not None:
            try:
                self.bag.add_topic(name, msgtype,
                                   offered_qos_profiles=rosbag2_offered_qos(qos))
            except BagWriteError as exc:
                self._write_failed(exc)
        msg_class = {topics.POSE_TYPE: PoseStamped, topics.MODE_TYPE: Bool,
                     'nav_msgs/msg/Odometry': self._pose_class,
                     topics.POSES_TYPE: PoseArray, topics.MODES_TYPE: ModeFrame,
                     topics.MARKERS_TYPE: MarkerArray,
                     topics.SIMULATOR_INFO_TYPE: String,
                     topics.SWITCHING_STRING_TYPE: SwitchingString}[msgtype]

        if per_step:
            self._per_step[name] = handler is not None

        def callback(data: bytes) -> None:
            stamp = None
            if handler is not None:
                try:
                    stamp = handler(data)
                except Exception as exc:  # noqa: BLE001 - a foreign payload must not kill us
                    self.get_logger().warn(f'undecodable message on {topic}: {exc!r}',
                                           throttle_duration_sec=2.0)
            if per_step and (stamp is not None or handler is None) and self._tallying:
                self._tally(name, stamp)
            if self.bag is not None:
                self._record(name, stamp, self.get_clock().now().nanoseconds, bytes(data))

        self._subs.append(self.create_subscription(msg_class, topic, callback, qos, raw=True))

    def _record(self, topic: str, stamp: int | None, received_ns: int, data: bytes) -> None:
        """Write a message at its log time, or hold it until the run record is complete.

        The run record (/swarm/run_info, the bag's first message) waits for the
        simulator's description and the controller's first decision, at most HOLD_S of
        wall time. Then every message is logged at its header stamp in lockstep (a
        deterministic bag in simulated time; one without a header at the newest stamp
        seen) and at its receive time otherwise, as rosbag2 logs.
        """
        if self.log_time is None:
            if not self._held:
                self._hold_since = time.monotonic()
            self._held.append((topic, stamp, received_ns, data))
            return
        if self.log_time == 'receive_time':
            t_ns = max(0, received_ns)
        elif stamp is None:
            t_ns = self.last_stamp_ns
        else:
            t_ns = max(0, stamp)
            self.last_stamp_ns = max(self.last_stamp_ns, t_ns)
        if self.bag is None:  # pragma: no cover - only a recorder with a bag records
            return
        try:
            self.bag.write(topic, t_ns, data)
        except BagWriteError as exc:
            self._write_failed(exc)

    @property
    def _tallying(self) -> bool:
        """Whether what arrives counts as recorded: not once the bag failed to write."""
        return self.bag is None or not self.bag.failed

    def _write_failed(self, exc: BagWriteError) -> None:
        """Stop recording with one clear error; the metrics go on being published."""
        self.health.note('recording', 'stopped', Level.ERROR, f'recording stopped: {exc}')
        self.get_logger().error(
            f'recording stopped: {exc}. {self.bag_path} keeps what was written up to its '
            'last complete chunk, its metadata.yaml says why it ended, and /swarm/metrics '
            'goes on being published')

    def _release(self) -> None:
        """Complete the run record, then write what was held."""
        if self.bag is None or self.log_time is not None:
            return
        self.log_time = 'header_stamp' if self._timing == 'lockstep' else 'receive_time'
        self.bag.update_run_info({'log_time': self.log_time})
        held, self._held = self._held, []
        for entry in held:
            self._record(*entry)

    def _on_pose(self, index: int) -> Callable[[bytes], int | None]:
        def handler(data: bytes) -> int | None:
            self._pose_arrived()
            decoded = self.poses_in.pose(index, data)
            if decoded is None:
                return None  # recorded as received (at the newest stamp); the controller warns
            stamp_ns, row = decoded
            fate, _closed = self.poses_in.offer(index, stamp_ns, row)
            if self.clocked:
                return None if fate is Offer.FUTURE else stamp_ns
            if fate is Offer.BACKWARDS:
                self._went_back[index] = (stamp_ns, bytes(data), row)
            elif fate is Offer.RESTART:
                self._new_run(f'the poses went back to stamp {stamp_ns} ns')
                # The poses that went back first are this run's too (also in the last bag).
                for i, (stamp, raw, old_row) in sorted(self._went_back.items()):
                    if i != index and stamp == stamp_ns:
                        self._store(i, stamp, old_row)
                        if self.bag is not None:
                            self._record(self.resolve_topic_name(
                                topics.pose_topic(i, self._values['robot_prefix'])),
                                stamp, self.get_clock().now().nanoseconds, raw)
                self._went_back = {}
            if fate not in (Offer.FUTURE, Offer.SKEWED):
                # Also a late one (LATE, BACKWARDS to the join): its decision may wait for it.
                self._store(index, stamp_ns, row)
                self._try_publish()
            # A pose from the future is stored at the newest stamp seen, not at its own.
            return None if fate is Offer.FUTURE else stamp_ns
        return handler

    def _on_pose_frame(self, data: bytes) -> int | None:
        """Join a PoseArray's valid poses; return its stamp (None: from the future)."""
        self._pose_arrived()
        decoded = self.poses_in.frame(data)
        if decoded is None:
            # Recorded as received; judged from its header only (the controller warns).
            return pose_array_header(data)[0]
        stamp_ns, rows, robots = decoded
        fates, _closed = self.poses_in.offer_frame(robots, stamp_ns, rows)
        if self.clocked:
            return None if Offer.FUTURE in fates else stamp_ns
        if Offer.RESTART in fates:
            self._new_run(f'the poses went back to stamp {stamp_ns} ns')
        for i, fate, row in zip(robots.tolist(), fates, rows):
            if fate in (Offer.ACCEPTED, Offer.RESTART):
                self._store(i, stamp_ns, row)
        self._try_publish()
        return None if Offer.FUTURE in fates else stamp_ns

    def _store(self, index: int, stamp_ns: int, row: np.ndarray) -> None:
        """Keep robot `index`'s pose of `stamp_ns` until that step's decision is measured."""
        self._robot_newest[index] = max(self._robot_newest[index], stamp_ns)
        if stamp_ns <= self.written_stamp_ns:
            return
        self._rows.setdefault(stamp_ns, {})[index] = row
        while len(self._rows) > max(MAX_PENDING, ROW_BUDGET // self.num_robots):
            del self._rows[min(self._rows)]

    def _on_info(self, data: bytes) -> None:
        """Add the simulator's seed, duration and timing to the bag's metadata.

        A description of another graph (other N or robot prefix) is ignored, with one
        warning.
        """
        info = json.loads(deserialize_message(data, String).data)
        prefix = self._values['robot_prefix']
        if not isinstance(info, dict) or info.get('num_robots') != self.num_robots \
                or info.get('robot_prefix', topics.DEFAULT_PREFIX) != prefix:
            if not self._foreign_info:
                self._foreign_info = True
                self.get_logger().warn(
                    'ignored a /swarm/simulator_info of another graph (num_robots '
                    f'{info.get("num_robots") if isinstance(info, dict) else "?"}, this '
                    f'graph has {self.num_robots})')
            return
        run_id = info.get('run_id')
        if run_id is not None and self._run_id not in (None, run_id):
            if not self._poses_paused():
                # The current run's poses still come: one message does not end a run. It
                # is kept for when the poses themselves say that a new run began.
                self._pending_info = data
                self.get_logger().warn(
                    f'a /swarm/simulator_info of run {run_id} while run {self._run_id} goes '
                    'on: kept until its poses stop or go back', throttle_duration_sec=10.0)
                return
            self._new_run(f'a new /swarm/simulator_info (run {run_id})')
            self.collector.reset()
        first = self._run_id is None
        if first:
            self._run_id = run_id
        if self.bag is not None and (first or self.log_time is None):
            # Late (after the run record was written, e.g. a restarted recorder working
            # through a backlog): metadata.yaml still gets it.
            keep = ('seed', 'duration', 'timing', 'arena', 'explicit_initial_poses', 'run_id')
            self.bag.update_run_info({k: info[k] for k in keep if k in info})
        if self.log_time is None:
            self._timing = info.get('timing')
            if self._strategy is not None:
                self._release()
        self._take_extent(info)

    def _pose_arrived(self) -> None:
        """Note a pose's arrival: when the poses resume after a pause, a new plant may run."""
        now = time.monotonic()
        if self._last_pose_wall is not None and \
                now - self._last_pose_wall > self._values['pose_timeout']:
            self._resumed_at = now
        self._last_pose_wall = now

    def _poses_paused(self) -> bool:
        """Whether the poses stopped, or resumed after a pause within RESUME_WINDOW_S.

        A plant's new run id is taken then (a restarted plant: its description may come
        just after its first poses); while the poses flow on without a pause, one
        message does not end a run.
        """
        now = time.monotonic()
        if self._last_pose_wall is None or \
                now - self._last_pose_wall > self._values['pose_timeout']:
            return True
        return self._resumed_at is not None and now - self._resumed_at < RESUME_WINDOW_S

    def _take_extent(self, info: dict) -> None:
        """Keep the run's extent as the plant describes it (steps 0 to final_step)."""
        try:
            period = int(info['period_ns'])
            final = info.get('final_step')
            published = info.get('published')
            first = info.get('first_stamp_ns')
            self.extent = RunExtent(
                period_ns=period, final_step=None if final is None else int(final),
                first_stamp_ns=None if first is None else int(first),
                lockstep=info.get('timing') == 'lockstep',
                published=None if published is None else int(published))
        except (KeyError, TypeError, ValueError):
            return  # a plant that does not describe its extent: record until stopped

    def _tally(self, topic: str, stamp_ns: int | None) -> None:
        """Count one message of a per-step topic (at its stamp, if it has one)."""
        tally = self._tallies.get(topic)
        if tally is None:
            tally = self._tallies[topic] = StepTally(int(round(self.params.T * 1e9)))
        if stamp_ns is None:
            tally.add_unstamped()
        else:
            tally.add(stamp_ns)

    def _check_end(self) -> None:
        """Close the bag and finish once the run's last step is in, or end_timeout after."""
        extent = self.extent
        if self.done or not self._values['exit_at_end']:
            return
        plant_there = self.count_publishers(self._plant_topic) > 0
        self._plant_seen |= plant_there
        if extent is None and self._plant_seen and not plant_there:
            self._plant_left(None)  # gone before its description reached the recorder
            return
        if extent is None or extent.final_step is None:
            return
        expected = extent.expected_steps
        if expected is None:  # pragma: no cover - final_step + 1 at least
            return
        tallies = [self._tallies.get(topic) for topic in self._per_step]
        now = time.monotonic()
        if all(t is not None and t.count >= expected for t in tallies):
            # Every step is in; the plant's last description (finished, the steps it
            # published) goes into the bag too, if it comes within end_timeout.
            if self._complete_since is None:
                self._complete_since = now
            if extent.published is not None or \
                    now - self._complete_since > self._values['end_timeout']:
                self._finish('complete')
            return
        if self._end_due is None and self._end_is_due(extent, tallies):
            self._end_due = now
        if self._end_due is not None and now - self._end_due > self._values['end_timeout']:
            self._finish('complete')
            return
        self._plant_left(extent.final_step if not plant_there else -1)

    def _plant_left(self, final_step: int | None) -> None:
        """End the run once the plant is gone (killed, crashed) for end_timeout.

        Args:
            final_step: The run's last step, None if the run's description never came, or
                -1 while the plant is there.

        """
        now = time.monotonic()
        if final_step == -1:
            self._plant_gone = None
            return
        if self._plant_gone is None:
            self._plant_gone = now
        elif now - self._plant_gone > self._values['end_timeout']:
            before = 'its last step' if final_step is None else f'the last step {final_step}'
            self.get_logger().error(
                f'the plant left before {before}: no publisher on {self._plant_topic} for '
                f'{self._values["end_timeout"]} s')
            self._finish('the plant stopped before its last step')

    def _end_is_due(self, extent: RunExtent, tallies: list) -> bool:
        """Return whether the run's last step should be in by now."""
        if extent.published is not None:
            return True  # the plant said it finished
        first = extent.first_stamp_ns
        if first is None or extent.final_step is None:
            return False
        last_ns = first + extent.final_step * extent.period_ns
        if any(t is not None and t.stamped and t.last_ns is not None
               and 2 * (t.last_ns - last_ns) >= -extent.period_ns for t in tallies):
            return True
        return not extent.lockstep and \
            self.get_clock().now().nanoseconds >= last_ns + extent.period_ns

    def linger_after_signal(self) -> float:
        """Return how long to go on after SIGINT or SIGTERM before closing the bag [s].

        Once the plant said it finished, a signal (a launch that shuts down when the
        plant exits) must not cut what the recorder has yet to work through: it goes on
        until the bag is complete, at most LINGER_S (launch escalates to SIGTERM after
        5 s) and end_timeout. Otherwise 0: the bag closes at once.
        """
        extent = self.extent
        if self.done or extent is None or extent.published is None:
            return 0.0
        return min(LINGER_S, self._values['end_timeout'])

    def waiting_for(self) -> str:
        """Return, in words, which steps of which topics the recorder still waits for."""
        extent = self.extent
        if extent is None or extent.final_step is None:
            return 'recording (no end of the run known: no simulator_info with final_step)'
        expected = extent.expected_steps
        if expected is None:  # pragma: no cover - final_step + 1 at least
            return 'recording'
        short = [(topic, self._tallies[topic].count if topic in self._tallies else 0)
                 for topic in self._per_step]
        short = [(t, c) for t, c in short if c < expected]
        if not short:
            return f'holding all {expected} steps'
        text = ', '.join(f'{t} (has {c})' for t, c in short[:4])
        return (f'waiting for steps up to {extent.final_step} of {len(short)} topics: {text}'
                + (' ...' if len(short) > 4 else ''))

    def _finish(self, ended: str) -> None:
        self.close(ended=ended)
        self.done = True

    def _completeness(self, ended: str) -> dict:
        tallies = {topic: self._tallies.get(topic) or StepTally(int(round(
            self.params.T * 1e9)), stamped=stamped) for topic, stamped in self._per_step.items()}
        return completeness(self.extent, tallies, ended=ended)

    def _on_string(self, data: bytes) -> int | None:
        msg = deserialize_message(data, SwitchingString)
        stamp = ns_from_time(msg.header.stamp)
        self._string_guard.max_ahead_ns = int(round(self._values['max_stamp_jump'] * 1e9))
        if len(msg.modes) != self.num_robots:
            self.get_logger().warn(
                f'ignored a switching string of {len(msg.modes)} bits (num_robots = '
                f'{self.num_robots})', throttle_duration_sec=5.0)
        elif not self._string_guard.admits(stamp, self.newest_string_ns):
            self.get_logger().warn(
                f'ignored a switching string stamped {stamp} ns, more than max_stamp_jump '
                f'after the last decision {self.newest_string_ns} ns (a second one '
                'near it is taken)', throttle_duration_sec=5.0)
            return None
        elif stamp < self.written_stamp_ns:
            # Behind the metrics written: a new run's decision, before its poses said so.
            self._early[stamp] = (msg, time.monotonic())
            while len(self._early) > MAX_PENDING:
                del self._early[min(self._early)]
        else:
            self.newest_string_ns = max(stamp, self.newest_string_ns or 0)
            if self.bag is not None and self._strategy is None:
                # The run's strategy is the controller's, as its first decision says.
                self.bag.update_run_info({'strategy': msg.strategy})
            self._strategy = msg.strategy
            if self._timing is not None:
                self._release()
            if self.clocked:
                self._measure_on_clock(stamp, msg)
            else:
                self._strings[stamp] = (msg, time.monotonic())
                self._try_publish()
        return stamp

    def _measure_on_clock(self, stamp_ns: int, decision: SwitchingString) -> None:
        """decide_on clock: measure the decision on the latest poses, brought to its time."""
        v = self._values
        clocked = clocked_poses(self.latest.poses, self.latest.stamps_ns, stamp_ns,
                                v['max_pose_age'], self.params, self.sent,
                                extrapolate=v['extrapolate'])
        modes = np.asarray(decision.modes, dtype=bool)
        self.sent.record(stamp_ns, modes)
        self.sent.forget_before(stamp_ns - int(round((v['max_pose_age'] + self.params.T) * 1e9)))
        decided = ~np.isin(clocked.present, np.asarray(decision.stale, dtype=np.int64))
        if decided.sum() >= 2:
            self.publish_metrics(stamp_ns, clocked.present[decided], clocked.poses[decided],
                                 decision)

    def _try_publish(self) -> None:
        """Measure, in stamp order, each decision whose robots' poses are all in.

        A decision waits for the pose of every robot it decided on (all but its stale ones)
        at its stamp, until that robot's poses have passed the stamp (each robot's poses
        come in order, so that one is lost) or pose_timeout; then it is measured on those
        that came (at least two), or skipped with a warning. The metrics thus go out in
        stamp order and none is skipped because one robot's poses reached this node late.
        """
        now = time.monotonic()
        while self._strings:
            stamp = min(self._strings)
            string, since = self._strings[stamp]
            stale = {int(i) for i in string.stale}
            rows = self._rows.get(stamp, {})
            decided = [i for i in range(self.num_robots) if i not in stale]
            have = [i for i in decided if i in rows]
            waiting = [i for i in decided if i not in rows and self._robot_newest[i] <= stamp]
            if waiting and now - since <= self._values['pose_timeout']:
                return
            del self._strings[stamp]
            for old in [s for s in self._rows if s <= stamp]:
                del self._rows[old]
            if len(have) < 2:
                if len(decided) >= 2:
                    self.get_logger().warn(
                        f'no poses of stamp {stamp} ns within {self._values["pose_timeout"]}'
                        ' s after its decision: no metrics for that step',
                        throttle_duration_sec=5.0)
                continue  # not a step (a lone robot, or a bad clock): nothing to measure
            poses = poses_from_fields(np.stack([rows[i] for i in have]))
            self.publish_metrics(stamp, np.asarray(have, dtype=np.int64), poses, string)

    def _expire(self) -> None:
        """Close pose sets that waited longer than pose_timeout; drop stale waiting work.

        Also bounds what waits: at most MAX_PENDING pose sets and decisions each (a run
        without a controller never gets a decision for its poses).
        """
        if self._held and time.monotonic() - self._hold_since > HOLD_S:
            self._release()  # no simulator (real robots) or no controller: go on without
        self._check_end()
        if self.done:
            return
        self.collector.poll(time.monotonic())  # the join's own timeouts
        now = time.monotonic()
        self._early = {s: e for s, e in self._early.items() if now - e[1] <= HOLD_S}
        self._try_publish()  # decisions whose poses did not all come within pose_timeout
        while len(self._strings) > max(MAX_PENDING, ROW_BUDGET // self.num_robots):
            del self._strings[min(self._strings)]

    def publish_metrics(self, stamp_ns: int, present: np.ndarray, poses: np.ndarray,
                        decision: SwitchingString) -> None:
        """Compute, publish and record the metrics of one decided step.

        Args:
            stamp_ns: Stamp of the poses and of the decision [ns].
            present: Indices (M,) of the robots whose poses are in `poses`, M >= 2.
            poses: Their poses (M, 3) [x, y, theta].
            decision: The controller's switching string of that stamp.

        """
        start = time.perf_counter()
        self.health.idle(False)
        msg = SwarmMetrics()
        msg.header.stamp = time_from_ns(stamp_ns)
        msg.header.frame_id = 'world'
        msg.num_robots = int(present.size)
        msg.strategy = decision.strategy
        msg.delta_star = float(delta_star(present.size))
        m = compute_metrics(poses, self.params)
        msg.kappa, msg.delta, msg.delta_tilde = m.kappa, m.delta, m.delta_tilde
        msg.eta, msg.min_distance = m.eta, m.min_distance
        msg.collisions = int(m.collisions)
        msg.v, msg.v_dot = decision.v, decision.v_dot
        data = serialize_message(msg)
        self._metrics_pub.publish(data)
        if self.bag is not None:
            self._record(self._metrics_name, stamp_ns, self.get_clock().now().nanoseconds,
                         data)
            self.bag_metrics += 1
        if self._metrics_name in self._per_step and self._tallying:
            self._tally(self._metrics_name, stamp_ns)
        self.metrics_count += 1
        self.last_metrics = msg
        self.written_stamp_ns = stamp_ns
        self.health.step(time.perf_counter() - start)

    def close(self, ended: str = 'stopped') -> None:
        """Close the run (idempotent): the bag's completeness, summary and metadata.yaml.

        Args:
            ended: Why the run's recording ends: 'complete' (its last step is due; the
                missed steps, if any, decide), 'stopped' (a signal) or 'a new run began'.

        """
        if self.completeness is not None:
            return
        if self.bag is not None and self.bag.failed:
            ended = f'write failed: {self.bag.failed}'
        record = self._completeness(ended)
        self.completeness = record
        self.health.idle(True)
        if record['missed']:
            self.health.miss(sum(m['expected'] - m['recorded']
                                 for m in record['missed'].values()))
            self.get_logger().error(
                f'{self.bag_path or "the run"} misses steps ({record["ended"]}): '
                + _missed_text(record))
            if record['ended'] not in ('stopped', 'a new run began'):
                self.exit_code = 1
        elif record['ended'] == 'complete':
            self.get_logger().info(
                f'every topic holds all {record["expected_steps"]} steps of the run')
        if self.bag is not None:
            try:
                self._release()
                self.bag.update_run_info({'completeness': record})
                failed: str | bool | None = self.bag.failed
                self.bag.close()
            except BagWriteError as exc:
                self._write_failed(exc)
                failed = True
            if not failed:
                self.get_logger().info(
                    f'bag closed: {self.bag_path} ({self.bag_metrics} metrics messages)')
            self.bag = None


def _missed_text(record: dict, most: int = 4) -> str:
    """Return which steps of which topics a completeness record misses, in one line."""
    parts = []
    for topic, miss in list(record['missed'].items())[:most]:
        steps = ', '.join(f'{a}' if a == b else f'{a}-{b}' for a, b in miss['steps'][:3])
        parts.append(f'{topic} {miss["recorded"]} of {miss["expected"]}'
                     + (f' (steps {steps}{" ..." if len(miss["steps"]) > 3 else ""}'
                        f'{", estimated" if miss["estimated"] else ""})' if steps else ''))
    more = len(record['missed']) - most
    return '; '.join(parts) + (f'; and {more} more topics' if more > 0 else '')


def _markers_stamp(data: bytes) -> int | None:
    """Return the stamp of a serialized MarkerArray's first marker (None if empty)."""
    markers = deserialize_message(data, MarkerArray).markers
    return ns_from_time(markers[0].header.stamp) if markers else None


def _pose_stamp(data: bytes) -> int:
    """Return the stamp of a serialized PoseStamped (recorded at it, not joined)."""
    return decode_pose(data)[0]


def main(args=None) -> int:
    """Entry point of ``ros2 run swarm_recorder metrics_node``."""
    return run_node(MetricsNode, package='swarm_recorder', name=NODE_NAME,
                    doc=__doc__, specs=node_specs(NODE_NAME), args=args)


if __name__ == '__main__':
    sys.exit(main())
