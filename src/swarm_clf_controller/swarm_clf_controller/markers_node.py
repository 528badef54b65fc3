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

"""markers_node: the swarm as markers for RViz and Foxglove, on ``/swarm/markers``.

Joins every robot's pose into sets of one stamp (`swarm_core.pose_sets.PoseCollector`,
as the controller and the metrics node do) and publishes, for one set every 1 / ``rate``
seconds of the poses' time, a visualization_msgs/MarkerArray
(`swarm_clf_controller.markers.build_markers`): each robot as a disc of radius r
coloured by the mode the controller chose at that stamp (``/swarm/switching_string``),
its heading, the links of the kappa graph (pairs closer than 4 r; those below 2 r in
red), the target of a strategy that needs one (clf_track), and a text with t, kappa,
delta~ and eta of that stamp (``/swarm/metrics``). A set waits for the decision and the
metrics of its stamp at most ``pose_timeout``; then it is shown with the newest ones
before it.

Its health is on ``/diagnostics`` (`swarm_ros.diagnostics`, task ``markers``): the rate
of arrays, and their latency from the set being complete to the array going out, late
beyond ``pose_timeout`` + 1 / ``rate``.

The rate is in the poses' time: simulated time in lockstep, so a bag holds ``rate``
arrays per simulated second whatever the wall speed; wall time on live robots. Each array
starts with DELETEALL and its markers have lifetime 0 (see `markers`), stamped with the
poses' stamp, in the frame ``frame_id``. Nothing that arrives on a topic stops the node:
an undecodable or invalid pose is dropped with a throttled warning.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from rclpy.clock import Clock, ClockType
from swarm_clf_controller.markers import build_markers
from swarm_clf_controller.specs import node_specs
from swarm_core.geometry import poses_from_fields
from swarm_core.params import SwarmClfError, validate_target
from swarm_core.pose_sets import Offer, PoseSet
from swarm_core.strategies import needs_target
from swarm_interfaces.msg import SwarmMetrics, SwitchingString
from swarm_ros import topics
from swarm_ros.cdr import pose_row
from swarm_ros.diagnostics import NodeHealth
from swarm_ros.messages import ns_from_time
from swarm_ros.node_base import SwarmNode
from swarm_ros.node_main import run_node
from swarm_ros.pose_intake import PoseIntake
from swarm_ros.qos import DATA_QOS
from swarm_ros.transport import subscribe_poses
from swarm_ros.wiring import robot_params
from visualization_msgs.msg import MarkerArray

NODE_NAME = 'markers_node'

#: Decisions and metrics kept while their pose set is awaited, at most.
MAX_PENDING = 256


class MarkersNode(SwarmNode):
    """Markers of the swarm; see the module docstring."""

    def __init__(self, **kwargs) -> None:
        super().__init__(NODE_NAME, **kwargs)
        v = self.take_parameters(node_specs(NODE_NAME))
        n, prefix = self.num_robots, self.prefix
        self.period_ns = max(1, int(round(1e9 / v['rate'])))
        #: Poses in: an undecodable one dropped with a warning, the rest joined.
        self.poses_in = PoseIntake(self, v, pose_row, verb='dropped', throttle_s=5.0)
        self.collector = self.poses_in.collector
        self._reset()
        self.published = 0
        self.last_markers: MarkerArray | None = None
        self._pub = self.create_publisher(MarkerArray, topics.MARKERS_TOPIC, DATA_QOS)
        self._subs = subscribe_poses(self, n, prefix, v['transport'], self._on_pose,
                                     self._on_pose_frame)
        self._subs.append(self.create_subscription(
            SwitchingString, topics.SWITCHING_STRING_TOPIC, self._on_string, DATA_QOS))
        self._subs.append(self.create_subscription(
            SwarmMetrics, topics.METRICS_TOPIC, self._on_metrics, DATA_QOS))
        self._timer = self.create_timer(min(0.05, v['pose_timeout'] / 2), self._poll,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.health = NodeHealth(self, 'markers', 1.0 / v['rate'],
                                 deadline_s=v['pose_timeout'] + 1.0 / v['rate'])
        self.health.idle(True)  # until the first pose set
        self.get_logger().info(
            f'{n} robots on /{prefix}_<i>/pose, {v["rate"]:g} marker arrays per second on '
            f'{self._pub.topic_name} in frame {v["frame_id"]!r}')

    def _apply(self, candidate: dict) -> None:
        """Validate and take a full set of parameter values (start-up or runtime)."""
        self.params = robot_params(candidate)
        self.target = validate_target((candidate['target_x'], candidate['target_y']))

    def _reset(self) -> None:
        """Forget the run: its time origin, the next due stamp and what waits."""
        self.first_stamp_ns: int | None = None
        self._next_due_ns: int | None = None
        self._pending: PoseSet | None = None
        self._pending_since = 0.0
        self._strings: dict[int, SwitchingString] = {}
        self._metrics: dict[int, SwarmMetrics] = {}

    def _on_pose(self, index: int, data: bytes) -> None:
        decoded = self.poses_in.pose(index, data)
        if decoded is not None:
            self._offer(index, *decoded)

    def _on_pose_frame(self, data: bytes) -> None:
        decoded = self.poses_in.frame(data)
        if decoded is None:
            return
        stamp_ns, rows, robots = decoded
        fates, closed = self.poses_in.offer_frame(robots, stamp_ns, rows)
        if Offer.RESTART in fates:
            self._reset()
        self._take(closed)

    def _offer(self, index: int, stamp_ns: int, row: np.ndarray) -> None:
        fate, closed = self.poses_in.offer(index, stamp_ns, row)
        if fate is Offer.RESTART:
            self._reset()
        self._take(closed)

    def _take(self, closed: list[PoseSet]) -> None:
        """Make the first set of each period of the poses' time the one to show next."""
        for pose_set in closed:
            stamp = pose_set.stamp_ns
            if not pose_set.present.size:
                continue
            if self._next_due_ns is not None and stamp < self._next_due_ns:
                continue
            if self._pending is not None:
                self._publish()  # a newer one is due: show this one with what it has
            if self.first_stamp_ns is None:
                self.first_stamp_ns = stamp
            self._next_due_ns = (stamp // self.period_ns + 1) * self.period_ns
            self._pending = pose_set
            self._pending_since = time.monotonic()
            self.health.idle(False)
            self._try_publish()

    def _keep(self, store: dict, stamp: int, msg) -> None:
        store[stamp] = msg
        if len(store) > MAX_PENDING:
            for old in sorted(store)[:-MAX_PENDING]:
                del store[old]

    def _on_string(self, msg: SwitchingString) -> None:
        if len(msg.modes) != self.num_robots:
            self.get_logger().warn(
                f'ignored a switching string of {len(msg.modes)} bits (num_robots = '
                f'{self.num_robots})', throttle_duration_sec=5.0)
            return
        self._keep(self._strings, ns_from_time(msg.header.stamp), msg)
        self._try_publish()

    def _on_metrics(self, msg: SwarmMetrics) -> None:
        self._keep(self._metrics, ns_from_time(msg.header.stamp), msg)
        self._try_publish()

    def _poll(self) -> None:
        pose_set = self.collector.poll(time.monotonic())
        if pose_set is not None:
            self._take([pose_set])
        if self._pending is not None and \
                time.monotonic() - self._pending_since > self._values['pose_timeout']:
            self._publish()

    def _try_publish(self) -> None:
        """Publish the waiting set once the decision and the metrics of its stamp are in."""
        if self._pending is not None and self._pending.stamp_ns in self._strings \
                and self._pending.stamp_ns in self._metrics:
            self._publish()

    @staticmethod
    def _newest(store: dict, stamp: int):
        """Return the entry of `stamp`, else the newest one before it, else None."""
        if stamp in store:
            return store[stamp]
        before = [s for s in store if s < stamp]
        return store[max(before)] if before else None

    def _publish(self) -> None:
        """Publish the markers of the waiting set and drop what is older than it."""
        pose_set, self._pending = self._pending, None
        self.health.idle(True)
        if pose_set is None:  # pragma: no cover - called with a set waiting
            return
        stamp = pose_set.stamp_ns
        string = self._newest(self._strings, stamp)
        metrics = self._newest(self._metrics, stamp)
        self._strings = {s: m for s, m in self._strings.items() if s >= stamp}
        self._metrics = {s: m for s, m in self._metrics.items() if s >= stamp}
        modes = None
        if string is not None:
            modes = np.asarray(string.modes, dtype=bool)[pose_set.present]
        values = {}
        if metrics is not None:
            values = {'kappa': metrics.kappa, 'delta_tilde': metrics.delta_tilde,
                      'eta': metrics.eta}
        track = string is not None and needs_target(string.strategy)
        try:
            array = build_markers(
                poses_from_fields(pose_set.rows), modes, self.params, ids=pose_set.present,
                target=self.target if track else None,
                t=None if self.first_stamp_ns is None else (stamp - self.first_stamp_ns) * 1e-9,
                frame_id=self._values['frame_id'],
                stamp_ns=stamp, **values)
        except SwarmClfError as exc:
            self.get_logger().warn(f'no markers for stamp {stamp} ns: {exc}',
                                   throttle_duration_sec=5.0)
            self.health.drop()
            return
        self._pub.publish(array)
        self.health.step(time.monotonic() - self._pending_since)
        self.published += 1
        self.last_markers = array


def main(args=None) -> int:
    """Entry point of ``ros2 run swarm_clf_controller markers_node``."""
    return run_node(MarkersNode, package='swarm_clf_controller', name=NODE_NAME,
                    doc=__doc__, specs=node_specs(NODE_NAME), args=args)


if __name__ == '__main__':
    sys.exit(main())
