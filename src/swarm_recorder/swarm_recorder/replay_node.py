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

"""replay_node: publish a recorded bag back onto the graph at its recorded timing.

The bag is read with rosbags (a cut bag is recovered as far as it can be read, see
`bag_reader`), and every message is republished as the raw CDR bytes it was recorded with
(``publisher.publish(bytes)``), so subscribers receive exactly the recorded messages, in
the recorded order, with their original header stamps. Message ``k`` of a pass goes out
``(t_k - t_start) / rate`` seconds (steady clock) after the pass started, where ``t_k`` is
its bag log time and ``t_start`` = bag start + ``start_offset``. With ``loop`` the
passes repeat (stamps are not rewritten: time jumps back at each pass); without it the
node exits once the last message went out and subscribers had time to take it.

Every option is a ROS parameter, given as with every other node, e.g.
``ros2 run swarm_recorder replay_node --ros-args -p bag:=bags/demo -p rate:=2.0
-p topics:="[/robot_0/pose, /robot_1/pose]"`` or ``-p topic_regex:="/robot_[0-9]+/pose"``.
By default every topic except /swarm/run_info is replayed. QoS: DATA_QOS, except
/swarm/simulator_info (INFO_QOS, latched) and /clock (CLOCK_QOS). The schedule itself is
`swarm_recorder.replay_schedule`. Its health is on ``/diagnostics``
(`swarm_ros.diagnostics`, task ``replay``): how late the messages go out against their
schedule, late beyond `LATE_S`.
"""

from __future__ import annotations

import importlib
import sys
import time
from typing import Any, Sequence

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.task import Future
from swarm_analysis.bag_reader import iter_raw_messages
from swarm_recorder.replay_schedule import (build_schedule, Player, ReplayError,
                                            select_topics)
from swarm_recorder.specs import node_specs
from swarm_ros import topics as topic_names
from swarm_ros.diagnostics import NodeHealth
from swarm_ros.node_main import run_node
from swarm_ros.qos import CLOCK_QOS, DATA_QOS, INFO_QOS
from swarm_ros.ros_params import declare

__all__ = ['DRAIN_S', 'LATE_S', 'ReplayNode', 'main', 'message_class', 'qos_for_topic']

NODE_NAME = 'replay_node'

#: Time the node keeps spinning after the last message, so that reliable subscribers
#: take it before the publishers go [s].
DRAIN_S = 0.5

#: A message that goes out more than this after its scheduled time is late [s].
LATE_S = 0.1

#: Period of the check for subscribers while ``wait_for_subscribers`` holds the start [s].
_WAIT_POLL_S = 0.05


def message_class(msgtype: str) -> type:
    """Return the Python message class of a ROS 2 type name.

    Args:
        msgtype: e.g. ``geometry_msgs/msg/PoseStamped``.

    Returns:
        The class, imported from its installed package.

    Raises:
        ReplayError: Malformed name or package not installed.

    """
    parts = msgtype.split('/')
    if len(parts) != 3 or not all(parts):
        raise ReplayError(f'malformed message type name {msgtype!r}')
    package, kind, name = parts
    try:
        return getattr(importlib.import_module(f'{package}.{kind}'), name)
    except (ImportError, AttributeError) as err:
        raise ReplayError(f'message type {msgtype} is not installed ({err})') from None


def qos_for_topic(topic: str) -> QoSProfile:
    """Return the QoS profile the graph uses for `topic`, qualified (see swarm_ros.qos)."""
    if topic.endswith('/' + topic_names.SIMULATOR_INFO_TOPIC):
        return INFO_QOS
    if topic == topic_names.CLOCK_TOPIC:
        return CLOCK_QOS
    return DATA_QOS


