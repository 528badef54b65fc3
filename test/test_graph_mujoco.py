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

"""The lockstep graph (recorder, controller and plant in one process) on the MuJoCo plant.

The plant is found through its entry point (group swarm_clf.plants) as any other.
"""

from __future__ import annotations

from swarm_bringup.graph import GraphConfig
from swarm_bringup.lockstep import plant_class, run_graph
from swarm_core.params import SwarmParams
from swarm_mujoco.plant_node import MujocoPlantNode

N = 4
P = SwarmParams()


def test_the_lockstep_runner_runs_the_graph_on_mujoco(tmp_path):
    assert plant_class('mujoco_plant') is MujocoPlantNode
    result = run_graph(GraphConfig(plant='mujoco_plant', num_robots=N, duration=1.0, seed=4,
                                   record=False, run_name='mujoco',
                                   bag_dir=str(tmp_path / 'bags')), log_level='warn')
    assert result.steps == int(round(1.0 / P.T))
    assert result.plant_info['plant'] == 'mujoco'
    assert result.plant_info['mujoco']['contacts']['count'] == 0
    assert result.decisions >= result.steps and result.final_metrics is not None
