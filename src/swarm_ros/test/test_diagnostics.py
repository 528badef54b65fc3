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

"""NodeHealth in-process: /diagnostics levels from fed events, and the two log lines."""

from __future__ import annotations

import gc
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from swarm_ros.diagnostics import DIAGNOSTICS_QOS, DIAGNOSTICS_TOPIC, NodeHealth

T = 0.033


@pytest.fixture
def context():
    """Give a test a context of its own, and destroy every node made in it afterwards."""
    ctx = Context()
    rclpy.init(context=ctx)
    yield ctx
    for node in list(NODES):
        node.destroy_node()
    NODES.clear()
    rclpy.try_shutdown(context=ctx)
    gc.collect()


#: Nodes of the running test.
NODES: list = []


class Logged:
    """Stands in for a node's logger: keeps each line with its severity."""

    def __init__(self):
        self.lines: list[tuple[str, str]] = []

    def __getattr__(self, severity):
        return lambda text, **_: self.lines.append((severity, text))


def setup(context, publish_period_s=0.1):
    node = rclpy.create_node('busy_node', namespace='/ns', context=context)
    probe = rclpy.create_node('probe', context=context)
    NODES.extend([node, probe])
    logged = Logged()
    node.get_logger = lambda: logged
    health = NodeHealth(node, 'decisions', T, hardware_id='lab-pc',
                        publish_period_s=publish_period_s)
    received: list[DiagnosticArray] = []
    probe.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, received.append,
                              DIAGNOSTICS_QOS)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(probe)
    return health, received, logged, executor


def spin_until(executor, condition, timeout=10.0, feed=None):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if feed is not None:
            feed()
        executor.spin_once(timeout_sec=0.01)
        if condition():
            return True
    return False


def level_seen(received, level):
    return lambda: any(a.status[0].level == level for a in received)


def test_levels_follow_the_events_and_each_change_is_logged_once(context):
    health, received, logged, executor = setup(context)
    on_time = lambda: health.step(0.002)  # noqa: E731
    assert spin_until(executor, level_seen(received, DiagnosticStatus.OK), feed=on_time)
    status = received[-1].status[0]
    assert status.name == 'ns/busy_node: decisions' and status.hardware_id == 'lab-pc'
    assert status.message == 'OK'
    values = {kv.key: kv.value for kv in status.values}
    assert float(values['rate [Hz]']) > 10.0 and values['late periods'] == '0'
    assert logged.lines == []

    # Slow steps: p99 latency over T is WARN, over 10 T is ERROR.
    slow = lambda: health.step(3 * T)  # noqa: E731
    assert spin_until(executor, level_seen(received, DiagnosticStatus.WARN), feed=slow)
    assert 'p99 latency' in received[-1].status[0].message
    very_slow = lambda: health.step(12 * T)  # noqa: E731
    assert spin_until(executor, level_seen(received, DiagnosticStatus.ERROR), feed=very_slow)
    assert '10 x deadline' in received[-1].status[0].message
    assert [s for s, _ in logged.lines] == ['warn']  # fell behind: said once
    assert logged.lines[0][1].startswith('falling behind (WARN): p99 latency')

    # A window of steps on time later, and OK for RECOVER_S: recovered, said once.
    start = len(received)
    assert spin_until(executor, lambda: any(
        'recovered' in text for _, text in logged.lines), timeout=20.0, feed=on_time)
    assert [s for s, _ in logged.lines] == ['warn', 'info']
    assert received[-1].status[0].level == DiagnosticStatus.OK
    assert len(received) - start > 5  # many reports, two lines


def test_a_node_that_stops_stepping_is_an_error(context):
    health, received, logged, executor = setup(context)
    assert spin_until(executor, level_seen(received, DiagnosticStatus.OK),
                      feed=lambda: health.step(0.001))
    # No step now: after STALL_PERIODS periods the report is ERROR, logged as an error.
    assert spin_until(executor, level_seen(received, DiagnosticStatus.ERROR))
    assert 'no step for' in received[-1].status[0].message
    assert [s for s, _ in logged.lines] == ['error']


def test_late_periods_and_drops_warn(context):
    health, received, logged, executor = setup(context)
    health.step(0.001)
    health.miss(5)
    health.drop(40)
    health.backlog(7)
    assert spin_until(executor, level_seen(received, DiagnosticStatus.WARN),
                      feed=lambda: health.step(0.001))
    status = received[-1].status[0]
    values = {kv.key: kv.value for kv in status.values}
    assert values['late periods'] == '5' and values['dropped'] == '40'
    assert values['backlog'] == '7' and '40 dropped' in status.message


def test_an_idle_node_is_ok_and_reports_at_its_period(context):
    health, received, logged, executor = setup(context, publish_period_s=0.2)
    health.idle(True)
    start = time.monotonic()
    assert spin_until(executor, lambda: len(received) >= 3)
    assert time.monotonic() - start >= 0.4  # three reports, 0.2 s apart
    assert {a.status[0].level for a in received} == {DiagnosticStatus.OK}
    assert received[-1].status[0].message == 'idle'
