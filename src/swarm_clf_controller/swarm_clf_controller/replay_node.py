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
`bag_io`), and every message is republished as the raw CDR bytes it was recorded with
(``publisher.publish(bytes)``), so subscribers receive exactly the recorded messages, in
the recorded order, with their original header stamps. Message ``k`` of a pass goes out
``(t_k - t_start) / rate`` seconds (steady clock) after the pass started, where ``t_k`` is
its bag log time and ``t_start`` = bag start + ``start_offset``. With ``loop`` the
passes repeat (stamps are not rewritten: time jumps back at each pass).

The replay logic (`select_topics`, `build_schedule`, `Player`) is pure and tested
without ROS; `ReplayNode` only reads parameters, creates publishers and fires a timer.

Parameters: ``bag`` (path), ``rate`` (speed factor), ``loop``, ``topics`` (names to
replay), ``topic_regex`` (full-match regular expression), ``start_offset`` [s],
``wait_for_subscribers`` (wait until every publisher has this many subscribers) and
``wait_timeout`` [s]. By default every topic except /swarm/run_info is replayed. QoS:
DATA_QOS, except /swarm/simulator_info (INFO_QOS, latched) and /clock (CLOCK_QOS).
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import math
import re
import sys
import time
from typing import Any, Sequence

import numpy as np
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType)
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import InvalidParameterValueException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.task import Future
from rclpy.utilities import remove_ros_args
from swarm_clf_controller.bag_io import BagError, iter_raw_messages, RawMessage, RUN_INFO_TOPIC
from swarm_kinematic_sim import topics as topic_names
from swarm_kinematic_sim.params import SwarmClfError
from swarm_kinematic_sim.qos import CLOCK_QOS, DATA_QOS, INFO_QOS

__all__ = [
    'Player',
    'ReplayError',
    'ReplayNode',
    'Schedule',
    'build_schedule',
    'main',
    'message_class',
    'qos_for_topic',
    'select_topics',
]

NODE_NAME = 'replay_node'
MAX_RATE = 1000.0
MIN_PASS_S = 1e-3


class ReplayError(SwarmClfError):
    """Bad replay options (topic filter, rate, offset) or an unreplayable bag."""

    def __init__(self, message: str) -> None:
        """Build the error from its message."""
        super().__init__(message)


# -- pure replay logic ------------------------------------------------------------------


def select_topics(available: Sequence[str], *, names: Sequence[str] = (),
                  regex: str = '') -> list[str]:
    """Return the topics to replay, in the order of `available`.

    Args:
        available: Topics of the bag.
        names: Topics to replay (each must be in the bag).
        regex: Regular expression; topics it matches in full are replayed too.

    Returns:
        The union of `names` and the `regex` matches; when both are empty, every topic
        but /swarm/run_info (the bag's own description, not a graph topic).

    Raises:
        ReplayError: A named topic is not in the bag, the regex is invalid, or nothing
            is selected.

    """
    available = list(dict.fromkeys(available))
    missing = [n for n in names if n not in available]
    if missing:
        raise ReplayError(f'topic(s) not in the bag: {", ".join(missing)} (the bag has: '
                          f'{", ".join(available[:12])})')
    if not names and not regex:
        chosen = [t for t in available if t != RUN_INFO_TOPIC]
    else:
        try:
            pattern = re.compile(regex) if regex else None
        except re.error as err:
            raise ReplayError(f'invalid topic_regex {regex!r}: {err}') from None
        chosen = [t for t in available
                  if t in names or (pattern is not None and pattern.fullmatch(t))]
    if not chosen:
        raise ReplayError(f'no topic selected (topics={list(names)}, topic_regex={regex!r}; '
                          f'the bag has: {", ".join(available[:12])})')
    return chosen


@dataclasses.dataclass(frozen=True, eq=False)
class Schedule:
    """One replay pass: the messages in order and when each goes out.

    Attributes:
        messages: The messages of a pass, in bag log-time order.
        offsets: (K,) float64 seconds after the pass start at which each is published.
        period: Duration of a pass, s: the last offset plus the median gap between
            messages (one sampling period of a recorded run), at least 1 ms; the next
            pass of a loop starts this long after the previous one.

    """

    messages: tuple[RawMessage, ...]
    offsets: np.ndarray
    period: float

    def __len__(self) -> int:
        """Return the number of messages per pass."""
        return len(self.messages)


