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

"""A plant node's side of the graph: poses out, mode bits in, lockstep or realtime (glue).

`PlantNode` is what every plant of the swarm graph (simulator_node, robotarium_plant)
does around its own integration. It publishes every robot's pose and takes every robot's
latest bit through `swarm_ros.transport` (`PoseOutput`, `ModeInput`), so each plant
handles the three transports alike: ``<prefix>_<i>/pose`` and ``<prefix>_<i>/mode`` per
robot, the ``swarm/poses`` PoseArray and the ``swarm/modes`` ModeFrame (batched), or the
poses both ways and the bits from the frame (both). A robot that never received a bit is
in mode 0. The run is described on ``swarm/simulator_info`` (latched JSON, with a run id
that tells this run from a restart or another graph), and

- ``lockstep``: step k is published with ``/clock`` = k T, and the plant advances only
  when it holds, for every robot, the bit the controller computed from step k (the
  stamped switching string, or the frame's stamp, says which step the bits answer). It
  starts once every node of ``wait_for`` (the controller and the recorder) is matched by
  name on every topic of the protocol (poses and bits), then ``start_delay``; a node that
  has not come within ``start_timeout`` is named and the plant exits with status 1. An
  unanswered step is published again after ``resend_period``. Runs are deterministic and
  as fast as the CPU allows;
- ``realtime``: a wall-clock timer advances every T; poses carry the node's ROS time (wall
  time, or /clock with use_sim_time), as real localisation stamps its own. A robot whose
  bit has not come within ``bit_deadline`` periods of the step's poses holds mode 0 over
  the step, as a real robot's watchdog stops it: the shield is exact only for bits that
  arrive within their period.

The run's extent is part of its description: ``final_step`` (K; the run has steps 0 to
K), ``period_ns``, ``first_stamp_ns`` (0 in lockstep; in realtime once step 0 is out) and,
at the end, ``finished`` and ``published`` (the steps published), so a recorder knows
what a complete bag holds and never counts from the first message it happened to see.

A subclass gives the physics: `advance` (hold the modes for one period, return the new
poses), `random_initial_poses`, what it adds to the run's description (`extra_info`) and,
optionally, what it reports at the end (`finish`). It calls `start` at the end of its
``__init__``. Its parameters are one `Spec` table (`swarm_ros.wiring.plant_specs` of its
own): the shared robot model, read-only, the protocol's (`PLANT_SPECS`), plus its own.
Its package declares it in the entry-point group ``swarm_clf.plants``
(`swarm_ros.plant_registry`), which is how the runners find it.
"""

from __future__ import annotations

import json
import time
from typing import Any, Callable
import uuid

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.publisher import Publisher
from rclpy.qos import QoSProfile
from rclpy.subscription import Subscription
from rclpy.timer import Timer
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import String
from swarm_core.health import Level
from swarm_core.initial import closest_pair
from swarm_core.params import SwarmClfError, validate_poses
from swarm_interfaces.msg import SwitchingString
from swarm_ros import topics
from swarm_ros.diagnostics import NodeHealth
from swarm_ros.messages import ns_from_time, time_from_ns
from swarm_ros.node_base import SwarmNode
from swarm_ros.qos import CLOCK_QOS, DATA_QOS, INFO_QOS
from swarm_ros.ros_params import Spec
from swarm_ros.transport import ModeInput, PoseOutput
from swarm_ros.wiring import robot_params

__all__ = ['PlantNode']

#: Realtime: recent steps whose stamps a bit frame may answer.
STEP_STAMPS_KEPT = 64

#: Wall time the plant waits for its last description to be acknowledged [s].
FINAL_INFO_ACK_S = 2.0


