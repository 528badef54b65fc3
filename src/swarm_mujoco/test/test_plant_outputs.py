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

"""mujoco_plant's outputs in one process: sensor-data poses and wheel odometry."""

from __future__ import annotations

import time

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Bool
from swarm_core.geometry import poses_from_fields
from swarm_core.params import SwarmClfError, SwarmParams
from swarm_interfaces.msg import SwitchingString
from swarm_mujoco.plant_node import MujocoPlantNode, odom_topic
from swarm_ros import topics
from swarm_ros.cdr import pose_row
from swarm_ros.executors import make_executor
from swarm_ros.messages import ns_from_time, time_from_ns
from swarm_ros.qos import DATA_QOS
from swarm_ros.transport import pose_subscription, subscribe_poses

P = SwarmParams()
N = 6

#: Wheel odometry against the true poses over 3 s of held modes (seed 3, no contact):
#: measured 7.2 mm and 0.037 rad (test_odometry.py); with the wheels swapped 0.67 m.
POSITION_BOUND = 0.02
HEADING_BOUND = 0.1


def plant_node(context: Context, **values) -> MujocoPlantNode:
    """Return a mujoco_plant of N robots with `values`."""
    values = {'num_robots': N, 'start_delay': 0.0, **values}
    return MujocoPlantNode(context=context, parameter_overrides=[
        Parameter(k, value=v) for k, v in values.items()])


def publisher_of(node: Node, topic: str):
    """Return `node`'s publisher on `topic` (fully qualified)."""
    return next(p for p in node.publishers if p.topic_name == topic)


def test_sensor_poses_reach_sensor_subscribers_and_do_not_match_reliable_ones():
    context = Context()
    rclpy.init(context=context)
    try:
        plant = plant_node(context, timing_mode='realtime', pose_qos='sensor', duration=0.0)
        listener = Node('controller_node', context=context)
        # A controller's (and metrics_node's) pose subscriptions with pose_qos sensor.
        msg_class, qos, decode = pose_subscription(
            {'pose_type': topics.POSE_TYPE, 'pose_qos': 'sensor', 'transport': 'per_robot'})
        received: list[list[np.ndarray]] = [[] for _ in range(N)]
        subscribe_poses(listener, N, topics.DEFAULT_PREFIX, 'per_robot',
                        lambda i, data: received[i].append(decode(data)[1]),
                        lambda data: None, qos, msg_class)
        # A reliable one, as the graph's own nodes take poses by default.
        refused: list = []
        reliable: list = []
        listener.create_subscription(
            PoseStamped, topics.pose_topic(0), reliable.append, DATA_QOS,
            event_callbacks=SubscriptionEventCallbacks(incompatible_qos=refused.append))
        executor = make_executor(context)
        executor.add_node(plant)
        executor.add_node(listener)
        start = time.monotonic()
        while not (refused and min(len(r) for r in received) >= 3):
            executor.spin_once(timeout_sec=0.05)
            assert time.monotonic() - start < 30.0, 'no sensor poses, or no QoS refusal'
        pub = publisher_of(plant, '/' + topics.pose_topic(0))
        # Two readers on the topic, of which the publisher matched the best-effort one.
        assert len(plant.get_subscriptions_info_by_topic(pub.topic_name)) == 2
        assert pub.get_subscription_count() == 1
        assert not reliable
        rows = np.array([r[-1] for r in received])
        assert np.all(np.isfinite(rows)) and plant.k >= 3
        plant.destroy_node()
        listener.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


def test_sensor_poses_are_refused_in_lockstep():
    context = Context()
    rclpy.init(context=context)
    try:
        with pytest.raises(SwarmClfError, match='pose_qos.*timing_mode'):
            plant_node(context, pose_qos='sensor')
    finally:
        rclpy.try_shutdown(context=context)


