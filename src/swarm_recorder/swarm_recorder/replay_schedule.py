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

"""The replay logic of replay_node: which topics go out, and when each message does.

Pure (no rclpy, no message package): `select_topics` picks the topics of a bag,
`build_schedule` turns the selected messages into one `Schedule` pass (message ``k``
goes out ``(t_k - t_start) / rate`` seconds after the pass starts, where ``t_k`` is its
bag log time and ``t_start`` = bag start + ``start_offset``), and `Player` hands the
messages out by elapsed time, once or, with ``loop``, pass after pass. The caller owns
the clock and the publishers.
"""

from __future__ import annotations

import dataclasses
import math
import re
from typing import Sequence

import numpy as np
from swarm_analysis.bag_metadata import RUN_INFO_TOPIC
from swarm_analysis.bag_reader import RawMessage
from swarm_core.params import SwarmClfError

__all__ = [
    'MAX_RATE',
    'MIN_PASS_S',
    'Player',
    'ReplayError',
    'Schedule',
    'build_schedule',
    'select_topics',
]

#: Largest speed factor (the upper bound of the replay node's ``rate`` parameter).
MAX_RATE = 1000.0
#: Shortest pass [s], so that a loop over a single message does not spin.
MIN_PASS_S = 1e-3


class ReplayError(SwarmClfError):
    """Bad replay options (topic filter, rate, offset) or an unreplayable bag."""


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
            messages (one sampling period of a recorded run), at least `MIN_PASS_S`;
            the next pass of a loop starts this long after the previous one.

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
        rate: Speed factor, 0 < rate <= `MAX_RATE`: 2 replays twice as fast.
        start_offset: Skip the first `start_offset` seconds of the bag (>= 0).
        bag_start_ns: Log time the offset counts from; default the first message's.

    Returns:
        The schedule of one pass.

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
    """Steps through a schedule by elapsed time (the caller owns the clock).

    Attributes:
        schedule: The pass it plays.
        loop: Whether passes repeat.
        index: Index in the pass of the next message.
        passes: Number of complete passes handed out.
        published: Number of messages handed out.

    """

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
