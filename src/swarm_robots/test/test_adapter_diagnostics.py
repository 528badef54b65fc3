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

"""cmd_vel_adapter on /diagnostics, in-process: lost bits warn, a stalled process errs."""

from __future__ import annotations

import gc
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from std_msgs.msg import Bool
from swarm_robots.cmd_vel_adapter import CmdVelAdapter
from swarm_ros.diagnostics import DIAGNOSTICS_QOS, DIAGNOSTICS_TOPIC
from swarm_ros.qos import DATA_QOS


class Logged:
    """Stands in for the node's logger: keeps each line with its severity."""

    def __init__(self):
        self.lines: list[tuple[str, str]] = []

    def __getattr__(self, severity):
        return lambda text, **_: self.lines.append((severity, text))


def spin_until(executor, condition, timeout=15.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.01)
        if condition():
            return True
    return False


def test_lost_bits_warn_and_a_stall_is_an_error_each_logged_once():
    context = Context()
    rclpy.init(context=context)
    nodes = []
    try:
        adapter = CmdVelAdapter(context=context, parameter_overrides=[
            Parameter('num_robots', value=2), Parameter('bit_timeout', value=0.3),
            Parameter('publish_period', value=0.05)])
        probe = rclpy.create_node('probe', context=context)
        nodes += [adapter, probe]
        logged = Logged()
        adapter.get_logger = lambda: logged
        bit = probe.create_publisher(Bool, 'robot_0/mode', DATA_QOS)
        got: list[DiagnosticStatus] = []
        probe.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC,
                                  lambda a: got.extend(a.status), DIAGNOSTICS_QOS)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(adapter)
        executor.add_node(probe)

        assert spin_until(executor, lambda: any(s.level == DiagnosticStatus.OK for s in got))
        assert got[-1].name == 'cmd_vel_adapter: commands'
        # Robot 0 has bits, then loses them: WARN, naming it.
        assert spin_until(executor, lambda: bit.get_subscription_count() >= 1)
        end = time.monotonic() + 0.5
        while time.monotonic() < end:
            bit.publish(Bool(data=True))
            spin_until(executor, lambda: False, timeout=0.05)
        assert spin_until(executor, lambda: got[-1].level == DiagnosticStatus.WARN)
        # Under load the same WARN may also name late periods ('1 of 39 periods late; ...').
        assert got[-1].message.endswith('1 robots lost their mode bits (zero twist)'), \
            got[-1].message
        assert {kv.key: kv.value for kv in got[-1].values}['robots without a bit'] == '2'
        # The process stalls 1 s (as under SIGSTOP): the late tick is an ERROR.
        time.sleep(1.0)
        assert spin_until(executor, lambda: got[-1].level == DiagnosticStatus.ERROR)
        assert 'x deadline' in got[-1].message
        behind = [text for _, text in logged.lines if text.startswith('falling behind')]
        assert len(behind) == 1 and behind[0].startswith('falling behind (WARN)')
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
        gc.collect()
