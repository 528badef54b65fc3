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

"""mujoco_plant in one process, driven over its topics by a stand-in controller."""

from __future__ import annotations

import json
import time
from typing import Callable

from geometry_msgs.msg import PoseStamped, TwistStamped
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Bool, String
from swarm_core.geometry import poses_from_fields, transmit_poses
from swarm_core.initial import random_poses
from swarm_core.params import SwarmClfError, SwarmParams
from swarm_core.strategies import decide
from swarm_interfaces.msg import SwitchingString
from swarm_mujoco.model import MujocoSwarm
from swarm_mujoco.plant_node import cmd_vel_topic, MujocoPlantNode
from swarm_ros import topics
from swarm_ros.executors import make_executor
from swarm_ros.messages import ns_from_time, time_from_ns
from swarm_ros.qos import CLOCK_QOS, DATA_QOS, INFO_QOS

P = SwarmParams()
N = 6


class StandIn(Node):
    """Answers each complete pose set with bits from `choose(k, poses)`, as a controller."""

    def __init__(self, context: Context, n: int, choose: Callable) -> None:
        super().__init__('stand_in', context=context)
        self.n, self.choose = n, choose
        self.steps: dict[int, np.ndarray] = {}
        self.stamps: list[int] = []
        self.bits: list[np.ndarray] = []
        self.infos: list[dict] = []
        self.clock: list[int] = []
        self._pending: dict[int, dict[int, np.ndarray]] = {}
        self._mode_pubs = [self.create_publisher(Bool, topics.mode_topic(i), DATA_QOS)
                           for i in range(n)]
        self._string_pub = self.create_publisher(
            SwitchingString, topics.SWITCHING_STRING_TOPIC, DATA_QOS)
        for i in range(n):
            self.create_subscription(PoseStamped, topics.pose_topic(i), self._pose(i),
                                     DATA_QOS)
        self.create_subscription(String, topics.SIMULATOR_INFO_TOPIC,
                                 lambda m: self.infos.append(json.loads(m.data)), INFO_QOS)
        self.create_subscription(ClockMsg, topics.CLOCK_TOPIC,
                                 lambda m: self.clock.append(ns_from_time(m.clock)),
                                 CLOCK_QOS)

    def _pose(self, index: int):
        def callback(msg: PoseStamped) -> None:
            stamp = ns_from_time(msg.header.stamp)
            q = msg.pose.orientation
            got = self._pending.setdefault(stamp, {})
            got[index] = [msg.pose.position.x, msg.pose.position.y, q.x, q.y, q.z, q.w]
            if len(got) == self.n and stamp not in self.steps:
                # One vectorised decode, as the controller decodes its pose sets.
                poses = poses_from_fields(np.array([got[i] for i in range(self.n)]))
                self.steps[stamp] = poses
                self.stamps.append(stamp)
                bits = np.asarray(self.choose(len(self.stamps) - 1, poses), dtype=bool)
                self.bits.append(bits)
                for pub, bit in zip(self._mode_pubs, bits):
                    pub.publish(Bool(data=bool(bit)))
                string = SwitchingString(modes=bits.tolist())
                string.header.stamp = time_from_ns(stamp)
                self._string_pub.publish(string)
        return callback

    @property
    def poses(self) -> np.ndarray:
        """Return the pose sets received, in order: (K, N, 3)."""
        return np.stack([self.steps[s] for s in self.stamps])


def run_plant(choose: Callable, *, n: int = N, timeout: float = 60.0,
              extra: Callable[[Context], list[Node]] = lambda context: [], **values):
    """Run mujoco_plant against a stand-in (and `extra` nodes); return (plant, stand-in)."""
    context = Context()
    rclpy.init(context=context)
    values = {'num_robots': n, 'wait_for': ['stand_in'],
              'start_delay': 0.0, **values}
    try:
        stand_in = StandIn(context, n, choose)
        plant = MujocoPlantNode(context=context, parameter_overrides=[
            Parameter(k, value=v) for k, v in values.items()])
        executor = make_executor(context)
        others = extra(context)
        executor.add_node(stand_in)
        executor.add_node(plant)
        for node in others:
            executor.add_node(node)
        start = time.monotonic()
        while not plant.done:
            executor.spin_once(timeout_sec=0.05)
            assert time.monotonic() - start < timeout, f'stalled at step {plant.k}'
        for _ in range(10):
            executor.spin_once(timeout_sec=0.01)
        for node in [stand_in, plant, *others]:
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    return plant, stand_in


def law(k: int, poses: np.ndarray) -> np.ndarray:
    """Return the bits of clf_ca (shielded), as the controller decides them."""
    return decide('clf_ca', poses, P).sigma


def test_a_lockstep_run_is_the_physics_driven_by_the_law_bit_for_bit():
    plant, seen = run_plant(law, duration=2.0, seed=3)
    steps = int(round(2.0 / P.T))
    assert plant.k == steps and len(seen.stamps) == steps + 1
    assert seen.stamps == [k * plant.period_ns for k in range(steps + 1)]
    # The same physics driven directly, the law seeing what a PoseStamped carries.
    ref = MujocoSwarm(random_poses(N, seed=3, params=P), P)
    poses, bits = [ref.poses], []
    for _ in range(steps):
        bits.append(law(0, transmit_poses(poses[-1])))
        poses.append(ref.apply(bits[-1]))
    poses = np.stack(poses)
    np.testing.assert_array_equal(seen.poses[:, :, :2], poses[:, :, :2])
    np.testing.assert_array_equal(seen.poses[:, :, 2], transmit_poses(poses)[..., 2])
    np.testing.assert_array_equal(np.stack(seen.bits[:steps]), np.stack(bits))
    assert np.stack(bits).any() and not np.stack(bits).all()
    info = seen.infos[-1]
    assert info['plant'] == 'mujoco' and info['finished'] and info['seed'] == 3
    assert info['mujoco']['substeps'] == 17
    assert info['mujoco']['contacts'] == ref.contacts.as_dict()
    assert info['mujoco']['physics']['wheel_radius'] == 0.016


