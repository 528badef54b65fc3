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

"""The one pose decoder against rclpy's serializer, and what it refuses."""

from __future__ import annotations

import math
import struct

from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
from rclpy.serialization import serialize_message
from swarm_ros.cdr import decode_pose, pose_row


def pose(frame: str, x: float = 1.25, qw: float = 0.9) -> PoseStamped:
    msg = PoseStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 345
    msg.header.frame_id = frame
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = x, -3.5, 0.125
    q = msg.pose.orientation
    q.x, q.y, q.z, q.w = 0.1, 0.2, 0.3, qw
    return msg


@pytest.mark.parametrize('frame', ['', 'w', 'world', 'map_frame_7', 'x' * 13])
def test_decode_agrees_with_rclpy_for_every_frame_padding(frame):
    data = serialize_message(pose(frame))
    assert decode_pose(data) == (12 * 10**9 + 345, (1.25, -3.5, 0.125, 0.1, 0.2, 0.3, 0.9))


def test_big_endian_cdr_decodes_too():
    frame = b'map\0'
    body = struct.pack('>iII', 7, 5, len(frame)) + frame
    body += b'\0' * (-len(body) % 8) + struct.pack('>7d', 1.0, 2.0, 0.0, 0.0, 0.0, 0.0, 1.0)
    assert decode_pose(b'\x00\x00\x00\x00' + body) == (7 * 10**9 + 5,
                                                       (1.0, 2.0, 0.0, 0.0, 0.0, 0.0, 1.0))


@pytest.mark.parametrize('data,why', [
    (b'', 'not a CDR'), (b'\x01\x01' + b'\0' * 80, 'not a CDR'),
    (b'\x00\x01\x00\x00' + struct.pack('<iII', 1, 2, 1000) + b'\0' * 60, 'truncated'),
])
def test_what_is_not_a_pose_is_refused_with_the_reason(data, why):
    with pytest.raises(ValueError, match=why):
        decode_pose(data)
    with pytest.raises(ValueError, match=why):
        pose_row(data)


def test_pose_row_applies_the_pose_rule():
    stamp, row = pose_row(serialize_message(pose('world', qw=math.sqrt(1 - 0.14))))
    assert stamp == 12 * 10**9 + 345
    np.testing.assert_array_equal(row, [1.25, -3.5, 0.1, 0.2, 0.3, math.sqrt(1 - 0.14)])
    with pytest.raises(ValueError, match='non-finite'):
        pose_row(serialize_message(pose('world', x=float('nan'))))
    with pytest.raises(ValueError, match='quaternion norm'):
        pose_row(serialize_message(pose('world', qw=0.5)))
