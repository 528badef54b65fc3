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

"""The real robots' path closed loop on the physics: controller -> cmd_vel -> MuJoCo.

The graph of a lockstep run (recorder, controller, mujoco_plant) plus swarm_robots'
cmd_vel_adapter, in one process on one executor. The plant takes ``command_input``
cmd_vel: its wheels follow the adapter's TwistStamped commands, and the mode bits only
pace the protocol. The swarm must aggregate (kappa = 1) with no physical contact between
robot bodies (the plant's count, in the bag's last /swarm/simulator_info) and no
distance-based collision (centres closer than 2 r), as swarm_analysis reads the bag.

Timing. The plant advances as soon as it holds every bit of step k; the adapter turns
each bit into a command as it gets it, so a command can arrive after its bit and act one
period late (the plant's docstring says so), or, until discovery matched the adapter to
the plant, not at all (the robot holds its last command, zero at first). A command
cannot be later than that: the adapter sent it before the plant published the poses
that the next bits answer. A period's command replaced by the one before it (or by
zero) moves a centre at most v_max T off the path the shield predicted from the
measured poses, which is what one period of pose latency does; so the controller's
shield takes mujoco_plant's declared bound for a latency of one period as its margin
(`declared_pose_error(P, latency=1)`). Which commands come late depends on the order of
delivery; the test asserts what holds for every such order.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from rclpy.context import Context
from rclpy.parameter import Parameter
from swarm_analysis.run_data import PhysicalContacts, read_run
from swarm_analysis.summary import summarize, summarize_run
from swarm_bringup.graph import GraphConfig
from swarm_bringup.lockstep import run_graph
from swarm_core.initial import random_poses
from swarm_core.metrics import kappa
from swarm_core.params import SwarmParams
from swarm_mujoco.mismatch import declared_pose_error
from swarm_robots.cmd_vel_adapter import CmdVelAdapter
from swarm_robots.specs import ADAPTER_SHARED

P = SwarmParams()
N = 5
SEED = 3
ARENA = (0.9, 0.7)
DURATION = 12.0
#: One period of pose latency: what a command one period late costs (module docstring).
MARGIN = declared_pose_error(P, latency=1)


def adapter(context: Context, values: dict) -> CmdVelAdapter:
    """Return the cmd_vel_adapter of the run: the controller's robot model and topics."""
    robot = values['controller_node']
    shared = {name: robot[name] for name in ADAPTER_SHARED if name in robot}
    return CmdVelAdapter(context=context,
                         parameter_overrides=[Parameter(k, value=v) for k, v in shared.items()])


@pytest.fixture(scope='module')
def cmd_vel_run(tmp_path_factory):
    """One clf_ca run of N robots on the physics plant over the cmd_vel path."""
    bag_dir = tmp_path_factory.mktemp('bags')
    config = GraphConfig(plant='mujoco_plant', num_robots=N, strategy='clf_ca', seed=SEED,
                         arena=ARENA, duration=DURATION, bag_dir=str(bag_dir),
                         run_name='cmd_vel', plant_options={'command_input': 'cmd_vel'},
                         controller_options={'shield_margin': MARGIN})
    result = run_graph(config, log_level='warn', extra_nodes=[adapter])
    return result, read_run(result.bag_path)


def test_the_start_is_apart_and_the_plant_is_driven_by_cmd_vel(cmd_vel_run):
    result, run = cmd_vel_run
    start = random_poses(N, seed=SEED, width=ARENA[0], height=ARENA[1], params=P)
    np.testing.assert_array_equal(np.asarray(result.plant_info['initial_poses']), start)
    assert kappa(start, P.r) < 1.0
    # The wheels follow the adapter's commands only (the bits just pace the protocol): the
    # swarm that aggregates below moved by cmd_vel, from a start that is not a cluster.
    assert result.plant_info['mujoco']['command_input'] == 'cmd_vel'
    assert not np.allclose(run.poses[-1], run.poses[0])
    assert result.steps == int(round(DURATION / P.T))
    assert run.poses.shape == (result.steps + 1, N, 3)


def test_the_cmd_vel_path_aggregates_without_contact(cmd_vel_run):
    result, run = cmd_vel_run
    line = summarize_run(run)
    assert line.complete and line.metrics_mismatches == 0
    # kappa = 1 reached, and held at the end.
    assert math.isfinite(line.time_to_kappa1) and line.time_to_kappa1 < DURATION
    assert line.kappa == 1.0
    # No distance-based collision, and no contact between the bodies in the physics.
    assert line.collisions == 0 and line.min_distance > 2.0 * P.r
    assert run.contacts == PhysicalContacts(0, 0, None, ())
    assert result.plant_info['mujoco']['contacts']['steps'] == 0
    (group,) = summarize([line]).groups
    assert (group.runs_kappa1, group.runs_with_collision) == (1, 0)
    assert (group.contacts_total, group.runs_with_contact) == (0, 0)
