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

"""robotarium_plant in one process, driven over its topics by a stand-in controller."""

from __future__ import annotations

import json
import time
from typing import Callable

from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.exceptions import InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Bool, String
from swarm_core.geometry import poses_from_fields, transmit_poses
from swarm_core.params import SwarmClfError, SwarmParams
from swarm_core.strategies import decide
from swarm_interfaces.msg import SwitchingString
from swarm_robotarium import specs as plant_specs
from swarm_robotarium.plant_node import main, RobotariumPlantNode
from swarm_robotarium.rps_plant import BARRIERS, initial_poses, MIN_SAFETY_RADIUS, RpsPlant
from swarm_ros import topics, wiring
from swarm_ros.executors import make_executor
from swarm_ros.messages import ns_from_time, time_from_ns
from swarm_ros.qos import CLOCK_QOS, DATA_QOS, INFO_QOS

P = SwarmParams(integrator='euler')
N = 6
W_MAX = 2 * (0.016 / 0.11) * (0.2 / 0.016)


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


def run_plant(choose: Callable, *, n: int = N, timeout: float = 60.0, **values):
    """Run robotarium_plant against a stand-in; return (plant node, stand-in)."""
    context = Context()
    rclpy.init(context=context)
    values = {'num_robots': n, 'integrator': 'euler', 'wait_for': ['stand_in'],
              'start_delay': 0.0, **values}
    try:
        stand_in = StandIn(context, n, choose)
        plant = RobotariumPlantNode(context=context, parameter_overrides=[
            Parameter(k, value=v) for k, v in values.items()])
        executor = make_executor(context)
        executor.add_node(stand_in)
        executor.add_node(plant)
        start = time.monotonic()
        while not plant.done:
            executor.spin_once(timeout_sec=0.05)
            assert time.monotonic() - start < timeout, f'stalled at step {plant.k}'
        for _ in range(10):
            executor.spin_once(timeout_sec=0.01)
        stand_in.destroy_node()
        plant.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    return plant, stand_in


def test_poses_move_as_rps_integrates_the_commanded_unicycle_velocities():
    rng = np.random.default_rng(0)
    plant, seen = run_plant(lambda k, poses: rng.random(N) < 0.6, duration=1.0, seed=4)
    steps = int(round(1.0 / 0.033))
    assert plant.k == steps and len(seen.stamps) == steps + 1
    assert seen.stamps == [k * 33_000_000 for k in range(steps + 1)]
    assert seen.clock[-1] == seen.stamps[-1]
    np.testing.assert_array_equal(seen.poses[0], transmit_poses(initial_poses(
        N, seed=4, params=P, margin=P.r)))
    for k in range(steps):
        before, bits = seen.poses[k], seen.bits[k]
        # Forward Euler over rps's 0.033 s, v and omega of each mode, omega cut to rps's
        # limit; theta wrapped (and read back from the quaternion).
        v = np.where(bits, -0.17, 0.0)
        w = np.clip(np.where(bits, -0.06 / 0.105, -0.4 / 0.105), -W_MAX, W_MAX)
        theta = before[:, 2] + 0.033 * w
        expected = np.column_stack([before[:, 0] + 0.033 * np.cos(before[:, 2]) * v,
                                    before[:, 1] + 0.033 * np.sin(before[:, 2]) * v,
                                    np.arctan2(np.sin(theta), np.cos(theta))])
        np.testing.assert_allclose(seen.poses[k + 1], expected, rtol=0.0, atol=1e-12)
    info = seen.infos[-1]
    assert info['plant'] == 'robotarium' and info['timing'] == 'lockstep'
    assert info['rps']['iterations'] == steps and info['seed'] == 4


def test_a_lockstep_run_equals_rps_driven_by_the_core_bit_for_bit():
    x0 = initial_poses(N, seed=2, params=P, margin=P.r)

    def law(k, poses):
        return decide('clf_ca', poses, P).sigma

    plant, seen = run_plant(law, duration=10.0, seed=2)
    steps = int(round(10.0 / 0.033))
    # The same law on rps directly, seeing what a PoseStamped carries.
    ref = RpsPlant(x0, P)
    poses, bits = [ref.poses], []
    for _ in range(steps):
        bits.append(law(0, transmit_poses(ref.poses)))
        ref.apply(bits[-1])
        poses.append(ref.poses)
    poses = np.stack(poses)
    np.testing.assert_array_equal(seen.poses[:, :, :2], poses[:, :, :2])
    np.testing.assert_array_equal(seen.poses[:, :, 2], transmit_poses(poses)[..., 2])
    np.testing.assert_array_equal(np.stack(seen.bits[:steps]), np.stack(bits))
    assert np.stack(bits).any() and plant.plant.errors == ref.errors


