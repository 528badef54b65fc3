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

"""Planar yaw <-> quaternion conversions, and poses as a PoseStamped carries them.

The simulator publishes each pose with its yaw as a quaternion about z and the controller
turns it back into a yaw. `transmit_poses` applies that exact round trip to an array, so
a core-only rollout can see, bit for bit, the poses the controller node sees. Nodes must
use these two functions (and no other formula) for the conversion.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ['QUATERNION_NORM_TOLERANCE', 'pose_error', 'poses_from_fields', 'quaternion_to_yaw',
           'transmit_poses', 'wrap_angle', 'yaw_to_quaternion']


def yaw_to_quaternion(theta: np.ndarray | float) -> tuple[np.ndarray, np.ndarray,
                                                          np.ndarray, np.ndarray]:
    """Quaternion of a rotation by theta about the z axis.

    Args:
        theta: Yaw angle(s), rad, any shape.

    Returns:
        (qx, qy, qz, qw): float64 arrays of the shape of theta; qx = qy = 0,
        qz = sin(theta / 2), qw = cos(theta / 2).

    """
    half = 0.5 * np.asarray(theta, dtype=np.float64)
    zero = np.zeros_like(half)
    return zero, zero.copy(), np.sin(half), np.cos(half)


def quaternion_to_yaw(qx: np.ndarray | float, qy: np.ndarray | float,
                      qz: np.ndarray | float, qw: np.ndarray | float) -> np.ndarray:
    """Yaw of a quaternion (the z-axis Euler angle of the ZYX convention).

    Args:
        qx: Quaternion x component(s).
        qy: Quaternion y component(s).
        qz: Quaternion z component(s).
        qw: Quaternion w component(s).

    Returns:
        Yaw, rad, in [-pi, pi], float64 array of the broadcast shape.

    """
    qx, qy, qz, qw = (np.asarray(q, dtype=np.float64) for q in (qx, qy, qz, qw))
    return np.arctan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


def transmit_poses(poses: np.ndarray) -> np.ndarray:
    """Return the poses as the controller receives them through a PoseStamped.

    x and y travel as float64 unchanged; theta goes through `yaw_to_quaternion` and
    `quaternion_to_yaw`, so it comes back wrapped to [-pi, pi] and rounded.

    Args:
        poses: (..., 3) array [x, y, theta], m and rad.

    Returns:
        New float64 array of the same shape.

    """
    poses = np.asarray(poses, dtype=np.float64)
    out = poses.copy()
    out[..., 2] = quaternion_to_yaw(*yaw_to_quaternion(poses[..., 2]))
    return out


def poses_from_fields(fields: np.ndarray) -> np.ndarray:
    """Return poses [x, y, theta] from received pose rows [x, y, qx, qy, qz, qw].

    Args:
        fields: (..., 6) array, m and quaternion components, e.g. the rows (M, 6) of a
            `swarm_core.pose_sets.PoseSet` or (K, N, 6) of a bag.

    Returns:
        New float64 array (..., 3); theta by `quaternion_to_yaw`, the same vectorised call
        as `transmit_poses`, so a node sees the poses bit for bit as a core rollout does.

    """
    fields = np.asarray(fields, dtype=np.float64)
    theta = quaternion_to_yaw(fields[..., 2], fields[..., 3], fields[..., 4], fields[..., 5])
    return np.stack([fields[..., 0], fields[..., 1], theta], axis=-1)


def wrap_angle(theta: np.ndarray | float) -> np.ndarray:
    """Wrap angle(s) to [-pi, pi).

    Args:
        theta: Angle(s), rad.

    Returns:
        float64 array of the same shape.

    """
    theta = np.asarray(theta, dtype=np.float64)
    return (theta + np.pi) % (2.0 * np.pi) - np.pi


#: A quaternion whose norm differs from 1 by more than this is a malformed pose.
QUATERNION_NORM_TOLERANCE = 1e-3


def pose_error(x: float, y: float, z: float, qx: float, qy: float, qz: float,
               qw: float) -> str | None:
    """Say what is wrong with the fields of one received pose, or return None.

    The one rule the controller, the metrics node and the bag reader apply: every field
    finite, and a unit quaternion (within `QUATERNION_NORM_TOLERANCE`).
    """
    values = (x, y, z, qx, qy, qz, qw)
    if not all(math.isfinite(v) for v in values):
        return f'non-finite pose field in (x, y, z, qx, qy, qz, qw) = {values}'
    norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        return (f'quaternion norm {norm:.6g} is not 1 '
                f'(allowed: 1 +- {QUATERNION_NORM_TOLERANCE})')
    return None
