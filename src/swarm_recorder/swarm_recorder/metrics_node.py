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
from rclpy.serialization import deserialize_message, serialize_message
from rclpy.subscription import Subscription
from std_msgs.msg import Bool, String
from swarm_analysis.bag_writer import BagWriter
from swarm_core.clocked import clocked_poses, SentBits
from swarm_core.completeness import RunExtent
from swarm_core.geometry import poses_from_fields
from swarm_core.health import Level
from swarm_core.metrics import compute_metrics
from swarm_core.packing import delta_star
from swarm_core.pose_sets import Offer, StampGuard
from swarm_interfaces.msg import ModeFrame, SwarmMetrics, SwitchingString
from swarm_recorder.recording import Recording
from swarm_recorder.run_end import extent_from_info, missed_text, PoseFlow, RunEnd
from swarm_recorder.specs import node_specs
from swarm_recorder.step_join import StepJoin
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
        #: A topic only the plant publishes: it is gone when that topic has no publisher.
        self._plant_topic = self.resolve_topic_name(topics.SIMULATOR_INFO_TOPIC)
        self.last_metrics: SwarmMetrics | None = None
        #: The keyed join of poses and decisions, by stamp and robot.
        self.join: StepJoin[SwitchingString] = StepJoin(n, max_pending=MAX_PENDING,
                                                        row_budget=ROW_BUDGET)
        # A failed write stops recording, with one clear error; the metrics go on.
        self.recording = Recording(self.get_logger(), lambda exc: self.health.note(
            'recording', 'stopped', Level.ERROR, f'recording stopped: {exc}'))
        self._went_back: dict[int, tuple[int, bytes, np.ndarray]] = {}
        self._pending_info: bytes | None = None
        self.pose_flow = PoseFlow(RESUME_WINDOW_S)
        self._reset_run()
        self._metrics_pub = self.create_publisher(SwarmMetrics, topics.METRICS_TOPIC, DATA_QOS)
        self._bag_base: str | None = None
        self._metrics_name = self.resolve_topic_name(topics.METRICS_TOPIC)
        self.recording.add_topic(self._metrics_name, topics.METRICS_TYPE,
                                 rosbag2_offered_qos(DATA_QOS))
        if v['record']:
            # A plain name: a bag never lands outside bag_dir (../x, /abs/path refused).
            name = topics.check_run_name(v['run_name']) if v['run_name'] else \
                time.strftime('run_%Y%m%d_%H%M%S')
            self._bag_base = os.path.join(v['bag_dir'], name)
            self.recording.open_bag(self._bag_base, self.run_info())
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
        self.join.next_run()
        self.recording.next_run()
        self._strategy: str | None = None
        self._timing: str | None = None
        self._run_id: str | None = None
        # Decisions are guarded against the newest decision, not against the metrics
        # written: the recorder may lag the controller by many steps of simulated time.
        self._string_guard = StampGuard(self.collector.max_ahead_ns)
        self.newest_string_ns: int | None = None
        self.written_stamp_ns = -1
        self.bag_metrics = 0
        #: The run's extent, the tally of its per-step topics, and so its end.
        self.run_end = RunEnd(self._per_step, self._plant_topic)
        #: The completeness record of the bag, once its run ended.
        self.completeness: dict | None = None
        self.done = False

    @property
    def bag(self) -> BagWriter | None:
        """Return the bag of the current run, or None (not recording, or it failed)."""
        return self.recording.bag

    @property
    def bag_path(self) -> str | None:
        """Return where the current (or last) bag is, None when not recording."""
        return self.recording.path

    @property
    def extent(self) -> RunExtent | None:
        """Return the plant's run (from its description), or None while none came."""
        return self.run_end.extent

    @property
    def _period_ns(self) -> int:
        return int(round(self.params.T * 1e9))

    def _new_run(self, why: str) -> None:
        """Close the run's bag and begin the next run, in a bag of its own."""
        recording = self.bag is not None
        old = self.bag_path
        self.close(ended='a new run began')
        self.runs += 1
        self._reset_run()  # decisions stamped before the last run's newest step: this one's
        if recording and self._bag_base is not None:  # a base is set where one records
            self.recording.open_bag(self._bag_base, self.run_info())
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
        self.recording.add_topic(name, msgtype, rosbag2_offered_qos(qos))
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
            if per_step and (stamp is not None or handler is None) and self.recording.tallying:
                self.run_end.tally(name, stamp, self._period_ns)
            self._record(name, stamp, bytes(data))

        self._subs.append(self.create_subscription(msg_class, topic, callback, qos, raw=True))

    def _record(self, topic: str, stamp: int | None, data: bytes) -> None:
        """Record one message that came now (stamped `stamp` [ns], or None), if recording."""
        if self.bag is not None:
            self.recording.record(topic, stamp, self.get_clock().now().nanoseconds, data,
                                  time.monotonic())

    def _on_pose(self, index: int) -> Callable[[bytes], int | None]:
        def handler(data: bytes) -> int | None:
            self.pose_flow.arrived(time.monotonic(), self._values['pose_timeout'])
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
                        self.join.store(i, stamp, old_row, self.written_stamp_ns)
                        self._record(self.resolve_topic_name(
                            topics.pose_topic(i, self._values['robot_prefix'])), stamp, raw)
                self._went_back = {}
            if fate not in (Offer.FUTURE, Offer.SKEWED):
                # Also a late one (LATE, BACKWARDS to the join): its decision may wait for it.
                self.join.store(index, stamp_ns, row, self.written_stamp_ns)
                self._try_publish()
            # A pose from the future is stored at the newest stamp seen, not at its own.
            return None if fate is Offer.FUTURE else stamp_ns
        return handler

    def _on_pose_frame(self, data: bytes) -> int | None:
        """Join a PoseArray's valid poses; return its stamp (None: from the future)."""
        self.pose_flow.arrived(time.monotonic(), self._values['pose_timeout'])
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
        kept = fates.count(Offer.ACCEPTED) + fates.count(Offer.RESTART)
        if kept < len(fates):
            keep = np.fromiter((f in (Offer.ACCEPTED, Offer.RESTART) for f in fates),
                               dtype=bool, count=len(fates))
            robots, rows = robots[keep], rows[keep]
        self.join.store_frame(robots, stamp_ns, rows, self.written_stamp_ns)
        self._try_publish()
        return None if Offer.FUTURE in fates else stamp_ns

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
            if not self.pose_flow.paused(time.monotonic(), self._values['pose_timeout']):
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
        if self.bag is not None and (first or self.recording.log_time is None):
            # Late (after the run record was written, e.g. a restarted recorder working
            # through a backlog): metadata.yaml still gets it.
            keep = ('seed', 'duration', 'timing', 'arena', 'explicit_initial_poses', 'run_id')
            self.bag.update_run_info({k: info[k] for k in keep if k in info})
        if self.recording.log_time is None:
            self._timing = info.get('timing')
            if self._strategy is not None:
                self.recording.release(self._timing)
        extent = extent_from_info(info)
        if extent is not None:  # else a plant that does not describe it: record until stopped
            self.run_end.extent = extent

    def _check_end(self) -> None:
        """Close the bag and finish once the run's last step is in, or end_timeout after."""
        if self.done or not self._values['exit_at_end']:
            return
        plant_there = self.count_publishers(self._plant_topic) > 0
        ending = self.run_end.check(time.monotonic(), plant_there, self._values['end_timeout'],
                                    lambda: self.get_clock().now().nanoseconds)
        if ending is not None:
            if ending.error is not None:
                self.get_logger().error(ending.error)
            self._finish(ending.ended)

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
        return self.run_end.waiting_for()

    def _finish(self, ended: str) -> None:
        self.close(ended=ended)
        self.done = True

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
            self.join.hold_early(stamp, msg, msg.stale, time.monotonic())
        else:
            self.newest_string_ns = max(stamp, self.newest_string_ns or 0)
            if self.bag is not None and self._strategy is None:
                # The run's strategy is the controller's, as its first decision says.
                self.bag.update_run_info({'strategy': msg.strategy})
            self._strategy = msg.strategy
            if self._timing is not None:
                self.recording.release(self._timing)
            if self.clocked:
                self._measure_on_clock(stamp, msg)
            else:
                self.join.decide(stamp, msg, msg.stale, time.monotonic())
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
        timeout = self._values['pose_timeout']
        for step in self.join.take(time.monotonic(), timeout):
            if step.rows is None:
                if step.decided >= 2:
                    self.get_logger().warn(
                        f'no poses of stamp {step.stamp_ns} ns within {timeout} s after its '
                        'decision: no metrics for that step', throttle_duration_sec=5.0)
                continue  # not a step (a lone robot, or a bad clock): nothing to measure
            self.publish_metrics(step.stamp_ns, step.robots, poses_from_fields(step.rows),
                                 step.decision)

    def _expire(self) -> None:
        """Close pose sets that waited longer than pose_timeout; drop stale waiting work.

        Also bounds what waits: at most MAX_PENDING pose sets and decisions each (a run
        without a controller never gets a decision for its poses).
        """
        if self.recording.held_longer(time.monotonic(), HOLD_S):
            # No simulator (real robots) or no controller: go on without.
            self.recording.release(self._timing)
        self._check_end()
        if self.done:
            return
        self.collector.poll(time.monotonic())  # the join's own timeouts
        now = time.monotonic()
        self.join.forget_early(now, HOLD_S)
        self._try_publish()  # decisions whose poses did not all come within pose_timeout
        self.join.bound()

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
            self._record(self._metrics_name, stamp_ns, data)
            self.bag_metrics += 1
        if self._metrics_name in self._per_step and self.recording.tallying:
            self.run_end.tally(self._metrics_name, stamp_ns, self._period_ns)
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
        record = self.run_end.completeness(ended, self._period_ns)
        self.completeness = record
        self.health.idle(True)
        if record['missed']:
            self.health.miss(sum(m['expected'] - m['recorded']
                                 for m in record['missed'].values()))
            self.get_logger().error(
                f'{self.bag_path or "the run"} misses steps ({record["ended"]}): '
                + missed_text(record))
            if record['ended'] not in ('stopped', 'a new run began'):
                self.exit_code = 1
        elif record['ended'] == 'complete':
            self.get_logger().info(
                f'every topic holds all {record["expected_steps"]} steps of the run')
        self.recording.close(self._timing, record, self.bag_metrics)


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