class PlantNode(SwarmNode):
    """The protocol of a plant node; see the module docstring.

    Attributes:
        params: The robot model (SwarmParams).
        initial_poses: (N, 3) poses of step 0.
        poses: (N, 3) poses of the current step k.
        k: Index of the current step (published as k T in lockstep).
        modes: bool (N,) the latest bits.
        lockstep: True in lockstep timing, False in realtime.
        done: True once the run's duration is over.
        run_id: Tells this run from any other (a restart, another graph), in the run's
            description.
        step_published: Called (if set) each time a step's poses are out: the in-process
            runner (swarm_bringup.lockstep) wakes on it instead of polling.

    """

    step_published: Callable[[], None] | None = None

    def __init__(self, node_name: str, specs: dict[str, Spec], **kwargs: Any) -> None:
        """Declare `specs`, set up the poses of step 0 and the topics of the protocol.

        Raises:
            SwarmClfError: A parameter value, or explicit initial poses, not allowed.

        """
        super().__init__(node_name, **kwargs)
        v = self.take_parameters(specs)
        n, prefix = self.num_robots, self.prefix
        self.initial_poses = self._initial_poses(n)
        self.poses = self.initial_poses.copy()
        self.lockstep = v['timing_mode'] == 'lockstep'
        self.run_id = uuid.uuid4().hex
        self.k = 0
        self.period_ns = int(round(self.params.T * 1e9))
        self.modes = np.zeros(n, dtype=bool)
        self._answered = np.zeros(n, dtype=bool)
        #: Realtime: the step during which each robot's latest bit arrived (-1: none yet).
        self._bit_step = np.full(n, -1, dtype=np.int64)
        #: Realtime: steps over which robots fell back to mode 0 for want of a fresh bit.
        self.fallbacks = 0
        self.done = False
        #: Exit status of the node: 1 when a participant never came (see `start_timeout`).
        self.exit_code = 0
        self.first_stamp_ns: int | None = 0 if self.lockstep else None
        self._created = time.monotonic()
        transport = v['transport']
        self._poses_out = PoseOutput(self, n, prefix, transport, self.pose_qos())
        self._modes_in = ModeInput(self, n, prefix, transport, self._on_bit, self._on_frame)
        self._string_bits: np.ndarray | None = None
        self._string_sub: Subscription | None = None
        if self.lockstep and not self._modes_in.from_frame:
            self._string_sub = self.create_subscription(
                SwitchingString, topics.SWITCHING_STRING_TOPIC, self._string_callback,
                DATA_QOS)
        # /clock only where there is simulated time to give (lockstep).
        self._clock_pub = (self.create_publisher(ClockMsg, topics.CLOCK_TOPIC, CLOCK_QOS)
                           if self.lockstep else None)
        self._info_pub = self.create_publisher(String, topics.SIMULATOR_INFO_TOPIC, INFO_QOS)
        self._last_publish: float | None = None
        self._ready_since: float | None = None
        self._timer: Timer | None = None
        self._step_stamps: dict[int, int] = {}
        self._wait_text = ''
        self._wait_said = 0.0
        # Health on /diagnostics: in lockstep the wall time between steps (late past
        # resend_period), in realtime how late each step came after its period.
        self.health = NodeHealth(self, 'steps', self.params.T,
                                 deadline_s=self._values['resend_period'] if self.lockstep
                                 else None)
        self.health.idle(True)
        self._last_step_wall: float | None = None

    def start(self) -> None:
        """Describe the run and start its timing; call at the end of a subclass's init."""
        self.publish_info()
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if self.lockstep:
            self._timer = self.create_timer(min(0.05, self._values['resend_period'] / 2),
                                            self._watchdog, clock=steady)
        else:
            self._timer = self.create_timer(self.params.T, self._advance, clock=steady)
            self._publish_step()

    # -- what a subclass gives ----------------------------------------------------------

    def random_initial_poses(self, n: int) -> np.ndarray:
        """Return (N, 3) initial poses when none are given (from the node's seed)."""
        raise NotImplementedError

    def advance(self, modes: np.ndarray) -> np.ndarray:
        """Hold `modes` (bool (N,)) over step k, for one period T; return the poses after it."""
        raise NotImplementedError

    def extra_info(self) -> dict[str, Any]:
        """Return what the plant adds to the run's description (JSON-serialisable)."""
        return {}

    def pose_qos(self) -> QoSProfile:
        """Return the QoS profile of the pose publishers (DATA_QOS; called in __init__)."""
        return DATA_QOS

    def finish(self) -> None:
        """Say that the run is over (a subclass may report more)."""
        self.get_logger().info(
            f'finished after {self.k} steps ({self.k * self.params.T:.3f} s)')

    # -- the protocol -------------------------------------------------------------------

    def info(self) -> dict[str, Any]:
        """Return what a recorder stores about this run (JSON-serialisable)."""
        v = self._values
        return {
            'run_id': self.run_id,
            'num_robots': v['num_robots'], 'seed': v['seed'], 'timing': v['timing_mode'],
            'robot_prefix': v['robot_prefix'], 'duration': v['duration'],
            'explicit_initial_poses': bool(v['initial_poses']),
            'initial_poses': self.initial_poses.tolist(),
            'parameters': self.params.to_dict(),
            # The run's extent, for a recorder to know what a complete bag holds.
            'first_step': 0, 'final_step': self.final_step, 'period_ns': self.period_ns,
            'first_stamp_ns': self.first_stamp_ns, 'finished': self.done,
            'published': self.k + 1 if self.done else None,
            **self.extra_info(),
        }

    def publish_info(self) -> None:
        """Publish the run's description (latched) as it stands now."""
        self._info_pub.publish(String(data=json.dumps(self.info())))

    @property
    def final_step(self) -> int | None:
        """Index of the last step to publish, or None to run forever."""
        duration = self._values['duration']
        return None if duration <= 0 else int(round(duration / self.params.T))

    def _apply(self, candidate: dict[str, Any]) -> None:
        self.params = robot_params(candidate)

    def _initial_poses(self, n: int) -> np.ndarray:
        flat = self._values['initial_poses']
        if not flat:
            return self.random_initial_poses(n)
        flat = np.asarray(flat, dtype=float)
        if flat.size != 3 * n:
            raise SwarmClfError(
                f'parameter initial_poses has {flat.size} values: need 3 * num_robots '
                f'= {3 * n} ([x, y, theta] per robot)')
        poses = validate_poses(flat.reshape(n, 3), n=n)
        i, j, dist = closest_pair(poses)
        if dist < 2.0 * self.params.r:
            raise SwarmClfError(
                f'parameter initial_poses puts robots {i} and {j} {dist:.4g} m apart: '
                f'their bodies overlap (allowed: >= 2 r = {2.0 * self.params.r:.4g} m)')
        if dist < self.params.d_min:
            self.get_logger().warn(
                f'initial_poses puts robots {i} and {j} {dist:.4g} m apart, closer than '
                f'd_min = {self.params.d_min:.4g} m, where the collision-avoidance law '
                'attracts instead of repelling')
        return poses

    def _on_bit(self, index: int, bit: bool) -> None:
        self.modes[index] = bit
        self._answered[index] = True
        self._bit_step[index] = self.k
        if self.lockstep:
            self._try_advance()

    def _on_frame(self, stamp_ns: int, bits: np.ndarray) -> None:
        """Take every bit at once; in lockstep only those that answer step k."""
        if self.lockstep:
            if stamp_ns != self.k * self.period_ns:
                return
            self._string_bits = bits
        else:
            # Realtime: the newest step the decision can have seen (its poses' stamp, or
            # the decision time on a clock); none of the recent steps: ignored.
            answered = next((k for t, k in reversed(self._step_stamps.items())
                             if t <= stamp_ns), None)
            if answered is None:
                return
            self._bit_step[:] = answered
        self.modes[:] = bits
        self._answered[:] = True
        if self.lockstep:
            self._try_advance()

    def _string_callback(self, msg: SwitchingString) -> None:
        if ns_from_time(msg.header.stamp) == self.k * self.period_ns:
            self._string_bits = np.asarray(msg.modes, dtype=bool)
            self._try_advance()

    def _try_advance(self) -> None:
        bits = self._string_bits
        if (self._last_publish is not None and bits is not None and not self.done
                and bits.shape == self.modes.shape and self._answered.all()
                and np.array_equal(bits, self.modes)):
            self._advance()

    def _publish_step(self) -> None:
        if self._clock_pub is not None:  # lockstep
            # Simulated time k T, on /clock for every node with use_sim_time.
            t_ns = self.k * self.period_ns
            self._clock_pub.publish(ClockMsg(clock=time_from_ns(t_ns)))
        else:
            # Live: the node's ROS time (wall time, or /clock with use_sim_time), as real
            # localisation, TF and rosbag2 stamp theirs.
            t_ns = self.get_clock().now().nanoseconds
            self._step_stamps[t_ns] = self.k
            while len(self._step_stamps) > STEP_STAMPS_KEPT:
                del self._step_stamps[next(iter(self._step_stamps))]
        self._poses_out.publish(self.poses, t_ns)
        if self._last_publish is None:
            self.health.idle(False)  # stepping from now on
        self._last_publish = time.monotonic()
        if self.first_stamp_ns is None:
            self.first_stamp_ns = t_ns
            self.publish_info()  # the run's first stamp, for a recorder that joins late
        every = max(1, int(round(5.0 / self.params.T)))
        if self.k % every == 0:
            total = self.final_step
            self.get_logger().info(
                f'step {self.k}' + (f' of {total}' if total else '')
                + f': t = {self.k * self.params.T:.2f} s')
        if self.step_published is not None:
            self.step_published()

    def _advance(self) -> None:
        """Hold the latest bits over step k and publish step k + 1 (or finish)."""
        if self.done:
            return
        if self.final_step is not None and self.k >= self.final_step:
            self.done = True
            if self._timer is not None:
                self._timer.cancel()
            self.health.idle(True)
            self.finish()
            self.publish_info()  # finished, with the steps published
            self._info_pub.wait_for_all_acked(Duration(seconds=FINAL_INFO_ACK_S))
            return
        modes = self.modes.copy()
        if not self.lockstep and self._values['bit_deadline'] > 0:
            modes &= self._fresh_bits()
        self.poses = self.advance(modes)
        self.k += 1
        self._answered[:] = False
        self._string_bits = None
        self._publish_step()
        now = time.monotonic()
        if self._last_step_wall is not None:
            between = now - self._last_step_wall
            self.health.step(between if self.lockstep else max(0.0, between - self.params.T))
        self._last_step_wall = now

    def _fresh_bits(self) -> np.ndarray:
        """Realtime: bool (N,), True for robots whose bit came within bit_deadline periods.

        A bit is fresh for step k when it arrived after the poses of step
        k - bit_deadline + 1 were published (a frame: when it answers one of those
        steps). The others hold mode 0 over the step, as a robot's watchdog stops it.
        """
        window = int(self._values['bit_deadline'])
        fresh = self._bit_step > self.k - window
        self.health.note('robots on fallback', int((~fresh).sum()),
                         Level.OK if fresh.all() else Level.WARN,
                         f'{int((~fresh).sum())} robots without a fresh bit: mode 0')
        if not fresh.all():
            self.fallbacks += 1
            late = np.flatnonzero(~fresh).tolist()
            self.get_logger().warn(
                f'step {self.k}: no bit within {window} period(s) for robots '
                f'{late[:10]}{" ..." if len(late) > 10 else ""}: mode 0 over the step '
                f'({self.fallbacks} steps so far)', throttle_duration_sec=5.0)
        return fresh

    def _watchdog(self) -> None:
        """Lockstep: start once every participant is matched; resend an unanswered step."""
        if self.done:
            return
        if self._last_publish is None:
            missing = self.missing_participants()
            if missing:
                self._ready_since = None
                self._report_wait(missing)
                return
            if self._ready_since is None:
                self._ready_since = time.monotonic()
            if time.monotonic() - self._ready_since >= self._values['start_delay']:
                self._publish_step()
            return
        if time.monotonic() - self._last_publish > self._values['resend_period']:
            unanswered = np.flatnonzero(~self._answered).tolist()
            self.get_logger().warn(
                f'step {self.k}: no mode bit yet from robots {unanswered}; publishing again',
                throttle_duration_sec=5.0)
            self._publish_step()

    def missing_participants(self) -> list[str]:
        """Return what lockstep still waits for before step 0 (empty: ready to start).

        Each node of ``wait_for`` (by name, in this node's namespace) must read every pose
        topic the graph reads and be on every bit topic (the controller writes them, the
        recorder reads them), and each of this node's own endpoints must be matched with
        every endpoint that discovery shows on its topic (the description's writer too). A
        count of subscribers is not enough: any other reader (markers_node, RViz) would
        satisfy it.
        """
        ns = self.get_namespace()
        wanted = list(self._values['wait_for'])
        missing: list[str] = []
        own_subs = self._modes_in.subscriptions + (
            [self._string_sub] if self._string_sub is not None else [])
        topics_needed: list[tuple[Publisher | Subscription, str]] = (
            [(p, 'read') for p in self._poses_out.graph_publishers]
            + [(s, 'be on') for s in own_subs])
        for endpoint, verb in topics_needed:
            topic = endpoint.topic_name
            readers = self.get_subscriptions_info_by_topic(topic)
            writers = self.get_publishers_info_by_topic(topic)
            on_topic = {(e.node_namespace, e.node_name) for e in readers + writers}
            absent = [name for name in wanted if (ns, name) not in on_topic]
            if absent:
                missing.append(f'{", ".join(absent)} to {verb} {topic}')
            if isinstance(endpoint, Publisher):  # verb 'read'
                if endpoint.get_subscription_count() < len(readers):
                    missing.append(f'discovery to match all {len(readers)} readers of {topic}')
            else:
                others = [e for e in writers if (e.node_namespace, e.node_name) != (
                    ns, self.get_name())]
                if not others:
                    missing.append(f'a writer of {topic}')
                elif endpoint.get_publisher_count() < len(others):
                    missing.append(f'discovery to match all {len(others)} writers of {topic}')
            if len(missing) >= 3:
                return missing
        # The run's description (latched) reaches every reader that discovery shows; a
        # plant killed early would otherwise take it with it.
        info = self._info_pub.topic_name
        readers = self.get_subscriptions_info_by_topic(info)
        if self._info_pub.get_subscription_count() < len(readers):
            missing.append(f'discovery to match all {len(readers)} readers of {info}')
        return missing

    def _report_wait(self, missing: list[str]) -> None:
        """Say what the start waits for; give up after start_timeout, naming it."""
        waited = time.monotonic() - self._created
        timeout = self._values['start_timeout']
        text = '; '.join(missing)
        if timeout > 0 and waited > timeout:
            self.get_logger().error(
                f'no step 0 after {waited:.0f} s (start_timeout): still waiting for {text}')
            self.exit_code = 1
            self.done = True
            return
        # Said when what is missing changes, and every 5 s while it does not.
        now = time.monotonic()
        if text != self._wait_text or now - self._wait_said > 5.0:
            self._wait_text, self._wait_said = text, now
            self.get_logger().info(f'waiting before step 0 for {text}')

    def close(self) -> None:
        """Say where the run stood if it ends before its last step (SIGINT, a timeout)."""
        if not (self.done and self.exit_code == 0):
            self.get_logger().warn(f'stopped {self.waiting_for()}')

    def waiting_for(self) -> str:
        """Return, in words, where the run stands and what the plant waits for."""
        if self.done:
            return f'finished after step {self.k}'
        if self._last_publish is None:
            missing = self.missing_participants()
            what = ('waiting before step 0 for ' + '; '.join(missing)) if missing else \
                'about to publish step 0'
        else:
            what = f'at step {self.k}' + (f' of {self.final_step}' if self.final_step else '')
            robots = np.flatnonzero(~self._answered).tolist()
            if self.lockstep and robots:
                where = [sub.topic_name for sub in self._modes_in.subscriptions]
                if not self._modes_in.from_frame:
                    where = [where[i] for i in robots[:5]]
                what += f', waiting for the bits of robots {robots[:10]} on {", ".join(where)}'
            elif self.lockstep and self._string_sub is not None:
                what += (f', waiting for the switching string of step {self.k} on '
                         f'{self._string_sub.topic_name}')
        return what
