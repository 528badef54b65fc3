#!/usr/bin/env python3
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

"""Benchmark of the one pose decoder against the two library deserializers.

`swarm_ros.cdr.pose_row` decodes a PoseStamped from its raw CDR bytes and applies the
pose rule, for the controller, the metrics node and the bag reader. This script times it,
and `decode_pose` (the decoding alone), against BASELINE 1, rclpy's
``deserialize_message`` (what a typed subscription does), and BASELINE 2, rosbags'
``Typestore.deserialize_cdr`` (what the bag reader could use), on the same bytes, in this
run. Each number is the median over repeats of the mean time per call; ratios are against
`decode_pose` in the same run. The last column is the CPU share one process would spend
on decoding at N = 1000 robots and 30 Hz. Run after sourcing tools/env.sh.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import timeit

from geometry_msgs.msg import PoseStamped
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import get_typestore, Stores
from swarm_ros.cdr import decode_pose, pose_row


def sample() -> bytes:
    """Return one serialized pose as the simulator publishes it."""
    msg = PoseStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 345_000_000
    msg.header.frame_id = 'world'
    msg.pose.position.x, msg.pose.position.y = 0.731, -0.254
    msg.pose.orientation.z, msg.pose.orientation.w = 0.6, 0.8
    return serialize_message(msg)


def median_call(func, number: int, repeats: int) -> float:
    """Return the median over `repeats` of the mean seconds per call of `func`."""
    func()
    runs = timeit.repeat(func, number=number, repeat=repeats)
    return statistics.median(t / number for t in runs)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--number', type=int, default=20000, help='calls per repeat')
    parser.add_argument('--repeats', type=int, default=7, help='repeats (median taken)')
    args = parser.parse_args()
    data = sample()
    store = get_typestore(Stores.ROS2_JAZZY)
    cases = {
        'swarm_ros.cdr.decode_pose': lambda: decode_pose(data),
        'swarm_ros.cdr.pose_row (+ pose rule)': lambda: pose_row(data),
        'rclpy deserialize_message (baseline 1)': lambda: deserialize_message(
            data, PoseStamped),
        'rosbags deserialize_cdr (baseline 2)': lambda: store.deserialize_cdr(
            data, 'geometry_msgs/msg/PoseStamped'),
    }
    print(f'{platform.machine()}, Python {platform.python_version()}, {len(data)}-byte '
          f'PoseStamped, {args.repeats} repeats x {args.number} calls')
    times = {name: median_call(func, args.number, args.repeats) for name, func in cases.items()}
    ours = times['swarm_ros.cdr.decode_pose']
    print(f'{"decoder":40s} | us/call | vs decode_pose | CPU at N=1000, 30 Hz')
    for name, t in times.items():
        print(f'{name:40s} | {t * 1e6:7.2f} | {t / ours:12.1f}x | {t * 30_000 * 100:5.1f} %')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