def test_rps_reports_reach_simulator_info():
    # Robots backing out of the arena (mode 1 drives backwards), and robot 3 backing
    # through robot 4, which turns on the spot.
    start = [1.4, 0.0, np.pi, -1.4, 0.3, 0.0, 0.0, 0.8, -np.pi / 2,
             0.0, 0.0, 0.0, -0.22, 0.09, 2.0, -0.6, -0.6, 1.0]
    plant, seen = run_plant(lambda k, poses: np.array([1, 1, 1, 1, 0, 0], dtype=bool),
                            duration=4.0, initial_poses=start)
    errors = seen.infos[-1]['rps']['errors']
    assert errors == plant.plant.errors.as_dict()
    # Counted from the poses the stand-in received: rps checks each step before it moves.
    x, y = seen.poses[:-1, :, 0], seen.poses[:-1, :, 1]
    outside = (x < -1.6) | (x > 1.6) | (y < -1.0) | (y > 1.0)
    assert errors['boundary'] == int(outside.sum()) > 0
    gap = np.hypot(*(seen.poses[:-1, 3, :2] - seen.poses[:-1, 4, :2]).T)
    assert errors['collision'] == int((gap <= 0.11).sum()) > 0
    assert errors['actuator'] == 0
    # Republished when the counts changed, at most once per simulated second, and last.
    counts = [i['rps']['errors']['boundary'] for i in seen.infos]
    assert counts[0] == 0 and counts == sorted(counts)
    # Then once more at the end: the run finished, with the steps it published.
    assert [i['finished'] for i in seen.infos] == [False] * (len(counts) - 1) + [True]
    assert seen.infos[-1]['published'] == plant.k + 1 and 3 <= len(counts) - 1 <= 6
    assert seen.infos[-1]['initial_poses'] == np.reshape(start, (N, 3)).tolist()


def test_barrier_certificates_are_a_parameter():
    start = [1.4, 0.0, np.pi, -1.4, 0.3, 0.0, 0.0, 0.8, -np.pi / 2,
             0.0, 0.0, 0.0, 0.3, 0.0, 2.0, -0.6, -0.6, 1.0]
    plant, seen = run_plant(lambda k, poses: np.ones(N, dtype=bool), duration=4.0,
                            initial_poses=start, barrier_certificate='unicycle_with_boundary',
                            safety_radius=0.15)
    rps = seen.infos[-1]['rps']
    assert rps['barrier_certificate'] == 'unicycle_with_boundary'
    assert rps['safety_radius'] == 0.15
    assert rps['errors']['boundary'] == 0 and plant.plant.barrier_failures == 0


def test_realtime_mode_steps_on_the_wall_clock():
    wall = time.time_ns()
    plant, seen = run_plant(lambda k, poses: np.ones(N, dtype=bool), timing_mode='realtime',
                            duration=0.5, seed=1)
    assert plant.k == int(round(0.5 / 0.033))
    assert wall <= seen.stamps[0] <= seen.stamps[-1] <= time.time_ns()
    assert not seen.clock
    assert len(seen.stamps) >= plant.k // 2


def test_the_wiring_offers_what_rps_takes():
    specs = plant_specs.SPECS
    assert tuple(specs['barrier_certificate'].choices) == BARRIERS
    assert specs['safety_radius'].low == specs['safety_radius'].default == MIN_SAFETY_RADIUS
    # The robot model is read-only, as in the simulator.
    assert all(specs[name].read_only for name in wiring.ROBOT_SPECS)
    assert plant_specs.PLANT.package == 'swarm_robotarium'
    assert plant_specs.PLANT.name == 'robotarium_plant'
    assert plant_specs.BARRIER_CERTIFICATES == BARRIERS


def test_bad_parameters_stop_the_node(capsys):
    context = Context()
    rclpy.init(context=context)
    try:
        for values, error in (({'T': 0.05}, SwarmClfError),
                              ({'safety_radius': 0.11}, InvalidParameterValueException),
                              ({'barrier_certificate': 'cbf'}, SwarmClfError),
                              ({'initial_poses': [0.0, 0.0, 0.0]}, SwarmClfError),
                              ({'initial_poses': [0.0] * 18}, SwarmClfError)):
            with pytest.raises(error):
                RobotariumPlantNode(context=context, parameter_overrides=[
                    Parameter(k, value=v) for k, v in values.items()])
    finally:
        rclpy.try_shutdown(context=context)
    assert main(['robotarium_plant', '--ros-args', '-p', 'T:=0.05']) == 2
    assert 'invalid T=0.05' in capsys.readouterr().err
