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

"""The pose and bit topics of a node for each transport (per_robot, batched or both).

Thin rclpy glue over `swarm_ros.topics` and `swarm_ros.batched`, shared by every node
that moves poses or bits, so each of them handles the three choices the same way:

- a plant (the simulator, the Robotarium plant) publishes poses with `PoseOutput` and
  takes bits with `ModeInput`; with ``both`` it takes the bits from the frame only (the
  per-robot bits are for robots that listen to them);
- the controller takes poses with `subscribe_poses` (with ``both``, from the frame only)
  and sends bits with `ModeOutput` (with ``both``, both ways);
- the recorder records every pose and bit topic, and joins poses from the frame when
  there is one.

So ``both`` gives the per-robot topics to whoever else listens (real robots, RViz), while
the graph itself runs on the frames.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping, Sequence

from geometry_msgs.msg import PoseArray, PoseStamped
import numpy as np
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import QoSProfile
from rclpy.subscription import Subscription
from std_msgs.msg import Bool
from swarm_core.params import SwarmClfError
from swarm_interfaces.msg import ModeFrame
from swarm_ros import topics
from swarm_ros.batched import decode_mode_frame, encode_mode_frame, encode_pose_array
from swarm_ros.cdr import POSE_ROW_DECODERS
from swarm_ros.messages import pose_messages
from swarm_ros.qos import DATA_QOS, SENSOR_POSE_QOS

__all__ = ['ModeInput', 'ModeOutput', 'PoseOutput', 'pose_subscription', 'subscribe_poses',
           'take_queued']


def _for_robot(callback: Callable[[int, Any], None], i: int) -> Callable[[Any], None]:
    """Return a subscription callback that hands its message to `callback` as robot i's."""
    def robot_message(msg: Any) -> None:
        callback(i, msg)
    return robot_message


class PoseOutput:
    """A plant's pose publishers: one per robot and/or the PoseArray frame."""

    def __init__(self, node: Node, n: int, prefix: str, transport: str,
                 qos: QoSProfile = DATA_QOS) -> None:
        self._robots = ([node.create_publisher(PoseStamped, topics.pose_topic(i, prefix), qos)
                         for i in range(n)] if topics.per_robot(transport) else [])
        self._frame = (node.create_publisher(PoseArray, topics.POSES_TOPIC, qos)
                       if topics.batched(transport) else None)

    @property
    def graph_publishers(self) -> list[Publisher]:
        """Return the publishers the graph's own nodes read: the frame if there is one."""
        return [self._frame] if self._frame is not None else self._robots

    def publish(self, poses: np.ndarray, t_ns: int, frame_id: str = 'world') -> None:
        """Publish poses (N, 3) [m, m, rad] sampled at `t_ns`."""
        if self._robots:
            for pub, msg in zip(self._robots, pose_messages(poses, t_ns, frame_id)):
                pub.publish(msg)
        if self._frame is not None:
            self._frame.publish(encode_pose_array(poses, t_ns, frame_id))


class ModeInput:
    """A plant's bit subscriptions: per robot (per_robot) or the frame (batched, both).

    `on_bit(i, bit)` gets a per-robot bit, `on_frame(stamp_ns, bits)` a whole frame; a
    frame of another size than N is dropped, with a warning.
    """

    def __init__(self, node: Node, n: int, prefix: str, transport: str,
                 on_bit: Callable[[int, bool], None],
                 on_frame: Callable[[int, np.ndarray], None],
                 qos: QoSProfile = DATA_QOS) -> None:
        self._node = node
        self._n = n
        self._on_frame = on_frame
        self.from_frame = topics.batched(transport)
        if self.from_frame:
            self.subscriptions = [node.create_subscription(
                ModeFrame, topics.MODES_TOPIC, self._frame, qos, raw=True)]
        else:
            self.subscriptions = [node.create_subscription(
                Bool, topics.mode_topic(i, prefix),
                _for_robot(lambda j, msg: on_bit(j, bool(msg.data)), i), qos)
                for i in range(n)]

    def _frame(self, data: bytes) -> None:
        try:
            # A frame of another N is refused from its header: an oversized one costs
            # nothing more than its arrival.
            stamp_ns, bits = decode_mode_frame(data, self._n)
        except ValueError as exc:
            self._node.get_logger().warn(f'ignored a mode frame: {exc}',
                                         throttle_duration_sec=5.0)
            return
        self._on_frame(stamp_ns, bits)