class OdometryStandIn(Node):
    """Answers each pose set with held bits once the odometry of every robot is matched."""

    def __init__(self, context: Context, modes: np.ndarray) -> None:
        super().__init__('stand_in', context=context)
        self.modes = modes
        self.poses: dict[int, np.ndarray] = {}
        self.odometry: dict[int, dict[int, np.ndarray]] = {}
        self.odometry_count = np.zeros(N, dtype=int)
        self.frames: set[tuple[str, str]] = set()
        self.plant: Node | None = None
        self._got: dict[int, dict[int, np.ndarray]] = {}
        self._mode_pubs = [self.create_publisher(Bool, topics.mode_topic(i), DATA_QOS)
                           for i in range(N)]
        self._string_pub = self.create_publisher(
            SwitchingString, topics.SWITCHING_STRING_TOPIC, DATA_QOS)
        for i in range(N):
            self.create_subscription(PoseStamped, topics.pose_topic(i), self._pose(i),
                                     DATA_QOS, raw=True)
            self.create_subscription(Odometry, odom_topic(i), self._odom(i), DATA_QOS)

    def _odom(self, index: int):
        def callback(msg: Odometry) -> None:
            self.odometry_count[index] += 1
            self.frames.add((msg.header.frame_id, msg.child_frame_id))
            pose, q = msg.pose.pose.position, msg.pose.pose.orientation
            self.odometry.setdefault(ns_from_time(msg.header.stamp), {})[index] = np.array(
                [pose.x, pose.y, q.x, q.y, q.z, q.w])
        return callback

    def _matched(self) -> bool:
        """Return whether every odometry topic is matched both ways (no message lost)."""
        return self.plant is not None and all(
            publisher_of(self.plant, '/' + odom_topic(i)).get_subscription_count() >= 1
            for i in range(N)) and all(
            s.get_publisher_count() >= 1 for s in self.subscriptions
            if s.topic_name.endswith('/odom'))

    def _pose(self, index: int):
        def callback(data: bytes) -> None:
            stamp, row = pose_row(data)
            got = self._got.setdefault(stamp, {})
            got[index] = row
            if len(got) < N or stamp in self.poses or not self._matched():
                return  # the plant publishes an unanswered step again
            self.poses[stamp] = poses_from_fields(np.array([got[i] for i in range(N)]))
            for pub, bit in zip(self._mode_pubs, self.modes):
                pub.publish(Bool(data=bool(bit)))
            string = SwitchingString(modes=self.modes.tolist())
            string.header.stamp = time_from_ns(stamp)
            self._string_pub.publish(string)
        return callback


def test_wheel_odometry_follows_the_true_poses_once_per_step():
    context = Context()
    rclpy.init(context=context)
    try:
        # Held modes: half the robots spin on the spot, half back on an arc.
        stand_in = OdometryStandIn(context, np.arange(N) % 2 == 1)
        plant = plant_node(context, odometry=True, duration=3.0, seed=3,
                           wait_for=['stand_in'], resend_period=0.2)
        stand_in.plant = plant
        executor = make_executor(context)
        executor.add_node(stand_in)
        executor.add_node(plant)
        start = time.monotonic()
        while not plant.done:
            executor.spin_once(timeout_sec=0.05)
            assert time.monotonic() - start < 120.0, f'stalled at step {plant.k}'
        while stand_in.odometry_count.sum() < N * plant.k \
                and time.monotonic() - start < 120.0:
            executor.spin_once(timeout_sec=0.05)
        steps = int(round(3.0 / P.T))
        assert plant.k == steps
        assert stand_in.odometry_count.tolist() == [steps] * N
        assert stand_in.frames == {('odom', f'robot_{i}/base_link') for i in range(N)}
        assert plant.physics.contacts.count == 0
        # Stamped as the poses of the same step, which are the physics' (no latency).
        stamps = sorted(stand_in.odometry)
        assert stamps == [k * plant.period_ns for k in range(1, steps + 1)]
        worst = np.zeros(2)
        for stamp in stamps:
            odom = poses_from_fields(np.array([stand_in.odometry[stamp][i]
                                               for i in range(N)]))
            true = stand_in.poses[stamp]
            error = odom - true
            error[:, 2] = np.angle(np.exp(1j * error[:, 2]))
            worst = np.maximum(worst, [np.hypot(*error[:, :2].T).max(),
                                       np.abs(error[:, 2]).max()])
        assert worst[0] < POSITION_BOUND and worst[1] < HEADING_BOUND
        stand_in.destroy_node()
        plant.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
