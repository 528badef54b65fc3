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

"""robotarium_plant: the Robotarium's own simulator (rps) as the plant of the swarm graph.

In place of simulator_node, with its topics, its three transports and its lockstep and
realtime protocol (`swarm_ros.plant.PlantNode`, which both share): it publishes every
robot's pose (``/<prefix>_<i>/pose``, or the ``/swarm/poses`` frame) and holds the latest
bit of each robot (``/<prefix>_<i>/mode``, or the ``/swarm/modes`` frame) over each step
of rps (0.033 s, forward Euler). Each mode becomes
the unicycle velocities of its wheel speeds, v = (v_r + v_l) / 2 and
omega = (v_r - v_l) / d_iw, optionally bent by an rps barrier certificate, and goes in
through ``set_velocities``, where rps's own limits apply (|omega| <= 3.636 rad/s cuts
mode 0's 3.81 rad/s).

rps's reports (robots outside the arena, pairs closer than the robot diameter,
iterations beyond a wheel's speed limit, counted as rps counts them) go to the log and
into ``/swarm/simulator_info`` under ``rps.errors``: the description is published again
(latched, so the recorder writes every version into the bag) when the counts have
changed, at most once per simulated second, and with the final counts before the poses of
the last step.

Random initial poses are uniform in the Robotarium arena, [-1.6, 1.6] x [-1, 1] m, at
least d_bar apart and ``arena_margin`` from the edges; or ``initial_poses``. The robot
model's ``integrator`` should be ``euler``, as rps integrates, so that the controller's
model (and its collision shield) is the plant's; T must be rps's 0.033 s. The parameters
are `swarm_robotarium.specs.SPECS`: the robot model (read-only), the plant protocol's
and ``ROBOTARIUM_SPECS``.
"""

from __future__ import annotations

import math
import sys

import numpy as np
from swarm_core.params import SwarmClfError
from swarm_robotarium.rps_plant import ARENA, ERROR_KINDS, ErrorCounts, initial_poses, RpsPlant
from swarm_robotarium.specs import NODE_NAME, SPECS
from swarm_ros.node_main import run_node
from swarm_ros.plant import PlantNode

#: rps's period [s] (RobotariumABC.time_step).
RPS_TIME_STEP = 0.033


class RobotariumPlantNode(PlantNode):
    """rps as the plant; see the module docstring.

    Attributes:
        plant: The pure plant (`swarm_robotarium.rps_plant.RpsPlant`).

    """

    def __init__(self, **kwargs) -> None:
        """Declare the parameters, start rps at the initial poses and the protocol."""
        super().__init__(NODE_NAME, SPECS, **kwargs)
        v = self._values
        if not math.isclose(self.params.T, RPS_TIME_STEP, rel_tol=0.0, abs_tol=1e-12):
            raise SwarmClfError('T', self.params.T,
                                f'T = {RPS_TIME_STEP} s, the period rps integrates')
        if self.params.integrator != 'euler':
            self.get_logger().warn(
                f'integrator is {self.params.integrator!r}: rps integrates forward Euler, '
                "so the controller's model (and its shield) differs from this plant; set "
                'integrator:=euler on every node')
        self.plant = RpsPlant(self.poses, self.params, barrier=v['barrier_certificate'],
                              safety_radius=v['safety_radius'])
        self.poses = self.plant.poses
        self._reported = ErrorCounts()
        self._reported_at = 0
        self.start()
        self.get_logger().info(
            f'{v["num_robots"]} robots on rps, {v["timing_mode"]}, barrier '
            f'{v["barrier_certificate"]}'
            + (f' (safety radius {v["safety_radius"]} m)'
               if v['barrier_certificate'] != 'none' else '')
            + f', duration {v["duration"]} s')

    def random_initial_poses(self, n: int) -> np.ndarray:
        """Return poses uniform in the Robotarium arena, from the seed."""
        return initial_poses(n, seed=self._values['seed'], params=self.params,
                             margin=self._values['arena_margin'])

    def extra_info(self) -> dict:
        """Return the arena, rps's settings and its error counts so far."""
        plant = self.plant
        return {
            'plant': 'robotarium',
            'arena': [ARENA.xmax - ARENA.xmin, ARENA.ymax - ARENA.ymin],
            'rps': {
                'arena': list(ARENA[:4]),
                'time_step': RPS_TIME_STEP,
                'barrier_certificate': self._values['barrier_certificate'],
                'safety_radius': self._values['safety_radius'],
                'iterations': plant.iterations,
                'errors': plant.errors.as_dict(),
                'barrier_failures': plant.barrier_failures,
            },
        }

    def advance(self, modes: np.ndarray) -> np.ndarray:
        """Hold `modes` over one rps step, report its errors, return the new poses."""
        counts = self.plant.apply(modes)
        if counts.total:
            self._warn(counts)
        every = max(1, int(round(1.0 / self.params.T)))
        final = self.final_step is not None and self.k + 1 >= self.final_step
        if final or (self.plant.errors != self._reported
                     and self.k + 1 - self._reported_at >= every):
            self._report()
        return self.plant.poses

    def _warn(self, counts: ErrorCounts) -> None:
        what = ', '.join(f'{count} {kind}' for kind, count in zip(ERROR_KINDS, counts) if count)
        total = ', '.join(f'{count} {kind}' for kind, count in self.plant.errors.as_dict().items())
        self.get_logger().warn(f'rps step {self.k}: {what} (so far: {total})',
                               throttle_duration_sec=5.0)

    def _report(self) -> None:
        self._reported = self.plant.errors
        self._reported_at = self.plant.iterations
        self.publish_info()

    def finish(self) -> None:
        """Log rps's totals (and publish them, if not yet) at the end of the run."""
        super().finish()
        if self.plant.iterations != self._reported_at:
            self._report()
        errors = self.plant.errors
        text = ', '.join(f'{count} {kind}' for kind, count in errors.as_dict().items())
        line = f'rps errors over {self.plant.iterations} iterations: {text}'
        if self.plant.barrier_failures:
            line += f'; barrier QP failed in {self.plant.barrier_failures} iterations'
        if errors.total:
            self.get_logger().warn(line)
        else:
            self.get_logger().info(line + ' (a submission must have none)')

    def close(self) -> None:
        """Report rps's counts, and where the run stood, when stopped before its end."""
        if not self.done:
            self.finish()
        super().close()


def main(args=None) -> int:
    """Entry point of ``ros2 run swarm_robotarium robotarium_plant``."""
    return run_node(RobotariumPlantNode, package='swarm_robotarium', name=NODE_NAME,
                    doc=__doc__, specs=SPECS, args=args)


if __name__ == '__main__':
    sys.exit(main())
