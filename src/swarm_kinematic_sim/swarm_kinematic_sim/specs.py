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

"""simulator_node's parameter table, and its record as a plant of the graph.

`PLANT` is the entry point ``simulator_node`` of the group ``swarm_clf.plants``
(setup.py; `swarm_ros.plant_registry`), through which the runners find this plant.
"""

from __future__ import annotations


from swarm_core.initial import ARENA_HEIGHT, ARENA_WIDTH
from swarm_ros.plant_registry import arena_parameters, Plant
from swarm_ros.ros_params import Spec
from swarm_ros.wiring import plant_specs

__all__ = ['NODE_NAME', 'PLANT', 'SIMULATOR_SPECS', 'SPECS']

NODE_NAME = 'simulator_node'

#: simulator_node's own parameters; those of the plant protocol are swarm_ros.wiring's.
SIMULATOR_SPECS = {
    'arena_width': Spec(ARENA_WIDTH, 'Width of the initial-position rectangle [m]', 0.0, 1e4,
                        read_only=True),
    'arena_height': Spec(ARENA_HEIGHT, 'Height of the initial-position rectangle [m]', 0.0,
                         1e4, read_only=True),
}

#: Every parameter simulator_node declares.
SPECS = plant_specs(SIMULATOR_SPECS)


#: simulator_node as a plant of the graph (entry point of swarm_clf.plants).
PLANT = Plant(
    name=NODE_NAME, package='swarm_kinematic_sim', specs=SPECS,
    node_class='swarm_kinematic_sim.simulator_node:SimulatorNode',
    description='the core dynamics (exact arcs or Euler); initial poses in the arena',
    graph_parameters=arena_parameters(NODE_NAME))
