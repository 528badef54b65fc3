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

"""The lockstep graph on robotarium_plant (rps) equals the core driving rps directly."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from swarm_analysis.run_data import read_run
from swarm_bringup.graph import GraphConfig, node_parameters
from swarm_bringup.lockstep import run_graph
from swarm_core.geometry import transmit_poses
from swarm_core.params import SwarmClfError, SwarmParams
from swarm_core.strategies import decide
from swarm_robotarium.rps_plant import ARENA, initial_poses, RpsPlant

N = 6
DURATION = 10.0
PARAMS = SwarmParams(integrator='euler')


def core_on_rps(steps: int, seed: int, bounds=None):
    """Return (poses (K + 1, N, 3), modes (K, N), rps) of clf_ca driving rps directly.

    The law sees what a PoseStamped carries (theta through the quaternion), as the
    controller does.
    """
    ref = RpsPlant(initial_poses(N, seed=seed, params=PARAMS, margin=PARAMS.r), PARAMS)
    poses, modes = [ref.poses], []
    for _ in range(steps):
        modes.append(decide('clf_ca', transmit_poses(ref.poses), PARAMS, bounds=bounds).sigma)
        ref.apply(modes[-1])
        poses.append(ref.poses)
    return np.stack(poses), np.stack(modes), ref


@pytest.mark.parametrize('transport', ['per_robot', 'batched'])
def test_the_graph_on_rps_equals_the_core_on_rps_bit_for_bit(tmp_path, transport):
    steps = int(round(DURATION / PARAMS.T))
    result = run_graph(GraphConfig(
        plant='robotarium_plant', num_robots=N, duration=DURATION, seed=3, params=PARAMS,
        transport=transport, bag_dir=str(tmp_path), run_name=transport))
    assert result.steps == steps
    run = read_run(result.bag_path)
    assert run.complete and not run.warnings, run.warnings
    counts = Counter(run.topic_counts)
    frames = steps + 1 if transport == 'batched' else 0
    assert counts['/swarm/poses'] == frames and counts['/swarm/modes'] == frames
    assert counts['/robot_0/pose'] == steps + 1 - frames
    poses, modes, ref = core_on_rps(steps, seed=3)
    assert modes.any() and not modes.all()
    np.testing.assert_array_equal(run.switching.modes[:steps], modes)
    np.testing.assert_array_equal(run.poses[:, :, :2], poses[:, :, :2])
    np.testing.assert_array_equal(run.poses[:, :, 2], transmit_poses(poses)[..., 2])
    # The plant's description of the run: rps's own counts, the same as the reference's.
    info = result.plant_info
    assert info['plant'] == 'robotarium' and info['rps']['iterations'] == steps
    assert info['rps']['errors'] == ref.errors.as_dict()
    assert info['run_id'] == run.run_info['run_id']


def test_the_controller_gets_the_shield_rectangle_and_the_plant_the_barrier():
    bounds = (ARENA.xmin, ARENA.xmax, ARENA.ymin, ARENA.ymax)
    values = node_parameters(GraphConfig(
        plant='robotarium_plant', params=PARAMS, bounds=bounds, bounds_margin=PARAMS.r,
        barrier_certificate='unicycle_with_boundary', safety_radius=0.15))
    assert set(values) == {'robotarium_plant', 'controller_node', 'metrics_node',
                           'markers_node'}
    assert values['controller_node']['bounds'] == [-1.6, 1.6, -1.0, 1.0]
    assert values['controller_node']['bounds_margin'] == PARAMS.r
    assert values['robotarium_plant']['barrier_certificate'] == 'unicycle_with_boundary'
    assert values['robotarium_plant']['safety_radius'] == 0.15
    assert 'bounds' not in node_parameters(GraphConfig())['controller_node']
    with pytest.raises(SwarmClfError, match='barrier_certificate'):
        node_parameters(GraphConfig(barrier_certificate='unicycle'))
    with pytest.raises(SwarmClfError, match='plant'):
        node_parameters(GraphConfig(plant='gazebo'))
    with pytest.raises(SwarmClfError, match='arena'):
        node_parameters(GraphConfig(plant='robotarium_plant', arena=(4.0, 4.0)))


def test_the_shield_rectangle_keeps_the_graph_on_rps_inside_the_arena(tmp_path):
    # From seed 0, clf_ca takes robots out of the arena within 10 s; with the arena less
    # r as the controller's bounds, the graph is the core with the same bounds, and rps
    # counts no error.
    from swarm_core.shield import Bounds
    steps = int(round(DURATION / PARAMS.T))
    assert core_on_rps(steps, seed=0)[2].errors.boundary > 0
    bounds = (ARENA.xmin, ARENA.xmax, ARENA.ymin, ARENA.ymax)
    result = run_graph(GraphConfig(
        plant='robotarium_plant', num_robots=N, duration=DURATION, seed=0, params=PARAMS,
        bounds=bounds, bounds_margin=PARAMS.r, bag_dir=str(tmp_path), run_name='shield'))
    run = read_run(result.bag_path)
    poses, modes, ref = core_on_rps(steps, seed=0, bounds=Bounds(*bounds, PARAMS.r))
    np.testing.assert_array_equal(run.switching.modes[:steps], modes)
    np.testing.assert_array_equal(run.poses[:, :, :2], poses[:, :, :2])
    assert result.plant_info['rps']['errors'] == ref.errors.as_dict()
    assert ref.errors.total == 0


def test_swarm_experiment_runs_on_the_plant_it_is_given(tmp_path):
    from swarm_bringup.experiment import main, run_experiment
    paths = run_experiment(name='rps', runs=1, duration=1.0, params=PARAMS,
                           plant='robotarium_plant', barrier_certificate='unicycle',
                           bag_dir=str(tmp_path), workers=1, progress=False)
    info = read_run(paths[0]).run_info['simulator']  # the plant's first description
    assert info['plant'] == 'robotarium'
    assert info['rps']['barrier_certificate'] == 'unicycle'
    # rps's barrier certificates need rps: refused with simulator_node, before any run.
    assert main(['--name', 'x', '--bag-dir', str(tmp_path), '--barrier', 'unicycle',
                 '--no-analysis']) == 2
    assert not (tmp_path / 'x').exists()
