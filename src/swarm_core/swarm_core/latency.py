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

"""A plant's pose latency compensated: late poses brought forward through the bits sent.

Pure (NumPy only). A plant whose poses are `latency` periods late (mujoco_plant's
``pose_latency``, a motion-capture pipeline) publishes at step k the pose of step
k - latency, and before step `latency` its initial pose, at which the robots stood
still. The controller knows the bits it sent: those of step j act over the period j to
j + 1. `PlantLatency` keeps the bits of the last `latency` periods and brings a late pose
forward through them (`swarm_core.dynamics.step`, one period per bit), to the pose of the
current step, at which the next bits act: exactly, for a plant that follows the model.

Unlike `swarm_core.links` (whose pose_delay simulates a delay on ideal poses and whose
`Compensator` assumes the robots drove mode 0 before the first decision), this
compensates a delay that is already in the poses: it adds none, and before the first
decision it assumes the robots stood still, as a plant does while it repeats its initial
poses. It assumes every step's bits act over exactly the period after that step (the
lockstep protocol; in realtime, as long as the controller answers every step in time;
a step it skips is counted with the bits it sent before, `hold`, as the plant keeps
them).
"""

from __future__ import annotations

from collections import deque

import numpy as np
from swarm_core.dynamics import step_unchecked
from swarm_core.params import SwarmClfError, SwarmParams, validate_modes

__all__ = ['PlantLatency']


class PlantLatency:
    """The bits of the last `latency` periods, and late poses brought forward through them.

    Args:
        params: The robot model it predicts with.
        latency: Periods by which the poses are late (>= 0; 0: poses pass unchanged).
        num_robots: N.

    Raises:
        SwarmClfError: For a negative or non-integer latency or num_robots < 1.

    """

    def __init__(self, params: SwarmParams, latency: int, num_robots: int) -> None:
        for name, value, low in (('plant_latency', latency, 0), ('num_robots', num_robots, 1)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) \
                    or value < low:
                raise SwarmClfError(name, value, f'an integer >= {low}')
        self.params = params
        self.latency = int(latency)
        self.num_robots = int(num_robots)
        self._sent: deque[np.ndarray] = deque(maxlen=self.latency or None)

    @property
    def periods(self) -> int:
        """Return how many periods a pose is brought forward now (latency, fewer at start)."""
        return len(self._sent) if self.latency else 0

    def reset(self) -> None:
        """Forget the bits sent (a new run: the robots stand still at their new poses)."""
        self._sent.clear()

    def predict(self, poses: np.ndarray, robots: np.ndarray | None = None) -> np.ndarray:
        """Return late poses brought forward to the current step through the bits sent.

        Args:
            poses: (M, 3) poses [x, y, theta] as the plant gives them, `latency` periods
                old (at the start: the initial poses).
            robots: (M,) indices of the robots of the rows (default: all N, in order).

        Returns:
            (M, 3): each robot's pose predicted at the current step (a new array).

        Raises:
            SwarmClfError: Malformed poses or robot indices.

        """
        poses = np.asarray(poses, dtype=np.float64)
        index = (np.arange(self.num_robots) if robots is None
                 else np.asarray(robots, dtype=np.int64).reshape(-1))
        if poses.shape != (index.size, 3) or (index.size and not (
                0 <= index.min() and index.max() < self.num_robots)):
            raise SwarmClfError('late poses', poses.shape,
                                f'(M, 3) rows of robots in [0, {self.num_robots})')
        if not np.isfinite(poses).all():
            raise SwarmClfError('late poses', poses, 'finite [x, y, theta] rows')
        out = poses.copy()
        for bits in self._sent if self.latency else ():
            out = step_unchecked(out, bits[index], self.params)
        return out

    def record(self, bits: np.ndarray) -> None:
        """Record the bits sent at the current step (acting until the next) and end it."""
        if self.latency:
            bits = validate_modes(np.asarray(bits).reshape(-1), (self.num_robots,))
            self._sent.append(bits.copy())

    def hold(self) -> None:
        """End a step at which no bits were sent: the robots kept the previous ones.

        Before any bits were sent, the robots were in mode 0 (the plant's default).
        """
        if self.latency:
            self._sent.append(self._sent[-1].copy() if self._sent
                              else np.zeros(self.num_robots, dtype=np.bool_))
