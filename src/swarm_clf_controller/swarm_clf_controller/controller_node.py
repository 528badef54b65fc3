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

"""controller_node: the central switched-CLF controller with its one-bit downlink.

Subscribes to every robot's pose (PoseStamped or Odometry, reliable or best effort, per
robot or in one PoseArray frame), computes the switching string Sigma with the selected
strategy and publishes each robot's bit on ``<prefix>_<i>/mode`` (or all in one
``swarm/modes`` frame) and the whole decision (strategy, Sigma, g, V and V-dot) on
``swarm/switching_string``. When it decides (``decide_on``):

- ``stamps``: on each complete set of poses that share one stamp
  (:mod:`swarm_core.pose_sets`): the simulator, lockstep, motion capture that stamps a
  frame;
- ``clock``: every T of ROS time, on each robot's latest pose, brought to the decision
  time with the model and the bits already sent (:mod:`swarm_core.clocked`): robots that
  stamp their own poses; a robot whose pose is older than ``max_pose_age`` is stale.

With ``plant_latency`` L > 0 (decide_on stamps), the plant's poses are L periods late
(mujoco_plant's pose_latency, a motion-capture pipeline): each set is brought forward
through the bits this node sent in the L periods since (:mod:`swarm_core.latency`), and
decided on as the poses of now. The imperfect links, if any, then act on those poses.

Nothing that arrives on a topic can stop it: a malformed pose is rejected with a
warning, a robot whose pose is missing gets mode 0 and the others go on. One robot's bad
clock costs only that robot, which the log names; a jump of the poses' time needs several
messages that agree (`swarm_core.pose_sets`), so forged frames between a live plant's
change nothing; and a frame of another size than num_robots is refused from its header.

It never decides on old poses: when the poses are stamped in this node's own time (a
realtime plant stamps them with its ROS time), a pose set older than ``max_pose_age`` at
decision time is dropped, not decided on; and a frame callback first takes every frame
queued behind it (per robot: once a set closes a period late, every queued pose) and
decides on the newest set only. So after a stall (SIGSTOP, a long
decision) the backlog is dropped, not replayed: the node says once when it starts
dropping and once, with the counts, when it has caught up.
"""

from __future__ import annotations

import statistics
import sys
import time

import numpy as np
from rclpy.clock import Clock, ClockType
from std_msgs.msg import Header
from swarm_clf_controller.control import (Backlog, control_config, link_config,
                                          plant_latency, stale_obstacles, too_close_warning)
from swarm_clf_controller.specs import node_specs
from swarm_core.clocked import clocked_poses, SentBits
from swarm_core.geometry import poses_from_fields
from swarm_core.links import Links
from swarm_core.params import SwarmClfError
from swarm_core.pose_sets import CONFIRM_FRAMES, Offer, PoseSet
from swarm_core.strategies import decide, shield_applies
from swarm_interfaces.msg import SwitchingString
from swarm_ros import topics
from swarm_ros.diagnostics import NodeHealth
from swarm_ros.messages import ns_from_time, time_from_ns
from swarm_ros.node_base import SwarmNode
from swarm_ros.node_main import run_node
from swarm_ros.pose_intake import PoseIntake
from swarm_ros.qos import DATA_QOS
from swarm_ros.transport import ModeOutput, pose_subscription, subscribe_poses, take_queued

NODE_NAME = 'controller_node'


class _NotReady(Exception):
    """The links have not yet delivered every robot's pose: no decision."""


