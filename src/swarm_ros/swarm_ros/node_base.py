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

"""The start-up every swarm node shares: its parameter table taken, N and the prefix (glue).

`SwarmNode.take_parameters` is the prologue of the controller, the recorder, the markers,
the plants (`swarm_ros.plant.PlantNode`) and the cmd_vel adapter, in this order: the
`Spec` table is declared (`swarm_ros.ros_params.declare`: ranges, types, choices), the
full set of values is validated and taken by the node's own `_apply` (the rules across
parameters), the same `_apply` guards every runtime change (`install_guard`), and the
shared robot table's ``num_robots`` and ``robot_prefix`` (checked, `topics.check_prefix`)
become `num_robots` and `prefix`. Whatever fails raises before the node subscribes or
publishes anything.
"""

from __future__ import annotations

from typing import Any

from rclpy.node import Node
from swarm_ros import topics
from swarm_ros.ros_params import declare, install_guard, Spec

__all__ = ['SwarmNode']


class SwarmNode(Node):
    """A node whose parameters are a `Spec` table; see the module docstring.

    Attributes:
        num_robots: N, from the parameter ``num_robots``.
        prefix: The robots' topic prefix, from ``robot_prefix`` (checked).

    """

    _specs: dict[str, Spec]
    _values: dict[str, Any]
    num_robots: int
    prefix: str

    def take_parameters(self, specs: dict[str, Spec]) -> dict[str, Any]:
        """Declare `specs`, validate them with `_apply`, guard every change; return the values.

        The values returned are the node's ``_values``, kept up to date by the guard.

        Raises:
            rclpy.exceptions.ParameterException: A value out of its range or of the
                wrong type.
            SwarmClfError: A value not one of its choices, or refused by `_apply`.
            ValueError: robot_prefix is not a valid namespace prefix.

        """
        self._specs = specs
        self._values = declare(self, specs)
        self._apply(self._values)
        install_guard(self, specs, self._values, self._apply)
        self.num_robots = self._values['num_robots']
        self.prefix = topics.check_prefix(self._values['robot_prefix'])
        return self._values

    def _apply(self, candidate: dict[str, Any]) -> None:
        """Validate and take a full set of parameter values (start-up or runtime).

        Raises:
            SwarmClfError: The values are not allowed (the change is refused).

        """
        raise NotImplementedError
