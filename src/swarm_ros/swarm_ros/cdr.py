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

"""Decode a geometry_msgs/msg/PoseStamped from its raw CDR bytes: the one pose decoder.

The controller and the metrics node subscribe to poses raw, and the bag reader reads raw
bytes; all of them decode a pose here and check it with the core's one pose rule
(`swarm_core.geometry.pose_error`). Pure: struct only, no rclpy, so the offline analysis
needs no ROS runtime. A hand-written decoder, because it is 8.5 times faster than
rosbags' deserializer and 39 times faster than rclpy's on this message
(scripts/bench_decode.py, docs/benchmarks.md): at 1000 robots and 30 Hz, rclpy's alone
would take half of one core.

Layout (OMG CDR, as rmw_fastrtps serialises it): a 4-byte encapsulation header (0x00 0x01
little-endian, 0x00 0x00 big-endian), then header.stamp (int32 sec, uint32 nanosec),
header.frame_id (uint32 length including the NUL, then the bytes), padding to a multiple
of 8 counted from the end of the encapsulation header, and the 7 float64 of the pose
(position x, y, z, orientation x, y, z, w).
"""

from __future__ import annotations

import struct

import numpy as np
from swarm_core.geometry import pose_error

__all__ = ['decode_pose', 'pose_row']

_HEAD = {1: struct.Struct('<iII'), 0: struct.Struct('>iII')}
_BODY = {1: struct.Struct('<7d'), 0: struct.Struct('>7d')}


def decode_pose(data: bytes | bytearray | memoryview) -> tuple[int, tuple[float, ...]]:
    """Return (stamp in ns, (x, y, z, qx, qy, qz, qw)) of a serialized PoseStamped.

    Raises:
        ValueError: The bytes are not a CDR PoseStamped (wrong encapsulation, too short).

    """
    if len(data) < 16 or data[0] != 0 or data[1] not in (0, 1):
        raise ValueError(f'not a CDR PoseStamped ({len(data)} bytes, encapsulation '
                         f'{bytes(data[:2]).hex() or "missing"})')
    little = data[1]
    sec, nanosec, length = _HEAD[little].unpack_from(data, 4)
    offset = (12 + length + 7) & ~7
    if len(data) < 4 + offset + 56:
        raise ValueError(f'truncated CDR PoseStamped ({len(data)} bytes, frame_id of '
                         f'{length} bytes)')
    return sec * 1_000_000_000 + nanosec, _BODY[little].unpack_from(data, 4 + offset)


def pose_row(data: bytes | bytearray | memoryview) -> tuple[int, np.ndarray]:
    """Return (stamp in ns, row [x, y, qx, qy, qz, qw]) of a valid serialized pose.

    The row is what `swarm_core.pose_sets.PoseCollector` joins and
    `swarm_core.geometry.poses_from_fields` turns into [x, y, theta].

    Raises:
        ValueError: Undecodable bytes, a non-finite field or a non-unit quaternion; the
            message says which.

    """
    stamp_ns, (x, y, z, qx, qy, qz, qw) = decode_pose(data)
    error = pose_error(x, y, z, qx, qy, qz, qw)
    if error is not None:
        raise ValueError(error)
    return stamp_ns, np.array((x, y, qx, qy, qz, qw))
