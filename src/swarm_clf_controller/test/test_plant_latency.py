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

"""controller_node's plant_latency: it decides on late poses brought forward.

The plant is the kinematic simulator with a pose latency, as mujoco_plant's pose_latency
gives it: at step k it publishes its poses of step k - L (the initial poses before step
L). Both nodes run in one process, in lockstep, over their topics.
"""

from __future__ import annotations

from collections import deque
import time

import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter
from swarm_clf_controller.control import plant_latency
from swarm_clf_controller.controller_node import ControllerNode
from swarm_clf_controller.specs import node_specs
from swarm_core.dynamics import step
from swarm_core.geometry import transmit_poses, wrap_angle
from swarm_core.latency import PlantLatency
from swarm_core.params import SwarmClfError, SwarmParams
from swarm_core.strategies import decide
from swarm_kinematic_sim.simulator_node import SimulatorNode
from swarm_ros.executors import make_executor

P = SwarmParams()
N = 6
LATENCY = 2
DURATION = 2.0


class LateSimulator(SimulatorNode):
    """The kinematic simulator, its poses published `latency` steps late."""

    def __init__(self, latency: int, **kwargs) -> None:
        self.latency = latency
        self.true: list[np.ndarray] = []
        self.published: list[np.ndarray] = []
        self.applied: list[np.ndarray] = []
        self._late: deque[np.ndarray] = deque(maxlen=latency)
        super().__init__(**kwargs)

    def advance(self, modes: np.ndarray) -> np.ndarray:
        """Integrate the true poses; return those of `latency` steps ago."""
        if not self.true:
            self.true.append(self.poses.copy())
            self.published.append(self.poses.copy())
            self._late.extend([self.poses.copy()] * self.latency)
        self.applied.append(np.asarray(modes, dtype=bool).copy())
        self.true.append(step(self.true[-1], modes, self.params))
        self.published.append(self._late[0])
        self._late.append(self.true[-1])
        return self.published[-1]


def run(latency: int, plant_latency_value: int) -> LateSimulator:
    """Run the controller (plant_latency) against the late simulator; return the plant."""
    context = Context()
    rclpy.init(context=context)
    try:
        controller = ControllerNode(context=context, parameter_overrides=[
            Parameter('num_robots', value=N),
            Parameter('plant_latency', value=plant_latency_value)])
        plant = LateSimulator(latency, context=context, parameter_overrides=[
            Parameter('num_robots', value=N), Parameter('seed', value=4),
            Parameter('duration', value=DURATION), Parameter('start_delay', value=0.0),
            Parameter('wait_for', value=['controller_node'])])
        executor = make_executor(context)
        executor.add_node(controller)
        executor.add_node(plant)
        start = time.monotonic()
        while not plant.done:
            executor.spin_once(timeout_sec=0.05)
            assert time.monotonic() - start < 120.0, f'stalled at step {plant.k}'
        controller.destroy_node()
        plant.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    return plant


def test_the_controller_decides_on_the_late_poses_brought_forward():
    plant = run(LATENCY, LATENCY)
    steps = int(round(DURATION / P.T))
    assert len(plant.applied) == steps
    bits = np.stack(plant.applied)
    assert bits.any() and not bits.all()
    # What the controller must have decided on: each published pose set (as a PoseStamped
    # carries it) brought forward through the bits the plant applied since.
    brought = PlantLatency(P, LATENCY, N)
    differ = 0
    for k in range(steps):
        seen = brought.predict(transmit_poses(plant.published[k]))
        np.testing.assert_array_equal(bits[k], decide('clf_ca', seen, P).sigma)
        # It is the true pose of step k, to the heading's transmission (a quaternion,
        # wrapped: its cosine and sine may differ in the last bit).
        true = plant.true[k]
        np.testing.assert_allclose(seen[:, :2], true[:, :2], rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(wrap_angle(seen[:, 2] - true[:, 2]), 0.0, atol=1e-12)
        brought.record(bits[k])
        late = decide('clf_ca', transmit_poses(plant.published[k]), P).sigma
        differ += int((late != bits[k]).any())
    assert differ > 0  # on the late poses themselves it would have decided otherwise


def test_without_plant_latency_the_controller_decides_on_the_late_poses():
    plant = run(LATENCY, 0)
    bits = np.stack(plant.applied)
    for k in range(len(bits)):
        np.testing.assert_array_equal(
            bits[k], decide('clf_ca', transmit_poses(plant.published[k]), P).sigma)


def test_plant_latency_needs_decide_on_stamps():
    values = {name: spec.default for name, spec in node_specs('controller_node').items()}
    assert values['plant_latency'] == 0 and plant_latency(values, P) is None
    values.update(plant_latency=2, decide_on='clock')
    with pytest.raises(SwarmClfError, match='plant_latency.*decide_on'):
        plant_latency(values, P)
    values.update(decide_on='stamps', compensate=True, pose_delay=1)
    assert plant_latency(values, P).latency == 2  # composes with the imperfect links