def pose_subscription(values: Mapping[str, Any]) -> tuple[
        type, QoSProfile, Callable[[bytes | bytearray | memoryview], tuple[int, np.ndarray]]]:
    """Return (message class, QoS profile, row decoder) of a node's pose parameters.

    From pose_type (PoseStamped or nav_msgs Odometry), pose_qos (reliable or sensor) and
    transport; the decoder is swarm_ros.cdr's (stamp, row) of that type.

    Raises:
        SwarmClfError: Odometry with a batched transport (its frame is a PoseArray).

    """
    pose_type = values['pose_type']
    if pose_type != topics.POSE_TYPE and topics.batched(values['transport']):
        raise SwarmClfError(
            f'parameter pose_type {pose_type} needs transport per_robot (the batched '
            "frame is a PoseArray), not {values['transport']}")
    if pose_type == topics.POSE_TYPE:
        msg_class = PoseStamped
    else:
        from nav_msgs.msg import Odometry
        msg_class = Odometry
    qos = SENSOR_POSE_QOS if values['pose_qos'] == 'sensor' else DATA_QOS
    return msg_class, qos, POSE_ROW_DECODERS[pose_type]


def subscribe_poses(node: Node, n: int, prefix: str, transport: str,
                    on_pose: Callable[[int, bytes], None], on_frame: Callable[[bytes], None],
                    qos: QoSProfile = DATA_QOS,
                    msg_class: type = PoseStamped) -> list[Subscription]:
    """Subscribe raw to the poses of `transport`; return the subscriptions.

    Per robot with per_robot, the frame only with batched and both (with both the
    per-robot poses are there for others: the frame carries the same).

    `on_pose(i, data)` gets robot i's serialized pose (`msg_class`: PoseStamped, or
    nav_msgs Odometry), `on_frame(data)` a serialized PoseArray (decode them with
    swarm_ros.cdr and swarm_ros.batched).
    """
    subs = []
    if not topics.batched(transport):
        subs += [node.create_subscription(msg_class, topics.pose_topic(i, prefix),
                                          _for_robot(on_pose, i), qos, raw=True)
                 for i in range(n)]
    if topics.batched(transport):
        subs.append(node.create_subscription(PoseArray, topics.POSES_TOPIC, on_frame, qos,
                                             raw=True))
    return subs


class ModeOutput:
    """The controller's bit publishers: one Bool per robot and/or the ModeFrame."""

    def __init__(self, node: Node, n: int, prefix: str, transport: str,
                 qos: QoSProfile = DATA_QOS) -> None:
        self._robots = ([node.create_publisher(Bool, topics.mode_topic(i, prefix), qos)
                         for i in range(n)] if topics.per_robot(transport) else [])
        self._frame = (node.create_publisher(ModeFrame, topics.MODES_TOPIC, qos)
                       if topics.batched(transport) else None)

    @property
    def publishers(self) -> list[Publisher]:
        """Return every publisher: per robot, then the frame (if any)."""
        return self._robots + ([self._frame] if self._frame is not None else [])

    def publish(self, modes: np.ndarray | Sequence[bool], t_ns: int) -> None:
        """Publish the bits `modes` (N,) of the decision stamped `t_ns`."""
        for pub, bit in zip(self._robots, modes):
            pub.publish(Bool(data=bool(bit)))
        if self._frame is not None:
            self._frame.publish(encode_mode_frame(np.asarray(modes, dtype=bool), t_ns))


def take_queued(subscription: Subscription, limit: int = 10_000) -> list[Any]:
    """Take what is queued on `subscription` now, oldest first (raw bytes if it is raw).

    rclpy hands a callback one message at a time, so a node that fell behind (a stall, a
    slow decision) would otherwise work through its backlog message by message; with
    this a callback sees everything already waiting and can act on the newest only. At
    most `limit` messages are taken.
    """
    taken: list[Any] = []
    with subscription.handle:
        while len(taken) < limit:
            entry = subscription.handle.take_message(subscription.msg_type, subscription.raw)
            if entry is None:
                break
            taken.append(entry[0])
    return taken