def build_schedule(messages: Sequence[RawMessage], *, rate: float = 1.0,
                   start_offset: float = 0.0, bag_start_ns: int | None = None) -> Schedule:
    """Compute when each message of a pass is published.

    Args:
        messages: The selected messages (any order; sorted stably by log time).
        rate: Speed factor (> 0): 2 replays twice as fast.
        start_offset: Skip the first `start_offset` seconds of the bag (>= 0).
        bag_start_ns: Log time the offset counts from; default the first message's.

    Raises:
        ReplayError: Bad rate or offset, or no message left after the offset.

    """
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and 0 < rate <= MAX_RATE):
        raise ReplayError(f'invalid rate={rate!r}: allowed 0 < rate <= {MAX_RATE:g}')
    if not (isinstance(start_offset, (int, float)) and math.isfinite(start_offset)
            and start_offset >= 0):
        raise ReplayError(f'invalid start_offset={start_offset!r}: allowed >= 0 s')
    ordered = sorted(messages, key=lambda m: m.t_ns)
    if not ordered:
        raise ReplayError('no message to replay')
    origin = ordered[0].t_ns if bag_start_ns is None else int(bag_start_ns)
    start_ns = origin + int(round(start_offset * 1e9))
    kept = tuple(m for m in ordered if m.t_ns >= start_ns)
    if not kept:
        span = (ordered[-1].t_ns - origin) * 1e-9
        raise ReplayError(f'start_offset={start_offset} s is past the end of the selected '
                          f'messages ({span:.3f} s after the bag start)')
    offsets = np.array([(m.t_ns - start_ns) * 1e-9 / rate for m in kept])
    gaps = np.diff(offsets)
    gaps = gaps[gaps > 0]
    step = float(np.median(gaps)) if gaps.size else 0.0
    return Schedule(kept, offsets, max(float(offsets[-1]) + step, MIN_PASS_S))


class Player:
    """Steps through a schedule by elapsed time; pure (the caller owns the clock)."""

    def __init__(self, schedule: Schedule, *, loop: bool = False) -> None:
        """Start before the first message of the first pass."""
        self.schedule = schedule
        self.loop = loop
        self.index = 0
        self.passes = 0
        self.published = 0

    @property
    def finished(self) -> bool:
        """Return True once the last message was handed out (never with loop)."""
        return not self.loop and self.passes >= 1

    def next_time(self) -> float | None:
        """Return the elapsed time [s] at which the next message is due, None if done."""
        if self.finished:
            return None
        return self.passes * self.schedule.period + float(self.schedule.offsets[self.index])

    def due(self, elapsed: float) -> list[RawMessage]:
        """Return the messages due by `elapsed` seconds after the start, in order."""
        out: list[RawMessage] = []
        while True:
            when = self.next_time()
            if when is None or when > elapsed:
                return out
            out.append(self.schedule.messages[self.index])
            self.published += 1
            self.index += 1
            if self.index == len(self.schedule):
                self.index = 0
                self.passes += 1


def message_class(msgtype: str) -> type:
    """Return the Python message class of a ROS 2 type name.

    Args:
        msgtype: e.g. ``geometry_msgs/msg/PoseStamped``.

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


def qos_for_topic(topic: str) -> Any:
    """Return the QoS profile the graph uses for `topic` (see swarm_kinematic_sim.qos)."""
    if topic == topic_names.SIMULATOR_INFO_TOPIC:
        return INFO_QOS
    if topic == topic_names.CLOCK_TOPIC:
        return CLOCK_QOS
    return DATA_QOS


# -- the node ---------------------------------------------------------------------------


def _descriptor(description: str, kind: int, *, low: float | None = None,
                high: float | None = None, read_only: bool = True) -> ParameterDescriptor:
    desc = ParameterDescriptor(description=description, type=kind, read_only=read_only)
    if kind == ParameterType.PARAMETER_DOUBLE and (low is not None or high is not None):
        desc.floating_point_range = [FloatingPointRange(
            from_value=float(low), to_value=float(high), step=0.0)]
    if kind == ParameterType.PARAMETER_INTEGER and (low is not None or high is not None):
        desc.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=1)]
    return desc


_PARAMETERS = {
    'bag': ('', _descriptor('Bag to replay: a rosbag2 directory or an .mcap file [path]',
                            ParameterType.PARAMETER_STRING)),
    'rate': (1.0, _descriptor('Replay speed factor: 2.0 replays twice as fast [1]',
                              ParameterType.PARAMETER_DOUBLE, low=0.001, high=MAX_RATE)),
    'loop': (False, _descriptor('Replay the bag again and again (stamps are not rewritten)',
                                ParameterType.PARAMETER_BOOL)),
    'topics': (Parameter.Type.STRING_ARRAY, _descriptor(
        'Topics to replay (with topic_regex: their union); unset: all but /swarm/run_info',
        ParameterType.PARAMETER_STRING_ARRAY)),
    'topic_regex': ('', _descriptor('Replay the topics this regular expression matches in '
                                    'full, e.g. "/robot_[0-9]+/pose"; empty: none',
                                    ParameterType.PARAMETER_STRING)),
    'start_offset': (0.0, _descriptor('Skip this much of the bag from its start [s]',
                                      ParameterType.PARAMETER_DOUBLE, low=0.0, high=1e9)),
    'wait_for_subscribers': (0, _descriptor(
        'Start once every publisher has at least this many subscribers [count]',
        ParameterType.PARAMETER_INTEGER, low=0, high=10000)),
    'wait_timeout': (10.0, _descriptor(
        'Start anyway after waiting this long for subscribers [s]',
        ParameterType.PARAMETER_DOUBLE, low=0.0, high=3600.0)),
}


class ReplayNode(Node):
    """Republish a bag's raw messages at their recorded timing (see the module doc)."""

    def __init__(self, **kwargs: Any) -> None:
        """Read the parameters, load the bag, create publishers and start the timer.

        Raises:
            ReplayError: Bad options or no replayable topic.
            BagError: The bag cannot be read at all.
            rclpy.exceptions.InvalidParameterValueException: A value out of its range.

        """
        super().__init__(NODE_NAME, **kwargs)
        values = {name: self.declare_parameter(name, default, desc).value
                  for name, (default, desc) in _PARAMETERS.items()}
        if not values['bag']:
            raise ReplayError('parameter bag is empty: give the bag to replay')
        messages, warnings = iter_raw_messages(values['bag'])
        for text in warnings:
            self.get_logger().warn(text)
        types = {}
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
        bag_start = min(m.t_ns for m in messages)
        self.schedule = build_schedule(selected, rate=values['rate'],
                                       start_offset=values['start_offset'],
                                       bag_start_ns=bag_start)
        self.player = Player(self.schedule, loop=values['loop'])
        self.finished = Future()
        self._wait_for = values['wait_for_subscribers']
        self._wait_until = time.monotonic() + values['wait_timeout']
        self._start: float | None = None
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = self.create_timer(0.0 if not self._wait_for else 0.05, self._on_timer,
                                        clock=self._steady)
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
        if self._start is None:
            if not self._ready():
                return
            self._start = time.monotonic()
        for msg in self.player.due(time.monotonic() - self._start):
            self._pubs[msg.topic].publish(msg.data)
        when = self.player.next_time()
        if when is None:
            self._timer.cancel()
            if not self.finished.done():
                self.get_logger().info(f'replay done: {self.player.published} messages')
                self.finished.set_result(self.player.published)
            return
        delay = max(0.0, when - (time.monotonic() - self._start))
        self._timer.timer_period_ns = int(delay * 1e9)
        self._timer.reset()


