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

"""A realtime plant falls back to mode 0 for a robot whose bit missed its deadline."""

from __future__ import annotations

import time

from geometry_msgs.msg import PoseArray
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from swarm_interfaces.msg import ModeFrame
from swarm_kinematic_sim.simulator_node import SimulatorNode
from swarm_ros import topics
from swarm_ros.batched import decode_pose_array, encode_mode_frame
from swarm_ros.qos import DATA_QOS

N = 4


class Answerer(Node):
    """A controller stand-in: all robots in mode 1 on each pose frame, until silenced."""

    def __init__(self, context: Context, stale: bool = False) -> None:
        super().__init__('answerer', context=context)
        self.silent = False
        self.stale = stale
        self.frames: list[tuple[int, np.ndarray, bool]] = []
        self._pub = self.create_publisher(ModeFrame, topics.MODES_TOPIC, DATA_QOS)
        self.create_subscription(PoseArray, topics.POSES_TOPIC, self._on_poses, DATA_QOS,
                                 raw=True)
        self._previous = None

    def _on_poses(self, data: bytes) -> None:
        stamp, poses = decode_pose_array(data)
        self.frames.append((stamp, poses[:, :2].copy(), self.silent))
        if self.silent:
            return
        # stale: answer the previous step's stamp, a decision one period late.
        answer = self._previous if self.stale else stamp
        self._previous = stamp
        if answer is not None:
            self._pub.publish(encode_mode_frame(np.ones(N, dtype=bool), answer))


def _run(bit_deadline: int, *, stale: bool = False, seconds: float = 1.2):
    context = Context()
    rclpy.init(context=context)
    try:
        answerer = Answerer(context, stale=stale)
        plant = SimulatorNode(context=context, parameter_overrides=[
            Parameter(k, value=v) for k, v in {
                'num_robots': N, 'timing_mode': 'realtime', 'transport': 'batched',
                'duration': 0.0, 'bit_deadline': bit_deadline}.items()])
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(answerer)
        executor.add_node(plant)
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            if not answerer.silent and time.monotonic() > end - seconds / 2:
                answerer.silent = True
            executor.spin_once(timeout_sec=0.01)
        return answerer.frames, plant.fallbacks
    finally:
        rclpy.try_shutdown(context=context)


def _moved(frames, silent: bool) -> list[float]:
    """Return how far the robots moved between consecutive frames of one phase."""
    chosen = [(s, xy) for s, xy, quiet in frames if quiet == silent]
    return [float(np.abs(b - a).max()) for (_, a), (_, b) in zip(chosen, chosen[1:])]


@pytest.mark.parametrize('deadline', [1, 0])
def test_robots_stop_translating_once_their_bits_stop(deadline):
    frames, fallbacks = _run(deadline)
    answered, silent = _moved(frames, False), _moved(frames, True)
    assert len(answered) > 5 and len(silent) > 5
    # While bits come, mode 1 moves every robot along its arc.
    assert np.median(answered) > 1e-3
    # Silent: with a deadline every robot rotates in place from the next step on, while
    # without one (0) it keeps its last bit, mode 1, and goes on moving.
    if deadline:
        assert max(silent[2:]) == 0.0 and fallbacks >= len(silent) - 2
    else:
        assert min(silent) > 1e-3 and fallbacks == 0


def test_a_frame_answering_an_older_step_is_not_fresh():
    frames, fallbacks = _run(1, stale=True, seconds=0.8)
    answered = _moved(frames, False)
    # Every decision comes one step late: none is applied, the robots only rotate.
    assert len(answered) > 5 and max(answered) == 0.0 and fallbacks > 5
    frames, fallbacks = _run(2, stale=True, seconds=0.8)
    # Two periods allowed: the late decisions count, and the robots move.
    assert np.median(_moved(frames, False)) > 1e-3


def test_a_realtime_plant_offers_no_clock_it_never_publishes():
    context = Context()
    rclpy.init(context=context)
    try:
        plant = SimulatorNode(context=context, parameter_overrides=[
            Parameter('timing_mode', value='realtime'), Parameter('duration', value=0.0)])
        lockstep = SimulatorNode(context=context, namespace='/other')
        assert plant.count_publishers('/clock') == 1  # the lockstep one, in /other
        assert [e.node_namespace for e in plant.get_publishers_info_by_topic('/clock')] == [
            '/other']
        lockstep.destroy_node()
        plant.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


def test_every_strategy_is_named_in_the_parameter_description():
    from swarm_core.strategies import STRATEGIES
    from swarm_clf_controller.specs import CONTROLLER_SPECS
    text = CONTROLLER_SPECS['strategy'].description
    assert all(name in text for name in STRATEGIES), text