class ControllerNode(SwarmNode):
    """Central controller; see the module docstring."""

    def __init__(self, **kwargs) -> None:
        super().__init__(NODE_NAME, **kwargs)
        self.take_parameters(node_specs(NODE_NAME))
        n, prefix = self.num_robots, self.prefix
        self._duplicates = 0
        transport = self._values['transport']
        msg_class, qos, decode = pose_subscription(self._values)
        #: Poses in: decoded, the malformed rejected with a warning, offered to the join.
        self.poses_in = PoseIntake(self, self._values, decode, name_bad_robots=True)
        self.collector = self.poses_in.collector
        #: decide_on clock: every T on each robot's latest pose (swarm_core.clocked).
        self.clocked = self.poses_in.clocked
        self.latest = self.poses_in.latest
        #: Imperfect links (delay, loss, noise per direction), or None (swarm_core.links).
        self._link_config = link_config(self._values)
        self.links = (None if self._link_config is None else
                      Links(self._link_config, self.params, (), n))
        #: The plant's pose latency compensated (swarm_core.latency), or None.
        self.latency = plant_latency(self._values, self.params)
        self.sent = SentBits(n)
        self._stale_before = np.zeros(0, dtype=np.int64)
        self._modes_out = ModeOutput(self, n, prefix, transport)
        self._string_pub = self.create_publisher(
            SwitchingString, topics.SWITCHING_STRING_TOPIC, DATA_QOS)
        self._subs = subscribe_poses(self, n, prefix, transport, self._on_pose,
                                     self._on_pose_frame, qos=qos, msg_class=msg_class)
        self._frame_sub = self._subs[-1] if topics.batched(transport) else None
        self._robot_subs = [] if topics.batched(transport) else self._subs[:n]
        #: Whether the poses are stamped in this node's time (see `_is_old`).
        self._stamps_in_clock = False
        #: Lockstep: whether the readers of wait_for are matched (then for good).
        self._readers_ready = not self._values['wait_for']
        self._held_decision: SwitchingString | None = None
        #: Pose sets dropped as old or superseded in a backlog, in all and since behind.
        self.dropped = 0
        self._backlog = Backlog()
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if self.clocked:
            # The poses' time: ROS time (wall time, or /clock with use_sim_time).
            self._poll_timer = self.create_timer(self.params.T, self._decide_on_clock)
        else:
            self._poll_timer = self.create_timer(
                min(0.05, self._values['pose_timeout'] / 2), self._poll, clock=steady)
        self._scan_timer = self.create_timer(2.0, self._scan_unknown_robots, clock=steady)
        self._held_timer = self.create_timer(0.05, self._send_held, clock=steady)
        self._stats_timer = self.create_timer(self._values['stats_period'], self._log_stats,
                                              clock=steady)
        self._known_unknown: set[str] = set()
        # Health on /diagnostics: each decision's latency (from its poses' stamp when the
        # stamps are this node's clock, realtime; else its compute time), drops, stalls.
        self.health = NodeHealth(self, 'decisions', self.params.T)
        self.health.idle(not self.clocked)  # stamps: idle until poses come
        self._warm_up()
        # Last known position and its stamp of every robot, for stale obstacles.
        self._last_xy = np.full((n, 2), np.nan)
        self._last_stamp = np.zeros(n, dtype=np.int64)
        self._last_message: SwitchingString | None = None
        self._compute_times: list[float] = []
        self.decisions = 0
        #: Runs begun after the first (poses went back in time together).
        self.runs = 0
        self.get_logger().info(
            f'{n} robots on {self.resolve_topic_name(topics.pose_topic(0, prefix))} ..., '
            f'strategy {self.strategy}, '
            f'pose timeout {self._values["pose_timeout"]} s')

    def _warm_up(self) -> None:
        """Decide once on made-up poses, so the first period pays no compile or import."""
        start = time.perf_counter()
        poses = np.column_stack([np.arange(self.num_robots) * self.params.d_bar * 2.0,
                                 np.zeros(self.num_robots), np.zeros(self.num_robots)])
        try:
            decide(self.strategy, poses, self.params, target=self.target,
                   kernel=self._values['kernel'])
        except (SwarmClfError, ArithmeticError, ValueError) as exc:
            self.get_logger().warn(f'warm-up decision failed: {exc!r}')
        took = time.perf_counter() - start
        if took > 0.1:
            self.get_logger().info(f'warm-up decision (kernel {self._values["kernel"]}): '
                                   f'{took:.2f} s')

    def _apply(self, candidate: dict) -> None:
        """Validate and take a full set of parameter values (start-up or runtime)."""
        before = (getattr(self, 'strategy', None), getattr(self, '_values', {}).get('shield'))
        self.params, self.strategy, self.target, self.bounds = control_config(candidate)
        latency = getattr(self, 'latency', None)
        if latency is not None:
            latency.params = self.params  # it predicts with the current model
        if before[0] is not None and before != (self.strategy, candidate['shield']):
            self._warn_if_too_close(self.strategy, candidate['shield'])

    def _warn_if_too_close(self, strategy: str, shield: bool) -> None:
        """Say, on a change of law, which pair is below d_min and what keeps it apart."""
        message = too_close_warning(self._last_xy, self.params, strategy, shield)
        if message is not None:
            self.get_logger().warn(message)

    def _on_pose(self, index: int, data: bytes) -> None:
        """Take robot `index`'s serialized pose (rejected with a warning if malformed)."""
        decoded = self.poses_in.pose(index, data)
        if decoded is not None:
            self._offer(index, *decoded)

    def _on_pose_frame(self, data: bytes) -> None:
        """Take a serialized PoseArray and every frame queued behind it; decide on the newest.

        The frames are joined in order (stale robots, new runs), but of the sets they
        close only the newest is decided on: the others are a backlog, dropped.
        """
        queued = take_queued(self._frame_sub) if self._frame_sub is not None else []
        closed: list[PoseSet] = []
        for frame in [data, *queued]:
            closed += self._take_frame(frame)
        self._decide_newest(closed)

    def _take_frame(self, data: bytes) -> list[PoseSet]:
        """Join one serialized PoseArray's valid poses; return the sets it closed."""
        self.health.idle(False)
        decoded = self.poses_in.frame(data)
        if decoded is None:
            return []
        stamp_ns, rows, robots = decoded
        if self.clocked:
            for index, row in zip(robots.tolist(), rows):
                self._offer(index, stamp_ns, row)
            return []
        reference = self.collector.reference
        fates, closed = self.poses_in.offer_frame(robots, stamp_ns, rows)
        if reference is not None and fates \
                and fates[0] in (Offer.HELD, Offer.FUTURE, Offer.BACKWARDS) \
                and len(set(fates)) == 1:
            self.rejected += len(fates)
            self.get_logger().warn(
                f'held a pose frame stamped {stamp_ns} ns, '
                f'{(stamp_ns - reference) * 1e-9:+.6g} s from the newest step '
                f"({reference} ns): the poses' time jumps only once {CONFIRM_FRAMES} frames "
                'agree on it while the current one has been silent for pose_timeout',
                throttle_duration_sec=2.0)
            return closed
        if fates.count(Offer.ACCEPTED) != len(fates):  # _fate does nothing for ACCEPTED
            for index, fate in zip(robots.tolist(), fates):
                self._fate(index, stamp_ns, fate)
        return closed

    def _offer(self, index: int, stamp_ns: int, row: np.ndarray) -> None:
        self.health.idle(False)
        if self.clocked:
            now_ns = self.get_clock().now().nanoseconds
            fate, _ = self.poses_in.offer(index, stamp_ns, row, now_ns)
            if fate in (Offer.BACKWARDS, Offer.FUTURE):
                self.rejected += 1
                self.get_logger().warn(
                    f'rejected pose of robot {index}: stamp {stamp_ns} ns '
                    + ('is older than its last pose' if fate is Offer.BACKWARDS else
                       f"is {(stamp_ns - now_ns) * 1e-9:.6g} s ahead of this node's clock, "
                       f'more than max_pose_age = {self._values["max_pose_age"]} s: the '
                       f"clock of robot {index} disagrees with this node's (mode 0 until "
                       'it agrees)'),
                    throttle_duration_sec=2.0)
            return
        closed = self._join(index, stamp_ns, row)
        if closed:  # else nothing to decide (N - 1 of N poses of a step, per robot)
            if self._robot_subs and self._lagging(closed[-1]):
                closed += self._take_queued_poses()
            self._decide_newest(closed)

    def _join(self, index: int, stamp_ns: int, row: np.ndarray) -> list[PoseSet]:
        """Offer one robot's pose to the join, act on its fate; return the sets closed."""
        reference = self.collector.reference
        fate, closed = self.poses_in.offer(index, stamp_ns, row)
        self._fate(index, stamp_ns, fate, reference)
        return closed

    def _lagging(self, pose_set: PoseSet) -> bool:
        """Return whether a set just closed is already a period old (a backlog behind it)."""
        if not self._stamps_in_clock:
            return False  # lockstep: the stamps are simulated time, no clock to read
        age = self.get_clock().now().nanoseconds - pose_set.stamp_ns
        return age > int(round(self.params.T * 1e9))

    def _take_queued_poses(self) -> list[PoseSet]:
        """Join every per-robot pose already queued, in stamp order; return the sets closed."""
        queued = []
        for index, sub in enumerate(self._robot_subs):
            for data in take_queued(sub):
                decoded = self.poses_in.pose(index, data)
                if decoded is not None:
                    queued.append((*decoded, index))
        closed = []
        for stamp_ns, row, index in sorted(queued, key=lambda q: (q[0], q[2])):
            closed += self._join(index, stamp_ns, row)
        return closed

    def _decide_newest(self, closed: list[PoseSet]) -> None:
        """Decide on the newest step of `closed`; the older ones are a backlog, dropped."""
        steps = [pose_set for pose_set in closed if pose_set.present.size >= 2]
        for pose_set in steps[:-1]:
            self._drop(pose_set, 'a newer pose set was already queued')
        if steps or closed:
            self._decide_if_fresh(steps[-1] if steps else closed[-1])

    def _fate(self, index: int, stamp_ns: int, fate: Offer,
              reference: int | None = None) -> None:
        """Act on what became of robot `index`'s pose in the join (warn, answer again)."""
        if fate is Offer.RESTART:
            self._new_run(stamp_ns)
        elif fate is Offer.SKEWED:
            self.rejected += 1
            ahead = '' if reference is None else f'{(stamp_ns - reference) * 1e-9:.6g} s '
            self.get_logger().warn(
                f'rejected pose of robot {index}: stamp {stamp_ns} ns is {ahead}ahead of the '
                f"swarm's newest step ({reference} ns), and the swarm never reached its "
                f'poses ahead: the clock of robots {self.collector.skewed} disagrees with the '
                "others'; mode 0 for them until their stamps agree", throttle_duration_sec=2.0)
        elif fate in (Offer.BACKWARDS, Offer.FUTURE):
            self.rejected += 1
            why = ('runs backwards (before its own last pose)' if fate is Offer.BACKWARDS
                   else f'is more than max_stamp_jump = {self._values["max_stamp_jump"]} s '
                   'after the newest step')
            self.get_logger().warn(
                f'rejected pose of robot {index}: stamp {stamp_ns} ns {why}',
                throttle_duration_sec=2.0)
        elif fate is Offer.DUPLICATE and self._last_message is not None:
            # A step published again (nobody answered it): answer once per round.
            if self._duplicates % self.num_robots == 0:
                self._publish(self._last_message)
            self._duplicates += 1

    def _new_run(self, stamp_ns: int) -> None:
        """Start over: the poses went back in time together (a restarted simulator)."""
        if self._link_config is not None:
            self.links = Links(self._link_config, self.params, (), self.num_robots)
        if self.latency is not None:
            self.latency.reset()
        self._last_xy[:] = np.nan
        self._last_stamp[:] = 0
        self._last_message = None
        self._duplicates = 0
        self.runs += 1
        self.get_logger().info(
            f'new run: the poses went back to stamp {stamp_ns} ns (a restarted simulator?); '
            f'starting over from its poses ({self.runs} new runs so far)',
            throttle_duration_sec=5.0)

    def _is_old(self, pose_set: PoseSet) -> float | None:
        """Return the age [s] of a pose set too old to decide on, else None.

        Only where the poses are stamped in this node's time: once a set was stamped
        within max_stamp_jump of this node's clock (realtime: the plant stamps with its
        ROS time), for the rest of the node's life. In lockstep the stamps are simulated
        time while the node runs on wall time, and the plant waits for every decision.
        """
        age_ns = self.get_clock().now().nanoseconds - pose_set.stamp_ns
        if not self._stamps_in_clock:
            jump_ns = int(round(self._values['max_stamp_jump'] * 1e9))
            self._stamps_in_clock = abs(age_ns) <= jump_ns
        if self._stamps_in_clock and age_ns > int(round(self._values['max_pose_age'] * 1e9)):
            return age_ns * 1e-9
        return None

    def _drop(self, pose_set: PoseSet, why: str, age: float | None = None) -> None:
        """Drop a pose set of a backlog: say so once, when the node starts dropping."""
        self.health.drop()
        self.dropped += 1
        if self.latency is not None:
            self.latency.hold()  # no bits for that step: the robots keep the previous ones
        message = self._backlog.drop(pose_set.stamp_ns, why, age, time.monotonic())
        if message is not None:
            self.get_logger().warn(message)

    def _decide_if_fresh(self, pose_set: PoseSet) -> None:
        """Decide on a pose set unless it is too old (see `_is_old`); say when caught up."""
        age = self._is_old(pose_set) if pose_set.present.size >= 2 else None
        if age is not None:
            self._drop(pose_set, f'{age:.3f} s old at decision time, more than max_pose_age = '
                       f'{self._values["max_pose_age"]} s', age)
            return
        if pose_set.present.size >= 2:
            message = self._backlog.caught_up(pose_set.stamp_ns, time.monotonic(),
                                              self.dropped)
            if message is not None:
                self.get_logger().info(message)
        self._decide(pose_set, recheck=True)

    def _poll(self) -> None:
        pose_set = self.collector.poll(time.monotonic())
        if pose_set is not None:
            self._decide_if_fresh(pose_set)

    def _decide_on_clock(self) -> None:
        """decide_on clock: decide now on each robot's latest pose, brought to now."""
        t_ns = self.get_clock().now().nanoseconds
        age = self._values['max_pose_age']
        try:
            clocked = clocked_poses(self.latest.poses, self.latest.stamps_ns, t_ns, age,
                                    self.params, self.sent,
                                    extrapolate=self._values['extrapolate'])
        except (SwarmClfError, ArithmeticError, ValueError) as exc:
            self.get_logger().error(f'poses at {t_ns} ns failed, all robots mode 0: {exc!r}',
                                    throttle_duration_sec=2.0)
            clocked = None
        if clocked is None:
            present, poses = np.zeros(0, np.int64), np.zeros((0, 3))
            stale = np.arange(self.num_robots)
        else:
            present, poses, stale = clocked.present, clocked.poses, clocked.stale
        newly = tuple(int(i) for i in np.setdiff1d(stale, self._stale_before)
                      if self.latest.stamps_ns[i] >= 0)
        self._stale_before = stale
        msg = self._decide(PoseSet(t_ns, present, poses, stale, newly), decided=poses)
        self.sent.record(t_ns, np.asarray(msg.modes, dtype=bool))
        self.sent.forget_before(t_ns - int(round((age + self.params.T) * 1e9)))

    def _decide(self, pose_set: PoseSet, decided: np.ndarray | None = None,
                recheck: bool = False) -> SwitchingString:
        """Decide on a pose set (rows), or on `decided` poses [x, y, theta] of its robots.

        With `recheck`, a decision whose pose set has grown too old while it was computed
        (the node stalled meanwhile) is dropped instead of sent.
        """
        start = time.perf_counter()
        n = self.num_robots
        modes = np.zeros(n, dtype=bool)
        g = np.full(n, np.nan)
        v = v_dot = float('nan')
        demoted = np.zeros(0, dtype=np.int64)
        if pose_set.newly_absent:
            limit = (f'{self._values["max_pose_age"]} s old' if self.clocked else
                     f'within {self._values["pose_timeout"]} s')
            self.get_logger().warn(
                f'no pose from robots {list(pose_set.newly_absent)} {limit}: mode 0 until '
                'they report again', throttle_duration_sec=5.0)
        if pose_set.present.size >= 2:
            poses = decided if decided is not None else poses_from_fields(pose_set.rows)
            if self.latency is not None:
                # The plant's late poses, brought forward through the bits sent since.
                poses = self.latency.predict(poses, pose_set.present)
            self._last_xy[pose_set.present] = poses[:, :2]
            self._last_stamp[pose_set.present] = pose_set.stamp_ns
            present = pose_set.present
            ready: np.ndarray | bool = True
            obstacles, margins = self._stale_obstacles(pose_set)
            if self.links is not None:
                # The link's view of every robot (a missing robot: its last view).
                full = self.links.uplink.view[0].copy()
                full[present] = poses
                poses, ready = self.links.poses_for_decision(full)
                present, obstacles, margins = np.arange(n), None, None
            shield = self._values['shield']
            shielded = shield_applies(self.strategy, shield)
            try:
                if not ready:
                    raise _NotReady()
                result = decide(self.strategy, poses, self.params, target=self.target,
                                shield=shield, obstacles=obstacles, margins=margins,
                                bounds=self.bounds if shielded else None,
                                kernel=self._values['kernel'],
                                shield_margin=(self._values['shield_margin'] if shielded
                                               else 0.0))
            except _NotReady:
                pass  # links: not every robot's pose has arrived yet, all mode 0
            except (SwarmClfError, ArithmeticError, ValueError) as exc:
                self.get_logger().error(f'decision failed, all robots mode 0: {exc!r}',
                                        throttle_duration_sec=2.0)
            else:
                modes[present] = result.sigma
                g[present] = result.g
                v, v_dot = float(result.v), float(result.v_dot)
                demoted = present[result.demoted]
            if self.links is not None:
                # What reaches the robots through the downlink is what they are sent.
                modes = self.links.bits_to_apply(modes, ready)
        else:
            self.get_logger().warn('fewer than 2 robots report: all robots mode 0',
                                   throttle_duration_sec=5.0)
        # Every field given at once: no default header, strings and arrays built to be
        # replaced (a third of the message's cost at N = 6).
        msg = SwitchingString(
            header=Header(stamp=time_from_ns(pose_set.stamp_ns)), strategy=self.strategy,
            modes=modes.tolist(), g=g.tolist(), v=v, v_dot=v_dot,
            stale=[int(i) for i in pose_set.stale], demoted=[int(i) for i in demoted])
        msg.compute_time = time.perf_counter() - start
        age = self._is_old(pose_set) if recheck else None
        if age is not None:
            self._note_decision(msg, pose_set.stamp_ns)
            self._drop(pose_set, f'{age:.3f} s old once decided, more than max_pose_age = '
                       f'{self._values["max_pose_age"]} s', age)
            return msg
        if self.latency is not None:
            self.latency.record(modes)  # what the robots apply over the coming period
        self.decisions += 1
        self._last_message = msg
        self._duplicates = 0
        self._publish(msg)
        # The statistics once the bits are out: nothing that waits for them waits for this.
        self._note_decision(msg, pose_set.stamp_ns)
        return msg

    def _note_decision(self, msg: SwitchingString, stamp_ns: int) -> None:
        """Count a decision in the statistics and the health (its latency, see __init__)."""
        self._compute_times.append(msg.compute_time)
        if self._stamps_in_clock and not self.clocked:
            self.health.step((self.get_clock().now().nanoseconds - stamp_ns) * 1e-9)
        else:
            self.health.step(msg.compute_time)

    def _stale_obstacles(self, pose_set) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Return the stale robots' last positions and margins (`control.stale_obstacles`)."""
        return stale_obstacles(pose_set.stale, pose_set.stamp_ns, self._last_xy,
                               self._last_stamp, self._values['stale_obstacle_timeout'],
                               self.params)

    def _publish(self, msg: SwitchingString) -> None:
        if not self._readers_ready and not self._stamps_in_clock:
            if self.missing_readers():
                self._held_decision = msg  # sent once the readers of wait_for are matched
                return
            self._readers_ready = True
        self._held_decision = None
        self._modes_out.publish(msg.modes, ns_from_time(msg.header.stamp))
        self._string_pub.publish(msg)

    def missing_readers(self) -> list[str]:
        """Return which readers of ``wait_for`` the decisions still wait for (lockstep).

        Each node of ``wait_for`` (the recorder), by name in this namespace, must read the
        switching string and the bits, and each of this node's writers must be matched
        with every reader that discovery shows: otherwise the recorder would miss the first
        decisions that the plant, which sees the recorder, already acted on.
        """
        ns = self.get_namespace()
        missing = []
        for pub in [self._string_pub, *self._modes_out.publishers]:
            readers = self.get_subscriptions_info_by_topic(pub.topic_name)
            names = {(e.node_namespace, e.node_name) for e in readers}
            absent = [w for w in self._values['wait_for'] if (ns, w) not in names]
            if absent:
                missing.append(f'{", ".join(absent)} to read {pub.topic_name}')
            elif pub.get_subscription_count() < len(readers):
                missing.append(f'discovery to match all {len(readers)} readers of '
                               f'{pub.topic_name}')
            if missing:
                break
        return missing

    def _send_held(self) -> None:
        """Lockstep start: send the held first decision once its readers are matched."""
        msg = self._held_decision
        if msg is None:
            return
        missing = self.missing_readers()
        if missing:
            self.get_logger().info(f'holding the first decision: waiting for {missing[0]}',
                                   throttle_duration_sec=5.0)
            return
        self._publish(msg)

    def _scan_unknown_robots(self) -> None:
        """Warn once about pose topics of robots this controller does not know."""
        for name, _types in self.get_topic_names_and_types():
            index = topics.robot_index(name, self.prefix, self.get_namespace())
            if (index is not None and index >= self.num_robots and name.endswith('/pose')
                    and name not in self._known_unknown):
                self._known_unknown.add(name)
                self.get_logger().warn(
                    f'ignoring {name}: robot {index} is unknown (num_robots = '
                    f'{self.num_robots})')

    @property
    def rejected(self) -> int:
        """Poses rejected so far: malformed, or refused by the join for their stamps."""
        return self.poses_in.rejected

    @rejected.setter
    def rejected(self, count: int) -> None:
        self.poses_in.rejected = count

    @property
    def unknown_robot_topics(self) -> set[str]:
        """Pose topics of unknown robots seen so far."""
        return set(self._known_unknown)

    def _log_stats(self) -> None:
        times = self._compute_times
        if times:
            self.get_logger().info(
                f'{self.decisions} decisions; decision time median '
                f'{1e3 * statistics.median(times):.3f} ms, max {1e3 * max(times):.3f} ms '
                f'over the last {len(times)}; {self.rejected} poses rejected')
            self._compute_times = []


def main(args=None) -> int:
    """Entry point of ``ros2 run swarm_clf_controller controller_node``."""
    return run_node(ControllerNode, package='swarm_clf_controller', name=NODE_NAME,
                    doc=__doc__, specs=node_specs(NODE_NAME), args=args)


if __name__ == '__main__':
    sys.exit(main())
