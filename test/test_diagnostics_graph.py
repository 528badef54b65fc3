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

"""Every node of the demo's graph reports its health on /diagnostics."""

from __future__ import annotations

import signal
import subprocess
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from swarm_bringup.graph import GraphConfig, node_command, node_parameters
from swarm_ros.diagnostics import DIAGNOSTICS_QOS, DIAGNOSTICS_TOPIC

NODES = ('metrics_node', 'controller_node', 'markers_node', 'simulator_node')


def _rate(status: DiagnosticStatus) -> float:
    return float({kv.key: kv.value for kv in status.values}.get('rate [Hz]', 0.0))


def test_each_node_of_the_graph_publishes_its_health(tmp_path):
    values = node_parameters(GraphConfig(duration=0.0, timing_mode='realtime',
                                         bag_dir=str(tmp_path), run_name='d'))
    procs = [subprocess.Popen(node_command(exe, values[exe]), stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL) for exe in NODES]
    context = Context()
    rclpy.init(context=context)
    seen: dict[str, DiagnosticStatus] = {}
    try:
        watcher = Node('diagnostics_watcher', context=context)

        def take(msg: DiagnosticArray) -> None:
            for status in msg.status:
                seen[status.name.split(':')[0].lstrip('/')] = status

        watcher.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, take,
                                    DIAGNOSTICS_QOS)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(watcher)
        deadline = time.monotonic() + 90
        # Each node once it has worked: the realtime plant steps, the others follow.
        while time.monotonic() < deadline and not (
                set(NODES) <= set(seen)
                and all(_rate(seen[n]) > 0 for n in ('simulator_node', 'controller_node'))):
            executor.spin_once(timeout_sec=0.1)
    finally:
        for proc in procs:
            proc.send_signal(signal.SIGINT)
        for proc in procs:
            proc.wait(timeout=30)
        rclpy.try_shutdown(context=context)
    assert set(NODES) <= set(seen), sorted(seen)
    for name in NODES:
        status = seen[name]
        assert status.hardware_id and status.level in (DiagnosticStatus.OK,
                                                       DiagnosticStatus.WARN,
                                                       DiagnosticStatus.ERROR)
        keys = {kv.key for kv in status.values}
        assert any(key.startswith('latency') for key in keys), (name, keys)
    # The realtime plant steps at 1/T, and the controller decides on every step.
    assert 15.0 < _rate(seen['simulator_node']) < 45.0
    assert _rate(seen['controller_node']) > 5.0
