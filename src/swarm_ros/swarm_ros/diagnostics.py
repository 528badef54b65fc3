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

"""A node's health on ``/diagnostics``, as diagnostic_updater publishes it (thin glue).

`NodeHealth` holds a `swarm_core.health.HealthStats` that the node feeds (``step``,
``miss``, ``drop``, ``backlog``, ``idle``, ``note``) and publishes, every
``publish_period_s`` of wall time (1 s), a diagnostic_msgs/DiagnosticArray with one
DiagnosticStatus: name ``<node's full name>: <task>``, ``hardware_id`` (the host by
default), level OK / WARN / ERROR with the rules of `swarm_core.health`, a message
naming the reasons, and the key-values rate [Hz], latency p50 / p99 / max [ms], late
periods, dropped, backlog, ... over the last 5 s. It logs once when the node falls
behind (a warning, or an error for ERROR) and once when it has recovered, never on every
report. The timer runs in the node's executor, so a node blocked in one callback reports
when it is back (with the latency that shows it); until then its /diagnostics falls
silent, which diagnostic_aggregator shows as STALE.
"""

from __future__ import annotations

import socket
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from swarm_core.health import Health, HealthMonitor, HealthStats, Level, Transition, \
    WINDOW_S

__all__ = ['DIAGNOSTICS_QOS', 'DIAGNOSTICS_TOPIC', 'NodeHealth', 'status_message']

#: The ROS convention's topic, absolute: a namespaced node reports there too.
DIAGNOSTICS_TOPIC = '/diagnostics'

#: diagnostic_updater's profile: reliable, volatile, the last 10 arrays.
DIAGNOSTICS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE)


def status_message(health: Health, name: str, hardware_id: str) -> DiagnosticStatus:
    """Return `health` as a DiagnosticStatus named `name` on `hardware_id`."""
    return DiagnosticStatus(
        level=bytes([int(health.level)]), name=name, message=health.message,
        hardware_id=hardware_id,
        values=[KeyValue(key=key, value=value) for key, value in health.values])


class NodeHealth:
    """Publishes one node's health on /diagnostics; see the module docstring.

    Args:
        node: The node that reports (its publisher and timer are created on it).
        task: What the status is about, e.g. ``decisions`` or ``markers``.
        period_s: The node's period T [s].
        deadline_s: Latency above which a step is late [s]; default `period_s`.
        hardware_id: The status's hardware_id; default the host name.
        publish_period_s: Wall time between two reports [s].
        window_s: Span of the statistics [s].

    Attributes:
        stats: The statistics (the node may feed them directly, with its own times).
        name: The status's name, ``<node's full name>: <task>``.
        last: The last report, or None before the first.

    """

    def __init__(self, node: Node, task: str, period_s: float, *,
                 deadline_s: float | None = None, hardware_id: str | None = None,
                 publish_period_s: float = 1.0, window_s: float = WINDOW_S) -> None:
        self.stats = HealthStats(period_s, deadline_s=deadline_s, window_s=window_s,
                                 now=time.monotonic())
        self._node = node
        self.name = f'{node.get_fully_qualified_name().lstrip("/")}: {task}'
        self.hardware_id = socket.gethostname() if hardware_id is None else hardware_id
        self.monitor = HealthMonitor()
        self.last: Health | None = None
        self.published = 0
        self._pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC,
                                          DIAGNOSTICS_QOS)
        self._timer = node.create_timer(publish_period_s, self.publish,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))

    def step(self, latency_s: float) -> None:
        """Record a step done now with its latency [s]."""
        self.stats.step(time.monotonic(), latency_s)

    def miss(self, count: int = 1) -> None:
        """Record `count` periods that passed with no step."""
        self.stats.miss(time.monotonic(), count)

    def drop(self, count: int = 1) -> None:
        """Record `count` inputs dropped now."""
        self.stats.drop(time.monotonic(), count)

    def backlog(self, size: int) -> None:
        """Set the size of what waits now."""
        self.stats.backlog(size)

    def idle(self, idle: bool = True) -> None:
        """Say whether the node has nothing to do (a pause is then no stall)."""
        self.stats.idle(time.monotonic(), idle)

    def note(self, key: str, value: object, level: Level = Level.OK, why: str = '') -> None:
        """Set a key-value of the node's own (see `HealthStats.note`)."""
        self.stats.note(key, value, level, why)

    def publish(self) -> Health:
        """Publish the health now, log a change of story, and return the report."""
        now = time.monotonic()
        health = self.stats.report(now)
        change = self.monitor.update(now, health)
        logger = self._node.get_logger()
        if change is Transition.BEHIND:
            text = f'falling behind ({health.level.name}): {health.message}'
            if health.level >= Level.ERROR:
                logger.error(text)
            else:
                logger.warn(text)
        elif change is Transition.RECOVERED:
            logger.info(f'recovered: {health.message}, '
                        + ', '.join(f'{k} {v}' for k, v in health.values[:5]))
        array = DiagnosticArray()
        array.header.stamp = self._node.get_clock().now().to_msg()
        array.status = [status_message(health, self.name, self.hardware_id)]
        if self._node.context.ok():
            self._pub.publish(array)
            self.published += 1
        self.last = health
        return health

    def destroy(self) -> None:
        """Stop reporting (the node's destroy_node also takes the timer and publisher)."""
        self._timer.cancel()
