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

"""A controller stalled by SIGSTOP in a realtime multi-process graph (issue 19, 3 and 11).

The simulator, the controller and the recorder run as processes, in realtime, N = 6 (per
robot and batched) and N = 200 (batched). The
controller is stopped for 400 ms and continued. It must not act on the poses that queued
meanwhile: no decision it sends after the stall is on poses older than max_pose_age when
it is sent (the writer's source timestamp; but for one the signal may catch inside its
publish call), and within a second the latency is back under T (its median: on a
shared, loaded machine any one message may wait longer). While it is
stopped the simulator holds the robots in mode 0 (bit_deadline), so none collides.
"""

from __future__ import annotations

import os
import signal
import statistics
import subprocess
import time

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from swarm_bringup.graph import GraphConfig, node_command, node_parameters
from swarm_core.initial import arena_for
from swarm_interfaces.msg import SwarmMetrics, SwitchingString
from swarm_ros import topics
from swarm_ros.messages import ns_from_time
from swarm_ros.qos import DATA_QOS

STALL_S = 0.4
T_S = 0.033


@pytest.mark.parametrize('transport, n', [('per_robot', 6), ('batched', 6), ('batched', 200)])
def test_a_stalled_controller_drops_its_backlog(tmp_path, transport, n):
    config = GraphConfig(num_robots=n, seed=3, duration=0.0, timing_mode='realtime',
                         record=False, bag_dir=str(tmp_path), run_name='stall',
                         transport=transport, arena=arena_for(n))
    values = node_parameters(config)
    max_age = values['controller_node'].get('max_pose_age', 0.2)
    procs = {name: subprocess.Popen(node_command(name, values[name]))
             for name in ('metrics_node', 'controller_node', 'simulator_node')}
    context = Context()
    rclpy.init(context=context)
    node = Node('stall_watcher', context=context)
    # (send time, stamp) [ns] of each decision: the writer's source timestamp (when the
    # controller published it, whenever it arrives) and the stamp of its poses.
    decisions: list[tuple[int, int]] = []
    collisions: list[int] = []
    node.create_subscription(
        SwitchingString, topics.SWITCHING_STRING_TOPIC,
        lambda m, info: decisions.append((info['source_timestamp'],
                                          ns_from_time(m.header.stamp))), DATA_QOS)
    node.create_subscription(SwarmMetrics, topics.METRICS_TOPIC,
                             lambda m: collisions.append(m.collisions), DATA_QOS)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)

    def spin(seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)

    try:
        end = time.monotonic() + 60.0
        while len(decisions) < 60 and time.monotonic() < end:
            spin(0.1)
        assert len(decisions) >= 60, 'the graph did not start'
        spin(1.0)
        stopped = node.get_clock().now().nanoseconds
        os.kill(procs['controller_node'].pid, signal.SIGSTOP)
        spin(STALL_S)
        resumed = node.get_clock().now().nanoseconds
        os.kill(procs['controller_node'].pid, signal.SIGCONT)
        spin(2.5)
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                proc.send_signal(signal.SIGCONT)
                proc.send_signal(signal.SIGINT)
        for proc in procs.values():
            proc.wait(timeout=30)
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    before = [(sent - stamp) * 1e-9 for sent, stamp in decisions
              if sent < resumed - 10**9 * STALL_S]
    after = [(sent - stamp) * 1e-9 for sent, stamp in decisions if sent > resumed]
    late = [(sent - stamp) * 1e-9 for sent, stamp in decisions if sent > resumed + 10**9]
    print(f'{transport}: latency before the stall: median {statistics.median(before):.4f} s, '
          f'max {max(before):.4f} s; after it: max {max(after):.4f} s; from 1 s after: '
          f'max {max(late):.4f} s')
    # No decision on poses older than max_pose_age after the stall, but for the one the
    # signal may have caught inside its publish call (decided before the stop, on poses
    # stamped before it, its send timestamp taken after): a replayed backlog is many.
    old = [(sent, stamp) for sent, stamp in decisions
           if sent > resumed and (sent - stamp) * 1e-9 >= max_age]
    assert len(old) <= 1 and all(stamp < stopped for _, stamp in old), sorted(after)[-5:]
    # Within a second the latency is back under one period: the backlog is not worked
    # through (the median, since any one message may wait on this shared machine).
    assert statistics.median(late) < T_S, sorted(late)[-5:]
    assert collisions and max(collisions) == 0
