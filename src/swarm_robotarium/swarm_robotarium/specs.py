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

"""robotarium_plant's parameter table, the Robotarium's facts, and its plant record.

`PLANT` is the entry point ``robotarium_plant`` of the group ``swarm_clf.plants``
(setup.py; `swarm_ros.plant_registry`), through which the runners find this plant. This
module imports neither rps nor rclpy nodes, so listing the plants stays cheap.
"""

from __future__ import annotations

from typing import Any

from swarm_core.initial import ARENA_HEIGHT, ARENA_WIDTH
from swarm_core.params import SwarmClfError
from swarm_robotarium.rps_plant import BARRIERS, MIN_SAFETY_RADIUS
from swarm_ros.plant_registry import Plant
from swarm_ros.ros_params import Spec
from swarm_ros.wiring import plant_specs, ROBOT_SPECS

__all__ = ['BARRIER_CERTIFICATES', 'MIN_SAFETY_RADIUS', 'NODE_NAME', 'PLANT',
           'ROBOTARIUM_SPECS', 'SPECS']

NODE_NAME = 'robotarium_plant'

#: rps barrier certificates robotarium_plant can apply (rps_plant's BARRIERS).
BARRIER_CERTIFICATES = BARRIERS

#: robotarium_plant's own parameters; those of the plant protocol are swarm_ros.wiring's.
ROBOTARIUM_SPECS = {
    'arena_margin': Spec(ROBOT_SPECS['r'].default, 'Random initial poses keep their centres '
                         'this far from the edges of the Robotarium arena [m]', 0.0, 0.9,
                         read_only=True),
    'barrier_certificate': Spec('none', 'rps barrier certificate applied to the velocities: '
                                'none, unicycle, or unicycle_with_boundary (also keeps the '
                                'robots inside the arena)', choices=BARRIER_CERTIFICATES,
                                read_only=True),
    'safety_radius': Spec(MIN_SAFETY_RADIUS, 'Barrier certificate: distance the robots keep '
                          f'[m]; rps refuses less than {MIN_SAFETY_RADIUS} m',
                          MIN_SAFETY_RADIUS, 1.0, read_only=True),
}

#: Every parameter robotarium_plant declares.
SPECS = plant_specs(ROBOTARIUM_SPECS, after='bit_deadline')


def graph_parameters(config: Any) -> dict[str, Any]:
    """Return robotarium_plant's own values for a graph run: rps's barrier certificate.

    A run's `safety_radius` of None is the certificate's default, `MIN_SAFETY_RADIUS`.

    Raises:
        SwarmClfError: An `arena` other than the Robotarium's (the initial poses are
            uniform in it), or an unknown barrier certificate.

    """
    if tuple(config.arena) != (ARENA_WIDTH, ARENA_HEIGHT):
        raise SwarmClfError('arena', tuple(config.arena),
                            f'({ARENA_WIDTH}, {ARENA_HEIGHT}) with plant {NODE_NAME} '
                            '(its initial poses are uniform in the Robotarium arena)')
    if config.barrier_certificate not in BARRIER_CERTIFICATES:
        raise SwarmClfError('barrier_certificate', config.barrier_certificate,
                            'one of ' + ', '.join(BARRIER_CERTIFICATES))
    radius = config.safety_radius
    return {'barrier_certificate': config.barrier_certificate,
            'safety_radius': MIN_SAFETY_RADIUS if radius is None else radius}


#: robotarium_plant as a plant of the graph (entry point of swarm_clf.plants).
PLANT = Plant(
    name=NODE_NAME, package='swarm_robotarium', specs=SPECS,
    node_class='swarm_robotarium.plant_node:RobotariumPlantNode',
    description="the Robotarium's simulator rps (forward Euler, its arena, optional "
                'barrier certificates)',
    graph_parameters=graph_parameters, integrator='euler')
