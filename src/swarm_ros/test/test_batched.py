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

"""The batched frames' bytes against rclpy's serializer, both ways."""

from __future__ import annotations

from geometry_msgs.msg import Pose, PoseArray
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from swarm_core.geometry import quaternion_to_yaw, wrap_angle
from swarm_interfaces.msg import ModeFrame
from swarm_ros import batched
from swarm_ros.messages import time_from_ns


def rclpy_pose_array(poses: np.ndarray, t_ns: int, frame_id: str) -> bytes:
    msg = PoseArray()
    msg.header.stamp = time_from_ns(t_ns)
    msg.header.frame_id = frame_id
    for x, y, th in poses:
        p = Pose()
        p.position.x, p.position.y = float(x), float(y)
        p.orientation.z, p.orientation.w = float(np.sin(th / 2)), float(np.cos(th / 2))
        msg.poses.append(p)
    return serialize_message(msg)


@pytest.mark.parametrize('n', [0, 1, 6, 9, 1000])
@pytest.mark.parametrize('frame_id', ['', 'w', 'world', 'map_frame'])
def test_pose_array_bytes_read_as_rclpys(n, frame_id):
    rng = np.random.default_rng(n)
    poses = np.column_stack([rng.uniform(-2, 2, (n, 2)), rng.uniform(-np.pi, np.pi, n)])
    t_ns = int(rng.integers(0, 2**40))
    ours = batched.encode_pose_array(poses, t_ns, frame_id)
    msg = deserialize_message(ours, PoseArray)
    assert len(msg.poses) == n and msg.header.frame_id == frame_id
    assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == t_ns
    theirs = rclpy_pose_array(poses, t_ns, frame_id)
    stamp, block = batched.decode_pose_array(theirs)
    assert stamp == t_ns and block.shape == (n, 7)
    assert np.array_equal(block[:, :2], poses[:, :2])
    yaw = quaternion_to_yaw(block[:, 3], block[:, 4], block[:, 5], block[:, 6])
    assert np.allclose(wrap_angle(yaw - poses[:, 2]), 0.0, atol=1e-12)
    assert len(ours) == len(theirs)
    assert batched.decode_pose_array(ours)[1].tolist() == \
        batched.decode_pose_array(serialize_message(msg))[1].tolist()


def test_invalid_poses_are_left_out_and_a_wrong_size_refused():
    poses = np.zeros((4, 3))
    poses[:, 0] = np.arange(4)
    data = bytearray(batched.encode_pose_array(poses, 5, 'world'))
    block_start = len(data) - 4 * 56
    data[block_start + 56 + 8: block_start + 56 + 16] = np.float64(np.nan).tobytes()  # y of 1
    data[block_start + 3 * 56 + 48: block_start + 3 * 56 + 56] = np.float64(0.5).tobytes()
    stamp, rows, robots = batched.pose_array_rows(bytes(data), 4)
    assert stamp == 5 and robots.tolist() == [0, 2]
    assert rows[:, 0].tolist() == [0.0, 2.0] and rows.shape == (2, 6)
    with pytest.raises(ValueError, match='PoseArray of 4 poses: this graph has num_robots = 5'):
        batched.pose_array_rows(bytes(data), 5)
    with pytest.raises(ValueError, match='cut short'):
        batched.decode_pose_array(bytes(data[:-8]))
    with pytest.raises(ValueError, match='not a CDR PoseArray'):
        batched.decode_pose_array(b'\x01\x02')


@pytest.mark.parametrize('n', [1, 7, 8, 9, 1000])
def test_mode_frame_bytes_read_as_rclpys(n):
    rng = np.random.default_rng(n)
    modes = rng.random(n) < 0.5
    ours = batched.encode_mode_frame(modes, 123_456_789_012)
    msg = ModeFrame()
    msg.header.stamp = time_from_ns(123_456_789_012)
    msg.num_robots = n
    msg.bits = batched.pack_bits(modes)
    # Byte for byte but the padding, which Fast CDR does not clear.
    mine = deserialize_message(ours, ModeFrame)
    assert (mine.header.stamp, mine.num_robots, bytes(mine.bits)) == \
        (msg.header.stamp, n, bytes(msg.bits))
    assert len(ours) == len(serialize_message(msg))
    stamp, bits = batched.decode_mode_frame(serialize_message(msg))
    assert stamp == 123_456_789_012 and np.array_equal(bits, modes)
    # ceil(N / 8) bytes, robot i's bit at (bits[i // 8] >> (i % 8)) & 1.
    packed = bytes(deserialize_message(ours, ModeFrame).bits)
    assert len(packed) == -(-n // 8)
    assert [(packed[i // 8] >> (i % 8)) & 1 for i in range(n)] == modes.astype(int).tolist()


def test_a_short_frame_is_refused():
    with pytest.raises(ValueError, match='fewer than 9 bits'):
        batched.unpack_bits(b'\x01', 9)
    data = batched.encode_mode_frame(np.ones(20, bool), 0)
    with pytest.raises(ValueError, match='cut short'):
        batched.decode_mode_frame(data[:-1])


def _peak_bytes(call) -> int:
    """Return the peak of what `call()` allocated (tracemalloc sees NumPy's buffers)."""
    import tracemalloc
    tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        base = tracemalloc.get_traced_memory()[0]
        call()
        return tracemalloc.get_traced_memory()[1] - base
    finally:
        tracemalloc.stop()


def test_an_oversized_pose_frame_is_refused_from_its_header():
    """Issue 19, item 9: a frame of 10^6 poses (56 MB) costs no decoding and no copy."""
    data = batched.encode_pose_array(np.zeros((10**6, 3)), 5, 'world')
    assert len(data) > 56 * 10**6

    def refuse():
        with pytest.raises(ValueError, match='a PoseArray of 1000000 poses: this graph has '
                                             'num_robots = 6'):
            batched.pose_array_rows(data, 6)

    assert _peak_bytes(refuse) < 10**5
    assert batched.pose_array_header(data) == (5, 10**6)
    # Its header alone says so: the same frame cut after its length is refused the same way.
    with pytest.raises(ValueError, match='of 1000000 poses: this graph'):
        batched.pose_array_rows(data[:40], 6)
    # A frame of the right size is still read.
    stamp, rows, robots = batched.pose_array_rows(data, 10**6)
    assert stamp == 5 and rows.shape == (10**6, 6) and robots.size == 10**6


def test_an_oversized_mode_frame_is_refused_from_its_header():
    data = batched.encode_mode_frame(np.zeros(8 * 10**6, dtype=bool), 7)

    def refuse():
        with pytest.raises(ValueError, match='a mode frame of 8000000 bits: this graph has '
                                             'num_robots = 6'):
            batched.decode_mode_frame(data, 6)

    assert _peak_bytes(refuse) < 10**5
    stamp, bits = batched.decode_mode_frame(data)
    assert stamp == 7 and bits.size == 8 * 10**6
