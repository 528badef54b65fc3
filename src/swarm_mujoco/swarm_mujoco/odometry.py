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

"""Wheel odometry: N differential-drive robots dead-reckoned from their wheel encoders.

Pure (NumPy). Each period, a robot's wheels turned by (dphi_r, dphi_l) [rad]; with the
nominal wheel radius rho and wheel separation d_iw its wheels rolled
s_r = rho dphi_r and s_l = rho dphi_l, so its centre moved ds = (s_r + s_l) / 2 along
an arc and turned by dtheta = (s_r - s_l) / d_iw (the unicycle model, exact for wheel
speeds held over the period). Integrated from the robot's initial pose, the estimate is
the true pose as long as the wheels roll without slipping; it drifts with slip, as real
odometry does.
"""

from __future__ import annotations

import numpy as np
from swarm_core.params import SwarmClfError, validate_poses

__all__ = ['WheelOdometry']


class WheelOdometry:
    """Dead reckoning of N robots from their wheel angles, one period at a time.

    Attributes:
        poses: (N, 3) estimated poses [x, y, theta] (theta continuous).
        twist: (N, 2) (v [m/s], omega [rad/s]) of the last period, from its wheel angles.

    """

    def __init__(self, poses: np.ndarray, angles: np.ndarray, wheel_radius: float,
                 d_iw: float) -> None:
        """Start at `poses` ((N, 3)) with the wheels at `angles` ((N, 2) right, left [rad]).

        Raises:
            SwarmClfError: Shapes that do not agree, or a radius or separation <= 0.

        """
        self.poses = validate_poses(poses).copy()
        self._angles = self._check(angles)
        if not wheel_radius > 0.0:
            raise SwarmClfError('wheel_radius', wheel_radius, '> 0 [m]')
        if not d_iw > 0.0:
            raise SwarmClfError('d_iw', d_iw, '> 0 [m]')
        self.wheel_radius = float(wheel_radius)
        self.d_iw = float(d_iw)
        self.twist = np.zeros((self.poses.shape[0], 2))

    def _check(self, angles: np.ndarray) -> np.ndarray:
        angles = np.array(angles, dtype=float)
        if angles.shape != (self.poses.shape[0], 2):
            raise SwarmClfError('wheel angles', angles.shape,
                                f'an ({self.poses.shape[0]}, 2) array (right, left)')
        return angles

    def update(self, angles: np.ndarray, period: float) -> np.ndarray:
        """Take the wheel angles ((N, 2) [rad]) at the end of a period [s]; return `poses`."""
        angles = self._check(angles)
        turned = angles - self._angles
        self._angles = angles
        s_r = self.wheel_radius * turned[:, 0]
        s_l = self.wheel_radius * turned[:, 1]
        ds = 0.5 * (s_r + s_l)
        dtheta = (s_r - s_l) / self.d_iw
        theta = self.poses[:, 2]
        # The arc's chord, ds sinc(dtheta / 2), along the mean heading (np.sinc(u) =
        # sin(pi u) / (pi u)), as swarm_core.dynamics integrates the exact arc.
        chord = ds * np.sinc(dtheta / (2.0 * np.pi))
        mid = theta + 0.5 * dtheta
        self.poses = np.column_stack([self.poses[:, 0] + chord * np.cos(mid),
                                      self.poses[:, 1] + chord * np.sin(mid),
                                      theta + dtheta])
        self.twist = np.column_stack([ds, dtheta]) / float(period)
        return self.poses
