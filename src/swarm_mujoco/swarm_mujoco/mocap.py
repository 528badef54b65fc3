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

"""A motion-capture system: the true poses of each period as measured, late and noisy.

Pure (NumPy). The same measurement as mujoco_plant's (`swarm_mujoco.plant_node`,
``pose_latency``, ``pose_noise_xy``, ``pose_noise_theta``), bit for bit: the poses of step
0 are exact; at each later step the measured poses are the true poses of `latency`
periods before (the initial poses while fewer periods have passed), plus uniform noise
within +-noise_xy on x and y and +-noise_theta on theta, drawn from
``numpy.random.default_rng([seed, NOISE_STREAM])`` only when a bound is > 0.
"""

from __future__ import annotations

from collections import deque

import numpy as np
from swarm_core.params import SwarmClfError, validate_poses

__all__ = ['Mocap', 'NOISE_STREAM']

#: Stream of the seed's generator that draws the pose noise (the initial poses use the
#: seed itself); mujoco_plant's (`swarm_mujoco.plant_node.NOISE_STREAM`).
NOISE_STREAM = 1


class Mocap:
    """The poses of each period as a motion-capture system gives them; see the module.

    Call `start` with the true poses of step 0 (they come back exact), then `measure`
    with the true poses after each period.

    Args:
        latency: Periods by which the measured poses are late (>= 0).
        noise_xy: Bound of the uniform noise on x and y [m] (>= 0).
        noise_theta: Bound of the uniform noise on theta [rad] (>= 0).
        seed: The run's seed (the noise uses its stream NOISE_STREAM).

    Raises:
        SwarmClfError: For a negative or non-integer latency, or a negative or
            non-finite bound.

    """

    def __init__(self, latency: int = 0, noise_xy: float = 0.0, noise_theta: float = 0.0,
                 seed: int = 0) -> None:
        """Check the settings; the measurement starts at `start`."""
        if isinstance(latency, bool) or not isinstance(latency, (int, np.integer)) \
                or latency < 0:
            raise SwarmClfError('latency', latency, 'an integer >= 0 (periods)')
        for name, value in (('noise_xy', noise_xy), ('noise_theta', noise_theta)):
            if not np.isfinite(value) or value < 0.0:
                raise SwarmClfError(name, value, '0 <= value < inf')
        self.latency = int(latency)
        self.noise_xy = float(noise_xy)
        self.noise_theta = float(noise_theta)
        self.seed = seed
        self._late: deque[np.ndarray] = deque(maxlen=self.latency or None)
        self._noise = np.random.default_rng([int(seed), NOISE_STREAM])
        self._started = False

    def start(self, poses: np.ndarray) -> np.ndarray:
        """Begin at the true poses of step 0 ((N, 3)); return them (exact, a copy)."""
        poses = validate_poses(poses).copy()
        self._late = deque([poses] * self.latency, maxlen=self.latency or None)
        self._noise = np.random.default_rng([int(self.seed), NOISE_STREAM])
        self._started = True
        return poses.copy()

    def measure(self, poses: np.ndarray) -> np.ndarray:
        """Return the measured poses of the step whose true poses are `poses` ((N, 3)).

        Raises:
            SwarmClfError: Before `start`.

        """
        if not self._started:
            raise SwarmClfError('Mocap', 'not started', 'start(poses) before measure')
        poses = np.array(poses, dtype=np.float64)
        measured = poses
        if self._late.maxlen:
            measured = self._late[0]  # the true poses of `latency` periods ago
            self._late.append(poses)
        if self.noise_xy > 0.0 or self.noise_theta > 0.0:
            bound = np.array([self.noise_xy, self.noise_xy, self.noise_theta])
            measured = measured + self._noise.uniform(-1.0, 1.0, measured.shape) * bound
        return measured
