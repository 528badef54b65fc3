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

"""controller_node's shield_margin reaches the shield: its decisions are decide's with it.

The parameter is the robust margin of `swarm_core.shield` (a bound on each pose's error
per period, e.g. mujoco_plant's declared_pose_error); 0, the default, is the exact shield.
"""

from __future__ import annotations

import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter
from swarm_clf_controller.controller_node import ControllerNode
from swarm_core.initial import random_poses
from swarm_core.params import SwarmParams
from swarm_core.pose_sets import PoseSet
from swarm_core.strategies import decide

P = SwarmParams()
N = 8
MARGIN = 0.0135


@pytest.fixture
def context():
    ctx = Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def modes_of(node: ControllerNode, poses: np.ndarray) -> np.ndarray:
    msg = node._decide(PoseSet(7, np.arange(N), np.zeros((N, 6)), np.zeros(0, np.int64)),
                       decided=poses)
    return np.array(msg.modes, dtype=bool)


def test_the_controller_decides_with_its_shield_margin(context):
    node = ControllerNode(context=context, parameter_overrides=[
        Parameter('num_robots', value=N), Parameter('shield_margin', value=MARGIN)])
    plain = ControllerNode(context=context, parameter_overrides=[
        Parameter('num_robots', value=N)])
    try:
        assert plain.get_parameter('shield_margin').value == 0.0
        differ = 0
        for seed in range(20):
            poses = random_poses(N, seed=seed, width=0.4, height=0.4,
                                 min_spacing=P.d_safe, params=P)
            robust = decide('clf_ca', poses, P, shield_margin=MARGIN).sigma
            np.testing.assert_array_equal(modes_of(node, poses), robust)
            exact = modes_of(plain, poses)
            np.testing.assert_array_equal(exact, decide('clf_ca', poses, P).sigma)
            differ += int((exact != robust).any())
        assert differ > 0  # the margin changed some decisions
        # Without the shield the margin is not applied (and not an error).
        assert node.set_parameters([Parameter('shield', value=False)])[0].successful
        poses = random_poses(N, seed=0, width=0.45, height=0.45, params=P)
        np.testing.assert_array_equal(modes_of(node, poses),
                                      decide('clf_ca', poses, P, shield=False).sigma)
        refused, = node.set_parameters([Parameter('shield_margin', value=-0.01)])
        assert not refused.successful
    finally:
        node.destroy_node()
        plain.destroy_node()