def test_the_same_seed_gives_the_same_poses_bit_for_bit():
    runs = [run_plant(law, duration=1.0, seed=5)[1] for _ in range(2)]
    np.testing.assert_array_equal(runs[0].poses, runs[1].poses)
    assert runs[0].infos[-1]['run_id'] != runs[1].infos[-1]['run_id']


def test_contacts_reach_simulator_info():
    # Robots 0 and 1 back into each other (mode 1 drives backwards); the rest apart.
    start = [0.0, 0.0, 0.0, -0.13, 0.0, np.pi, 1.0, 1.0, 0.0,
             -1.0, 1.0, 0.0, 1.0, -1.0, 0.0, -1.0, -1.0, 0.0]
    plant, seen = run_plant(lambda k, poses: np.ones(N, dtype=bool), duration=2.0,
                            initial_poses=start)
    contacts = seen.infos[-1]['mujoco']['contacts']
    assert contacts['count'] >= 1 and [p[:2] for p in contacts['pairs']] == [[0, 1]]
    assert 0.0 < contacts['first_time'] < 1.0
    # Published again once the contacts changed, and at the end.
    firsts = [i['mujoco']['contacts']['count'] for i in seen.infos]
    assert firsts[0] == 0 and firsts == sorted(firsts) and len(seen.infos) >= 3


def test_latency_and_noise_are_what_a_motion_capture_gives():
    exact = run_plant(lambda k, poses: np.full(N, k % 3 == 0), duration=1.0, seed=2)[1]
    late = run_plant(lambda k, poses: np.full(N, k % 3 == 0), duration=1.0, seed=2,
                     pose_latency=2)[1]
    # Two periods late (the bits follow the steps, not the poses, so the physics is the
    # same); the first steps repeat the initial poses.
    np.testing.assert_array_equal(late.poses[3:], exact.poses[1:-2])
    np.testing.assert_array_equal(late.poses[1], exact.poses[0])
    noisy = run_plant(lambda k, poses: np.full(N, k % 3 == 0), duration=1.0, seed=2,
                      pose_noise_xy=0.002, pose_noise_theta=0.01)[1]
    error = noisy.poses[1:] - exact.poses[1:]
    error[..., 2] = np.angle(np.exp(1j * error[..., 2]))
    assert np.abs(error[..., :2]).max() <= 0.002 + 1e-9
    assert np.abs(error[..., 2]).max() <= 0.01 + 1e-6
    assert np.abs(error[..., :2]).max() > 0.001 and np.abs(error[..., 2]).max() > 0.005
    np.testing.assert_array_equal(noisy.poses[0], exact.poses[0])


def test_realtime_mode_steps_on_the_wall_clock():
    wall = time.time_ns()
    plant, seen = run_plant(lambda k, poses: np.ones(N, dtype=bool), timing_mode='realtime',
                            duration=0.5, seed=1)
    assert plant.k == int(round(0.5 / P.T))
    assert wall <= seen.stamps[0] <= seen.stamps[-1] <= time.time_ns()
    assert not seen.clock and len(seen.stamps) >= plant.k // 2


def test_cmd_vel_drives_the_wheels_in_place_of_the_bits():
    # Every bit says mode 1 (backwards on an arc, turning clockwise); every command says
    # turn on the spot anticlockwise at 2 rad/s: the commands drive.
    def commander(context: Context) -> list[Node]:
        node = Node('commander', context=context)
        pubs = [node.create_publisher(TwistStamped, cmd_vel_topic(i), DATA_QOS)
                for i in range(N)]

        def send() -> None:
            for pub in pubs:
                msg = TwistStamped()
                msg.header.stamp = node.get_clock().now().to_msg()
                msg.twist.angular.z = 2.0
                pub.publish(msg)
        node.create_timer(0.01, send)
        return [node]

    plant, seen = run_plant(lambda k, poses: np.ones(N, dtype=bool), timing_mode='realtime',
                            duration=1.0, seed=1, command_input='cmd_vel', extra=commander)
    assert plant.k == int(round(1.0 / P.T))
    moved = np.hypot(*(seen.poses[-1, :, :2] - seen.poses[0, :, :2]).T)
    turned = np.unwrap(seen.poses[:, :, 2], axis=0)[-1] - seen.poses[0, :, 2]
    # Mode 1 would have moved each robot 0.17 m and turned it by -0.57 rad.
    assert moved.max() < 0.005
    assert np.all(turned > 1.0) and np.all(turned < 2.0 * plant.k * P.T + 0.01)
    assert seen.infos[-1]['mujoco']['command_input'] == 'cmd_vel'


def test_bad_parameters_stop_the_node():
    context = Context()
    rclpy.init(context=context)
    try:
        for values in ({'caster_offset': 0.06}, {'initial_poses': [0.0] * 18}):
            with pytest.raises(SwarmClfError):
                MujocoPlantNode(context=context, parameter_overrides=[
                    Parameter(k, value=v) for k, v in values.items()])
    finally:
        rclpy.try_shutdown(context=context)
