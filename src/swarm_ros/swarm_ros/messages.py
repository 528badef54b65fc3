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

"""Conversions between the pure arrays and ROS messages (thin glue).

Poses go out as one PoseStamped per robot (`pose_messages`) and come back through the one
raw decoder, `swarm_ros.cdr.pose_row`.
"""

from __future__ import annotations

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
import numpy as np
from swarm_core.geometry import yaw_to_quaternion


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