class ReplayNode(Node):
    """Republish a bag's raw messages at their recorded timing (see the module doc).

    Attributes:
        schedule: One pass of the replay.
        player: Where the replay is.
        finished: Future, done (with the message count) once the last message went out
            (never with ``loop``).
        done: True `DRAIN_S` after that, when the node has nothing left to do; `main`
            then exits.

    """

    def __init__(self, **kwargs: Any) -> None:
        """Read the parameters, load the bag, create publishers and start the timer.

        Args:
            **kwargs: Passed to rclpy's Node (context, parameter_overrides, ...).

        Raises:
            ReplayError: Bad options or no replayable topic.
            swarm_analysis.bag_errors.BagError: The bag cannot be read at all.
            rclpy.exceptions.ParameterException: A value of the wrong type or out of
                its range (InvalidParameterValueException).

        """
        super().__init__(NODE_NAME, **kwargs)
        self.done = False
        values = declare(self, node_specs(NODE_NAME))
        if not values['bag']:
            raise ReplayError('parameter bag is empty: give the bag to replay '
                              '(--ros-args -p bag:=PATH)')
        messages, warnings = iter_raw_messages(values['bag'])
        for text in warnings:
            self.get_logger().warning(text)
        types: dict[str, str] = {}
        for m in messages:
            types.setdefault(m.topic, m.msgtype)
        chosen = select_topics(list(types), names=list(values['topics'] or ()),
                               regex=values['topic_regex'])
        self._pubs: dict[str, Any] = {}
        for topic in chosen:
            try:
                cls = message_class(types[topic])
            except ReplayError as err:
                self.get_logger().error(f'{topic} is not replayed: {err}')
                continue
            self._pubs[topic] = self.create_publisher(cls, topic, qos_for_topic(topic))
        if not self._pubs:
            raise ReplayError(f'{values["bag"]}: none of the selected topics can be replayed')
        selected = [m for m in messages if m.topic in self._pubs]
        self.schedule = build_schedule(selected, rate=values['rate'],
                                       start_offset=values['start_offset'],
                                       bag_start_ns=min(m.t_ns for m in messages))
        self.player = Player(self.schedule, loop=values['loop'])
        self.finished = Future()
        self._wait_for = values['wait_for_subscribers']
        self._wait_until = time.monotonic() + values['wait_timeout']
        self._start: float | None = None
        self.health = NodeHealth(self, 'replay', LATE_S)
        self.health.idle(True)  # until the replay starts
        self._timer = self.create_timer(_WAIT_POLL_S if self._wait_for else 0.0,
                                        self._on_timer,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f'replaying {len(self.schedule)} messages on {len(self._pubs)} topics of '
            f'{values["bag"]} over {self.schedule.offsets[-1]:.3f} s per pass '
            f'(rate {values["rate"]:g}{", loop" if values["loop"] else ""})')

    @property
    def published(self) -> int:
        """Return the number of messages published so far."""
        return self.player.published

    def _ready(self) -> bool:
        if not self._wait_for or time.monotonic() >= self._wait_until:
            return True
        return all(pub.get_subscription_count() >= self._wait_for
                   for pub in self._pubs.values())

    def _on_timer(self) -> None:
        if self.player.finished:  # the drain time after the last message is over
            self._timer.cancel()
            self.done = True
            return
        if self._start is None:
            if not self._ready():
                return
            self._start = time.monotonic()
        elapsed = time.monotonic() - self._start
        first = self.player.next_time()
        due = self.player.due(elapsed)
        for msg in due:
            self._pubs[msg.topic].publish(msg.data)
        if due and first is not None:
            self.health.step(time.monotonic() - self._start - first)
        when = self.player.next_time()
        if when is None:
            self.get_logger().info(f'replay done: {self.published} messages')
            self.finished.set_result(self.published)
            delay = DRAIN_S
        else:
            delay = max(0.0, when - (time.monotonic() - self._start))
        # Nothing to do until the next message, unless it is due within a period.
        self.health.idle(when is None or delay > LATE_S)
        self.health.note('messages published', self.published)
        self._timer.timer_period_ns = int(delay * 1e9)
        self._timer.reset()


def main(args: Sequence[str] | None = None) -> int:
    """Entry point of ``ros2 run swarm_recorder replay_node``; returns the status."""
    return run_node(ReplayNode, package='swarm_recorder', name=NODE_NAME, doc=__doc__,
                    specs=node_specs(NODE_NAME), args=args)


if __name__ == '__main__':
    sys.exit(main())
