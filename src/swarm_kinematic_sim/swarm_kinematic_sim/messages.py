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

"""Conversions between the pure (N, 3) pose arrays and ROS messages (thin glue)."""

from __future__ import annotations

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
import numpy as np

from swarm_kinematic_sim.geometry import pose_error, quaternion_to_yaw, yaw_to_quaternion


def time_from_ns(t_ns: int) -> Time:
    """Return a builtin_interfaces/Time for an integer time in nanoseconds."""
    sec, nanosec = divmod(int(t_ns), 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)


def ns_from_time(stamp: Time) -> int:
    """Return the integer nanoseconds of a builtin_interfaces/Time."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def pose_messages(poses: np.ndarray, t_ns: int, frame_id: str = 'world') -> list[PoseStamped]:
    """Return one PoseStamped per robot for poses (N, 3) [m, m, rad] sampled at t_ns."""
    qx, qy, qz, qw = yaw_to_quaternion(poses[:, 2])
    stamp = time_from_ns(t_ns)
    msgs = []
    for i in range(poses.shape[0]):
        msg = PoseStamped()
        msg.header.stamp = stamp
        msg.header.frame_id = frame_id
        msg.pose.position.x = float(poses[i, 0])
        msg.pose.position.y = float(poses[i, 1])
        msg.pose.orientation.x = float(qx[i])
        msg.pose.orientation.y = float(qy[i])
        msg.pose.orientation.z = float(qz[i])
        msg.pose.orientation.w = float(qw[i])
        msgs.append(msg)
    return msgs


def pose_fields(msg: PoseStamped) -> tuple[int, np.ndarray]:
    """Return (stamp in ns, [x, y, qx, qy, qz, qw]) of a PoseStamped, or raise ValueError.

    The error names what is wrong: a non-finite field or a non-unit quaternion. Yaw is not
    computed here: callers convert all robots at once with :func:`poses_from_fields`, the
    same vectorised call as :func:`swarm_kinematic_sim.geometry.transmit_poses`, so the
    graph sees the poses bit for bit as a core rollout does.
    """
    p, q = msg.pose.position, msg.pose.orientation
    error = pose_error(p.x, p.y, p.z, q.x, q.y, q.z, q.w)
    if error is not None:
        raise ValueError(error)
    return ns_from_time(msg.header.stamp), np.array([p.x, p.y, q.x, q.y, q.z, q.w])


def poses_from_fields(fields: np.ndarray) -> np.ndarray:
    """Return poses (N, 3) [x, y, theta] from rows (N, 6) [x, y, qx, qy, qz, qw]."""
    theta = quaternion_to_yaw(fields[:, 2], fields[:, 3], fields[:, 4], fields[:, 5])
    return np.column_stack([fields[:, 0], fields[:, 1], theta])
