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

"""replay_node and markers_node report their health on /diagnostics, in-process.

A bag replayed into a markers node: both publish a DiagnosticStatus of their own, the
replay's steps are its messages going out on time, the markers' its arrays.
"""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from swarm_analysis.synthetic import write_run
from swarm_clf_controller.markers_node import MarkersNode
from swarm_recorder import replay_node
from swarm_ros.diagnostics import DIAGNOSTICS_QOS, DIAGNOSTICS_TOPIC


@pytest.fixture
def context():
    ctx = Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def _spin_until(executor, condition, timeout=20.0):
    deadline = time.monotonic() + timeout
    while not condition() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.02)
    return condition()


def test_a_replay_into_markers_reports_both_nodes_healthy(tmp_path, context):
    run = write_run(tmp_path / 'run', n=3, steps=40, use_core=False)
    probe = Node('probe', context=context)
    statuses: dict[str, list[DiagnosticStatus]] = {}

    def keep(array: DiagnosticArray) -> None:
        for status in array.status:
            statuses.setdefault(status.name, []).append(status)

    probe.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, keep, DIAGNOSTICS_QOS)
    markers = MarkersNode(context=context, parameter_overrides=[
        Parameter('num_robots', value=3), Parameter('rate', value=30.0)])
    replay = replay_node.ReplayNode(context=context, parameter_overrides=[
        Parameter('bag', value=str(run.path)), Parameter('rate', value=1.0),
        Parameter('topic_regex', value=r'/robot_[0-9]+/pose|/swarm/(switching_string|metrics)'),
        Parameter('wait_for_subscribers', value=1)])
    executor = SingleThreadedExecutor(context=context)
    for node in (probe, markers, replay):
        executor.add_node(node)
    try:
        def counted(name, key):
            return [int({kv.key: kv.value for kv in s.values}[key])
                    for s in statuses.get(name, [])]

        assert _spin_until(executor, lambda: replay.done and any(
            c > 0 for c in counted('markers_node: markers', 'steps total')), timeout=30.0)
        assert _spin_until(executor, lambda: 'replay_node: replay' in statuses)
        assert markers.published > 0
        for name in ('replay_node: replay', 'markers_node: markers'):
            assert statuses[name][-1].level == DiagnosticStatus.OK, statuses[name][-1]
            assert statuses[name][-1].hardware_id
        assert max(counted('markers_node: markers', 'steps total')) <= markers.published
        assert max(counted('replay_node: replay', 'steps total')) > 0
        assert markers.health.stats.late_total == 0
    finally:
        executor.shutdown()
        for node in (replay, markers, probe):
            node.destroy_node()
