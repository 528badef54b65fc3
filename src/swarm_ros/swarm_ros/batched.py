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

"""The batched transport's two frames, as raw CDR bytes (pure: NumPy and struct only).

- ``swarm/poses``: geometry_msgs/msg/PoseArray, every robot's pose in robot order (pose i
  is robot i's), stamped with the sample time; the convention RViz and Foxglove show.
- ``swarm/modes``: swarm_interfaces/msg/ModeFrame, the N bits packed in ceil(N / 8)
  bytes, least significant bit first: the paper's one-bit downlink as one broadcast frame.

Both are written and read here as bytes, with NumPy over the pose block, so a frame of
1000 poses costs microseconds instead of the milliseconds that building 1000 Pose objects
takes in rclpy; publishers take the bytes as they are (rclpy publishes serialized bytes).

Layout (OMG CDR little-endian, as rmw_fastrtps writes it; offsets counted from the end of
the 4-byte encapsulation header): header.stamp (int32 sec, uint32 nanosec),
header.frame_id (uint32 length with the NUL, then the bytes). A PoseArray then has the
uint32 number of poses, padding to a multiple of 8, and 7 float64 per pose (position x, y,
z, orientation x, y, z, w). A ModeFrame has padding to a multiple of 4, uint32 num_robots,
the uint32 byte count and the bytes.
"""

from __future__ import annotations

import struct

import numpy as np
from swarm_core.geometry import QUATERNION_NORM_TOLERANCE, yaw_to_quaternion

__all__ = ['decode_mode_frame', 'decode_pose_array', 'encode_mode_frame',
           'encode_pose_array', 'pack_bits', 'pose_array_header', 'pose_array_rows',
           'unpack_bits']

_ENCAPSULATION_LE = b'\x00\x01\x00\x00'


def pack_bits(modes: np.ndarray) -> bytes:
    """Return N bits (bool (N,)) packed in ceil(N / 8) bytes, least significant bit first."""
    return np.packbits(np.asarray(modes, dtype=bool), bitorder='little').tobytes()


def unpack_bits(data: bytes | bytearray | memoryview | np.ndarray, n: int) -> np.ndarray:
    """Return the first `n` bits (bool (n,)) of bytes packed by `pack_bits`.

    Raises:
        ValueError: Fewer than ceil(n / 8) bytes.

    """
    raw = np.frombuffer(bytes(data), dtype=np.uint8)
    if raw.size * 8 < n:
        raise ValueError(f'a frame of {raw.size} bytes holds fewer than {n} bits')
    return np.unpackbits(raw, bitorder='little', count=n).astype(bool)


def _header(t_ns: int, frame_id: str) -> bytearray:
    sec, nanosec = divmod(int(t_ns), 1_000_000_000)
    name = frame_id.encode() + b'\x00'
    out = bytearray(_ENCAPSULATION_LE)
    out += struct.pack('<iII', sec, nanosec, len(name)) + name
    return out


def _pad(buf: bytearray, align: int) -> None:
    buf += b'\x00' * (-(len(buf) - 4) % align)


def encode_pose_array(poses: np.ndarray, t_ns: int, frame_id: str = 'world') -> bytes:
    """Return a serialized PoseArray of poses (N, 3) [x, y, theta] sampled at `t_ns`."""
    poses = np.asarray(poses, dtype=float)
    buf = _header(t_ns, frame_id)
    _pad(buf, 4)
    buf += struct.pack('<I', poses.shape[0])
    if poses.shape[0]:
        _pad(buf, 8)
    block = np.zeros((poses.shape[0], 7))
    block[:, 0:2] = poses[:, 0:2]
    block[:, 3], block[:, 4], block[:, 5], block[:, 6] = yaw_to_quaternion(poses[:, 2])
    return bytes(buf) + block.astype('<f8').tobytes()


def _read_header(data: bytes | bytearray | memoryview, kind: str) -> tuple[int, int, str]:
    """Return (stamp ns, offset after frame_id, byte order '<' or '>') of a message."""
    if len(data) < 16 or data[0] != 0 or data[1] not in (0, 1):
        raise ValueError(f'not a CDR {kind} ({len(data)} bytes, encapsulation '
                         f'{bytes(data[:2]).hex()})')
    order = '<' if data[1] == 1 else '>'
    sec, nanosec, length = struct.unpack_from(order + 'iII', data, 4)
    end = 16 + length
    if end > len(data):
        raise ValueError(f'{kind} cut short in its frame_id ({len(data)} bytes)')
    return sec * 1_000_000_000 + nanosec, end, order


def pose_array_header(data: bytes | bytearray | memoryview) -> tuple[int, int]:
    """Return (stamp ns, number of poses) of a serialized PoseArray, reading its header only.

    Constant time whatever the frame's size: a frame can be judged (its stamp, its size)
    before a byte of its poses is read or copied.

    Raises:
        ValueError: The bytes are not a CDR PoseArray (wrong encapsulation, cut short).

    """
    stamp_ns, count, _offset, _order = _pose_array_layout(data)
    return stamp_ns, count


