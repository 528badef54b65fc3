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

"""Switched unicycle dynamics of the paper, eq. 2-5, as pure vectorised functions.

Each robot follows x' = f(x, u) (eq. 2) with u = (v_r, v_l) chosen by its mode (eq. 3):
mode 0 (False) rotates on the spot with (v_r0, v_l0), mode 1 (True) roto-translates on a
circle with (v_r1, v_l1). Over one period T the wheel speeds are held, so the exact flow
is an arc of a circle; forward Euler is offered as well.

Shapes: poses (N, 3) or (B, N, 3) of [x, y, theta] in m, m, rad; modes (N,) or (B, N)
bool. theta is never wrapped.
"""

from __future__ import annotations

import numpy as np
from swarm_core.params import SwarmParams, validate_modes, validate_poses

__all__ = ['step', 'step_unchecked', 'velocity', 'wheel_speeds']


def wheel_speeds(modes: np.ndarray, params: SwarmParams) -> tuple[np.ndarray, np.ndarray]:
    """Wheel speeds of each robot for a switching string (eq. 3).

    Args:
        modes: Bool array (N,) or (B, N); True = mode 1.
        params: Robot parameters.

    Returns:
        (v_r, v_l): float64 arrays of the shape of `modes`, m/s.

    """
    modes = np.asarray(modes, dtype=np.bool_)
    v_r = np.where(modes, params.v_r1, params.v_r0)
    v_l = np.where(modes, params.v_l1, params.v_l0)
    return v_r, v_l


def _speeds(modes: np.ndarray, params: SwarmParams) -> tuple[np.ndarray, np.ndarray]:
    """Forward speed v_t (m/s) and angular speed omega (rad/s) of each robot."""
    v_t = np.where(modes, params.v_t1, params.v_t0)
    omega = np.where(modes, params.omega1, params.omega0)
    return v_t, omega


def velocity(poses: np.ndarray, modes: np.ndarray, params: SwarmParams) -> np.ndarray:
    """Evaluate the switched vector field f_sigma(x) of eq. 4-5.

    Args:
        poses: (N, 3) or (B, N, 3) poses [x, y, theta], m and rad.
        modes: (N,) or (B, N) bool switching string.
        params: Robot parameters.

    Returns:
        (N, 3) or (B, N, 3) array [x', y', theta'] in m/s, m/s, rad/s.

    Raises:
        SwarmClfError: For invalid poses or modes.

    """
    poses = validate_poses(poses)
    modes = validate_modes(modes, poses.shape[:-1])
    v_t, omega = _speeds(modes, params)
    theta = poses[..., 2]
    return np.stack((v_t * np.cos(theta), v_t * np.sin(theta), omega), axis=-1)


def step_unchecked(poses: np.ndarray, modes: np.ndarray, params: SwarmParams) -> np.ndarray:
    """`step` without input validation, for inner loops on already validated arrays.

    Args:
        poses: float64 (N, 3) or (B, N, 3) poses.
        modes: bool (N,) or (B, N) switching string.
        params: Robot parameters.

    Returns:
        The poses one period T later, a new array of the same shape.

    """
    v_t, omega = _speeds(modes, params)
    dt = params.T
    theta = poses[..., 2]
    dtheta = omega * dt
    if params.integrator == 'exact':
        # Arc of a circle: x(T) - x(0) = v/w (sin(th + wT) - sin th), etc. Written as
        # v T sinc(wT / 2) [cos, sin](th + wT / 2), which is exact, has no branch and
        # stays accurate as w -> 0 (np.sinc(u) = sin(pi u) / (pi u)).
        chord = v_t * dt * np.sinc(dtheta / (2.0 * np.pi))
        mid = theta + 0.5 * dtheta
        dx = chord * np.cos(mid)
        dy = chord * np.sin(mid)
    else:
        dx = v_t * dt * np.cos(theta)
        dy = v_t * dt * np.sin(theta)
    out = np.empty_like(poses)
    out[..., 0] = poses[..., 0] + dx
    out[..., 1] = poses[..., 1] + dy
    out[..., 2] = theta + dtheta
    return out


def step(poses: np.ndarray, modes: np.ndarray, params: SwarmParams) -> np.ndarray:
    """Advance every robot by one period T with its wheel speeds held (eq. 4-5).

    Pure: the same inputs give the same output, bit for bit; inputs are not modified.

    Args:
        poses: (N, 3) or (B, N, 3) poses [x, y, theta], m and rad.
        modes: (N,) or (B, N) bool switching string (True = mode 1).
        params: Robot parameters; `params.integrator` selects the exact arc ('exact')
            or forward Euler ('euler'), `params.T` the period in s.

    Returns:
        New (N, 3) or (B, N, 3) float64 array of the poses at t + T (theta unwrapped).

    Raises:
        SwarmClfError: For invalid poses or modes.

    """
    poses = validate_poses(poses)
    modes = validate_modes(modes, poses.shape[:-1])
    return step_unchecked(poses, modes, params)