# -- entry point ------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    """Return the parser of the non-ROS command-line arguments of ``replay_node``."""
    parser = argparse.ArgumentParser(
        prog='replay_node',
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description='Publish a recorded swarm_clf bag back onto the ROS graph at its\n'
                    'recorded timing, as raw CDR (the exact recorded bytes, original\n'
                    'stamps). Options given here override the ROS parameters of the same\n'
                    'name (--ros-args -p rate:=2.0 -p topics:="[/robot_0/pose]" ...).\n'
                    'By default every topic but /swarm/run_info is replayed.',
        epilog='examples:\n'
               '  replay_node bags/demo --topics /robot_0/pose /robot_1/pose --rate 2 '
               '--start-offset 5\n'
               '  replay_node bags/demo --regex "/robot_[0-9]+/pose" --loop\n'
               '  ros2 run swarm_clf_controller replay_node --ros-args -p bag:=bags/demo')
    parser.add_argument('bag', nargs='?', help='bag directory or .mcap file (parameter bag)')
    parser.add_argument('--rate', type=float, help='speed factor, 0.001..1000 (default 1)')
    parser.add_argument('--loop', action='store_true', default=None,
                        help='replay again and again')
    parser.add_argument('--topics', nargs='+', metavar='TOPIC',
                        help='topics to replay (default: all but /swarm/run_info)')
    parser.add_argument('--regex', dest='topic_regex', metavar='RE',
                        help='also replay the topics matching RE in full')
    parser.add_argument('--start-offset', type=float, metavar='S',
                        help='skip the first S seconds of the bag')
    parser.add_argument('--wait-for-subscribers', type=int, metavar='N',
                        help='start once each publisher has N subscribers')
    parser.add_argument('--wait-timeout', type=float, metavar='S',
                        help='start anyway after S seconds of waiting (default 10)')
    return parser


def _overrides(args: argparse.Namespace) -> list[Parameter]:
    out = []
    for name in ('bag', 'rate', 'loop', 'topics', 'topic_regex', 'start_offset',
                 'wait_for_subscribers', 'wait_timeout'):
        value = getattr(args, name)
        if value is not None:
            out.append(Parameter(name, value=value))
    return out


def main(args: Sequence[str] | None = None) -> int:
    """Entry point of ``ros2 run swarm_clf_controller replay_node``; returns the status."""
    argv = list(sys.argv if args is None else args)
    try:
        options = build_parser().parse_args(remove_ros_args(argv)[1:])
    except SystemExit as exc:
        return int(exc.code or 0)
    rclpy.init(args=argv)
    node = None
    status = 0
    try:
        node = ReplayNode(parameter_overrides=_overrides(options))
        rclpy.spin_until_future_complete(node, node.finished)
        # let reliable subscribers take the last messages before the publishers go
        deadline = time.monotonic() + 0.5
        while time.monotonic() < deadline and rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (BagError, ReplayError, InvalidParameterValueException) as exc:
        print(f'replay_node: error: {" ".join(str(exc).split())}', file=sys.stderr)
        status = 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return status


if __name__ == '__main__':
    sys.exit(main())
