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

"""The robots' poses into a node: decoded, the malformed rejected with a warning, offered.

`PoseIntake` is what the controller, the recorder and the markers do with every pose
that arrives (one robot's serialized pose, or a PoseArray frame): decode it
(`swarm_ros.cdr`, `swarm_ros.batched.pose_array_rows`), reject what cannot be decoded
(counted in `rejected`, and said in a throttled warning unless the node stays silent),
and offer the rest to the node's join: the `swarm_core.pose_sets.PoseCollector` of
sets of one stamp, or, with ``decide_on`` clock, each robot's latest pose
(`swarm_core.clocked.LatestPoses`). What the node does with each pose's fate (warn,
start a new run, record) stays the node's own.
"""

from __future__ import annotations

import time
from typing import Any, Callable, Mapping

import numpy as np
from rclpy.node import Node
from swarm_core.clocked import LatestPoses
from swarm_core.geometry import poses_from_fields
from swarm_core.pose_sets import Offer, PoseCollector, PoseSet
from swarm_ros.batched import pose_array_rows

__all__ = ['PoseIntake']

#: One serialized pose -> (stamp ns, row [x, y, qx, qy, qz, qw]); ValueError if invalid.
Decoder = Callable[[bytes | bytearray | memoryview], tuple[int, np.ndarray]]


class PoseIntake:
    """One node's intake of the poses; see the module docstring.

    Args:
        node: The node (its logger, and its clock for `latest`).
        values: Its parameters: num_robots, pose_timeout, max_stamp_jump and, where it
            has them, max_pose_age and decide_on.
        decode: The decoder of one robot's serialized pose (`transport.pose_subscription`).
        verb: How a warning names a pose it rejects (``rejected``, ``dropped``); None:
            no warning (the recorder, which records what arrives as it is).
        throttle_s: Throttle of those warnings, s.
        name_bad_robots: Also warn about the robots a frame left out (invalid poses).

    Attributes:
        collector: The join of the poses into sets of one stamp.
        latest: Each robot's latest pose, no further ahead of the node's clock than
            max_pose_age (or max_stamp_jump where the node has no max_pose_age).
        clocked: Whether poses go to `latest` (``decide_on`` clock), not to `collector`.
        rejected: Poses that could not be decoded so far (a frame's invalid robots too,
            with `name_bad_robots`); a node may count its own rejections here.

    """

    def __init__(self, node: Node, values: Mapping[str, Any], decode: Decoder, *,
                 verb: str | None = 'rejected', throttle_s: float = 2.0,
                 name_bad_robots: bool = False) -> None:
        self._node = node
        self._decode = decode
        self._verb = verb
        self._throttle_s = throttle_s
        self._name_bad_robots = name_bad_robots
        self.num_robots: int = values['num_robots']
        self.collector = PoseCollector(
            self.num_robots, values['pose_timeout'],
            max_ahead_ns=int(round(values['max_stamp_jump'] * 1e9)))
        # A pose stamped further ahead of this node's clock than a pose may be old is from
        # a clock that disagrees: refused, so it never holds its robot's slot as fresh.
        max_age_ns = int(round(values.get('max_pose_age', values['max_stamp_jump']) * 1e9))
        self.latest = LatestPoses(self.num_robots,
                                  max_ahead_ns=min(self.collector.max_ahead_ns, max_age_ns))
        self.clocked = values.get('decide_on') == 'clock'
        self.rejected = 0

    def _reject(self, count: int, text: str) -> None:
        self.rejected += count
        if self._verb is not None:
            self._node.get_logger().warn(f'{self._verb} {text}',
                                         throttle_duration_sec=self._throttle_s)

    def pose(self, index: int, data: bytes) -> tuple[int, np.ndarray] | None:
        """Return (stamp ns, row) of robot `index`'s serialized pose, or None if rejected."""
        try:
            return self._decode(data)
        except ValueError as exc:
            self._reject(1, f'pose of robot {index}: {exc}')
            return None

    def frame(self, data: bytes) -> tuple[int, np.ndarray, np.ndarray] | None:
        """Return (stamp ns, rows, robots) of a serialized PoseArray's valid poses, or None."""
        try:
            stamp_ns, rows, robots = pose_array_rows(data, self.num_robots)
        except ValueError as exc:
            self._reject(1, f'a pose frame: {exc}')
            return None
        if self._name_bad_robots and robots.size < self.num_robots:
            bad = sorted(set(range(self.num_robots)) - set(robots.tolist()))
            self._reject(len(bad), f'the poses of robots {bad[:10]} in the frame stamped '
                         f'{stamp_ns} ns: a non-finite field or a non-unit quaternion')
        return stamp_ns, rows, robots

    def offer(self, index: int, stamp_ns: int, row: np.ndarray,
              now_ns: int | None = None) -> tuple[Offer, list[PoseSet]]:
        """Offer robot `index`'s pose; return its fate and the sets it closed.

        With `clocked`, to `latest` at `now_ns` (default: the node's clock now; no set
        closes), else to `collector`.
        """
        if self.clocked:
            if now_ns is None:
                now_ns = self._node.get_clock().now().nanoseconds
            pose = poses_from_fields(row[None])[0]
            return self.latest.offer(index, stamp_ns, pose, now_ns), []
        return self.collector.offer(index, stamp_ns, row, time.monotonic())

    def offer_frame(self, robots: np.ndarray, stamp_ns: int,
                    rows: np.ndarray) -> tuple[list[Offer], list[PoseSet]]:
        """Offer a frame's poses (as `offer`, all at one clock reading); return their fates."""
        if self.clocked:
            now_ns = self._node.get_clock().now().nanoseconds
            latest = self.latest
            fates = [latest.offer(i, stamp_ns, p, now_ns)
                     for i, p in zip(robots.tolist(), poses_from_fields(rows))]
            return fates, []
        return self.collector.offer_frame(robots, stamp_ns, rows, time.monotonic())
