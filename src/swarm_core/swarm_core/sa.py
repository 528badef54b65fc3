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

"""Self-organised aggregation (SA) baseline after Gauci et al. (2014), idealised sensing.

Each robot carries one binary line-of-sight sensor of infinite range along its heading.
It reads 1 when the ray hits another robot's body (a disc of radius r) and then the robot
turns on the spot (mode 0); it reads 0 otherwise and the robot roto-translates (mode 1).
This is the controller Gauci et al. evolved: (v_l, v_r) = (-0.7, -1) for I = 0 and
(1, -1) for I = 1, in units of the maximum speed, which Table 1 scales by 0.2 m/s.

Which way the sensor looks: Gauci's e-puck senses with its front camera, i.e. along its
heading ("whether another robot is directly in front of it"), while its I = 0 motion
drives backwards (v_t = (v_r1 + v_l1) / 2 < 0 here) on a clockwise circle whose centre is
on the robot's left. The controller was evolved, and its two-robot behaviour analysed,
for exactly that geometry; a ray along the direction of travel (backwards) would be a
different controller. So the sensor here looks FORWARD along
e_i = (cos theta_i, sin theta_i), opposite to the mode-1 direction of travel.

As in the paper, a robot about to collide stops and rotates (mode 0). Its move is
checked against every other robot's next path, not only their current positions, over
the whole period (the collision shield at 2 r, `swarm_core.shield`), until the string is
consistent, so two robots that move at once cannot interpenetrate. Moving away from a
robot already in contact stays allowed, so robots do not lock together.

O(N^2) time, with pair temporaries in blocks of rows as in the collision-avoidance law.
"""

from __future__ import annotations

import numpy as np
from swarm_core.laws import block_rows, row_blocks
from swarm_core.params import SwarmParams, validate_poses
from swarm_core.shield import shield, ShieldResult

__all__ = ['sa_modes', 'sa_shielded', 'sensor_readings']


def sensor_readings(poses: np.ndarray, params: SwarmParams, *,
                    block: int | None = None) -> np.ndarray:
    """Binary line-of-sight sensor of every robot (forward ray, infinite range).

    The ray of robot i starts at p_i along e_i; it hits robot k when
    t = (p_k - p_i) . e_i > 0 and the perpendicular distance |e_i x (p_k - p_i)| <= r,
    or when p_i lies inside robot k's disc.

    Args:
        poses: (N, 3) or (B, N, 3) poses [x, y, theta], m and rad.
        params: Parameters (uses r).
        block: Rows per block of pair temporaries, or None for automatic.

    Returns:
        bool (N,) or (B, N): True where the sensor fires.

    Raises:
        SwarmClfError: For invalid poses or block.

    """
    poses = validate_poses(poses)
    shape = poses.shape[:-1]
    n = shape[-1]
    flat = poses.reshape(-1, n, 3)
    px, py, th = flat[..., 0], flat[..., 1], flat[..., 2]
    ex, ey = np.cos(th), np.sin(th)
    r = params.r
    out = np.empty(flat.shape[:2], dtype=np.bool_)
    for start, stop in row_blocks(n, block_rows(flat.shape[0], n, block)):
        rx = px[:, None, :] - px[:, start:stop, None]
        ry = py[:, None, :] - py[:, start:stop, None]
        cx = ex[:, start:stop, None]
        cy = ey[:, start:stop, None]
        along = rx * cx + ry * cy
        across = np.abs(rx * cy - ry * cx)
        hit = ((along > 0.0) & (across <= r)) | (rx * rx + ry * ry <= r * r)
        own = np.arange(start, stop)
        hit[:, own - start, own] = False
        out[:, start:stop] = hit.any(axis=-1)
    return out.reshape(shape)


def sa_shielded(poses: np.ndarray, params: SwarmParams, *,
                obstacles: np.ndarray | None = None, margins: np.ndarray | None = None,
                block: int | None = None) -> ShieldResult:
    """Return the SA string with its collision stop: mode 1 iff nothing seen and safe.

    The stop is the collision shield at 2 r (bodies touching): a robot whose move would
    overlap another body at any time of the period, with every other robot on its own
    next path, rotates instead, until the string is consistent (`swarm_core.shield`).

    Args:
        poses: (N, 3) or (B, N, 3) poses [x, y, theta], m and rad.
        params: Robot parameters.
        obstacles: (M, 2) still points to keep 2 r plus a margin from (single run).
        margins: (M,) extra distance from each obstacle, m.
        block: Rows per block of the sensor's pair temporaries, or None for automatic.

    Returns:
        ShieldResult: the string, and the robots the stop turned to mode 0.

    Raises:
        SwarmClfError: For invalid poses or block.

    """
    poses = validate_poses(poses)
    wanted = ~sensor_readings(poses, params, block=block)
    return shield(poses, wanted, params, safety=2.0 * params.r, obstacles=obstacles,
                  margins=margins)


def sa_modes(poses: np.ndarray, params: SwarmParams, *,
             block: int | None = None) -> np.ndarray:
    """Switching string of the SA baseline: mode 1 iff nothing is seen and no collision.

    Args:
        poses: (N, 3) or (B, N, 3) poses [x, y, theta], m and rad.
        params: Robot parameters.
        block: Rows per block of pair temporaries, or None for automatic.

    Returns:
        bool (N,) or (B, N); True = mode 1.

    Raises:
        SwarmClfError: For invalid poses or block.

    """
    return sa_shielded(poses, params, block=block).sigma