def _pose_array_layout(data: bytes | bytearray | memoryview) -> tuple[int, int, int, str]:
    """Return (stamp ns, number of poses, offset of the first pose, byte order)."""
    stamp_ns, offset, order = _read_header(data, 'PoseArray')
    offset += -(offset - 4) % 4
    if offset + 4 > len(data):
        raise ValueError(f'PoseArray cut short before its length ({len(data)} bytes)')
    (count,) = struct.unpack_from(order + 'I', data, offset)
    offset += 4
    offset += -(offset - 4) % 8
    return stamp_ns, count, offset, order


def _pose_block(data: bytes | bytearray | memoryview,
                num_poses: int | None) -> tuple[int, np.ndarray]:
    """Return (stamp ns, (M, 7) read-only view of the pose block, in the data's byte order).

    Raises:
        ValueError: As `decode_pose_array`.

    """
    stamp_ns, count, offset, order = _pose_array_layout(data)
    if num_poses is not None and count != num_poses:
        raise ValueError(f'a PoseArray of {count} poses: this graph has '
                         f'num_robots = {num_poses}')
    if count == 0:
        return stamp_ns, np.zeros((0, 7))
    if offset + 56 * count > len(data):
        raise ValueError(f'PoseArray of {count} poses cut short ({len(data)} bytes)')
    block = np.frombuffer(data, dtype=order + 'f8', count=7 * count, offset=offset)
    return stamp_ns, block.reshape(count, 7)


def decode_pose_array(data: bytes | bytearray | memoryview,
                      num_poses: int | None = None) -> tuple[int, np.ndarray]:
    """Return (stamp ns, (M, 7) [x, y, z, qx, qy, qz, qw]) of a serialized PoseArray.

    Args:
        data: The serialized message.
        num_poses: If given, a frame of another number of poses is refused from its
            header, before its poses are read or copied (an oversized frame costs
            nothing).

    Raises:
        ValueError: The bytes are not a CDR PoseArray (wrong encapsulation, cut short), or
            not `num_poses` poses.

    """
    stamp_ns, block = _pose_block(data, num_poses)
    return stamp_ns, block.astype(float)


#: The columns of a pose row (`pose_array_rows`) in a pose of the block: all but z.
_ROW_COLUMNS = np.array([0, 1, 3, 4, 5, 6])


def pose_array_rows(data: bytes | bytearray | memoryview,
                    num_robots: int) -> tuple[int, np.ndarray, np.ndarray]:
    """Return (stamp ns, rows (M, 6) [x, y, qx, qy, qz, qw], robots (M,)) of valid poses.

    The rows are what `swarm_core.pose_sets.PoseCollector` joins; a pose that breaks the
    one pose rule (`swarm_core.geometry.pose_error`: finite fields, unit quaternion) is
    left out, as a robot whose pose is missing. The rows are read from the bytes with
    one copy (two when poses are left out).

    Raises:
        ValueError: Undecodable bytes, or a frame of another size than `num_robots`
            (refused from its header, before its poses are read).

    """
    stamp_ns, block = _pose_block(data, num_robots)
    with np.errstate(invalid='ignore', over='ignore'):
        norm = np.sqrt((block[:, 3:7] ** 2).sum(axis=1))
        good = (np.isfinite(block).all(axis=1)
                & (np.abs(norm - 1.0) <= QUATERNION_NORM_TOLERANCE))
    robots = np.flatnonzero(good)
    rows = (block[:, _ROW_COLUMNS] if robots.size == block.shape[0]
            else block[robots][:, _ROW_COLUMNS])
    return stamp_ns, rows.astype(float, copy=False), robots


def encode_mode_frame(modes: np.ndarray, t_ns: int, frame_id: str = '') -> bytes:
    """Return a serialized ModeFrame of the bits `modes` (bool (N,)) stamped `t_ns`."""
    packed = pack_bits(modes)
    buf = _header(t_ns, frame_id)
    _pad(buf, 4)
    buf += struct.pack('<II', len(modes), len(packed))
    return bytes(buf) + packed


def decode_mode_frame(data: bytes | bytearray | memoryview,
                      num_robots: int | None = None) -> tuple[int, np.ndarray]:
    """Return (stamp ns, bits bool (N,)) of a serialized ModeFrame.

    Args:
        data: The serialized message.
        num_robots: If given, a frame of another N is refused from its header, before its
            bits are copied or unpacked.

    Raises:
        ValueError: Undecodable bytes, fewer bytes than num_robots needs, or not
            `num_robots` bits.

    """
    stamp_ns, offset, order = _read_header(data, 'ModeFrame')
    offset += -(offset - 4) % 4
    if offset + 8 > len(data):
        raise ValueError(f'ModeFrame cut short ({len(data)} bytes)')
    n, count = struct.unpack_from(order + 'II', data, offset)
    if num_robots is not None and n != num_robots:
        raise ValueError(f'a mode frame of {n} bits: this graph has num_robots = '
                         f'{num_robots}')
    offset += 8
    if offset + count > len(data):
        raise ValueError(f'ModeFrame of {count} bytes cut short ({len(data)} bytes)')
    return stamp_ns, unpack_bits(bytes(data[offset:offset + count]), n)
