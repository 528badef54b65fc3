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

"""simulator_node: N two-mode unicycle robots integrated by the core dynamics.

Publishes every robot's pose on ``<prefix>_<i>/pose`` and applies the latest bit of
``<prefix>_<i>/mode`` (a robot that never received one rotates in place, mode 0); with
``transport`` batched, all poses in one ``swarm/poses`` PoseArray and all bits from one
``swarm/modes`` ModeFrame (both: poses both ways, bits from the frame).

Timing modes (the plant protocol of `swarm_ros.plant`, which robotarium_plant shares):
- ``realtime``: a wall-clock timer steps the swarm every T seconds (live use); poses are
  stamped with the node's ROS time and no /clock is published.
- ``lockstep``: step k is published with its ``/clock`` time k*T; the simulator
  advances only when it holds a bit, computed from step k, for every robot. Runs are
  deterministic and as fast as the CPU allows.
"""

from __future__ import annotations

import sys

import numpy as np
from swarm_core.dynamics import step
from swarm_core.initial import random_poses
from swarm_kinematic_sim.specs import NODE_NAME, SPECS
from swarm_ros.node_main import run_node
from swarm_ros.plant import PlantNode


class SimulatorNode(PlantNode):
    """Integrates the swarm and publishes poses; see the module docstring."""

    def __init__(self, **kwargs) -> None:
        super().__init__(NODE_NAME, SPECS, **kwargs)
        self.start()
        v = self._values
        self.get_logger().info(
            f'{v["num_robots"]} robots, {v["timing_mode"]}, T = {self.params.T} s, '
            f'integrator {self.params.integrator}, duration {v["duration"]} s')

    def random_initial_poses(self, n: int) -> np.ndarray:
        """Return poses uniform in the arena_width x arena_height rectangle, from the seed."""
        v = self._values
        return random_poses(n, seed=v['seed'], width=v['arena_width'],
                            height=v['arena_height'], params=self.params)

    def advance(self, modes: np.ndarray) -> np.ndarray:
        """Integrate step k with the core dynamics (exact arcs or Euler)."""
        return step(self.poses, modes, self.params)

    def extra_info(self) -> dict:
        """Return the initial-position rectangle [width, height] (m)."""
        return {'arena': [self._values['arena_width'], self._values['arena_height']]}


def main(args=None) -> int:
    """Entry point of ``ros2 run swarm_kinematic_sim simulator_node``."""
    return run_node(SimulatorNode, package='swarm_kinematic_sim', name=NODE_NAME,
                    doc=__doc__, specs=SPECS, args=args)


if __name__ == '__main__':
    sys.exit(main())
