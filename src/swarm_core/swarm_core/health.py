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

"""The health of one periodic node: rate, latency, late periods, drops; its level.

Pure (no ROS): a node feeds `HealthStats` with events, each with its wall time ``now``
in seconds (``time.monotonic()``), and asks for a `Health` about once a second;
`swarm_ros.diagnostics` publishes it on /diagnostics. The events:

- `HealthStats.step`: one unit of the node's work (a decision, a plant step, a marker
  array, a tick) is out, with its latency [s]; it is late when the latency exceeds the
  deadline (one period unless told otherwise);
- `HealthStats.miss`: periods that passed with no step at all (they count as late);
- `HealthStats.drop`: inputs dropped (a backlog discarded, a stale pose set);
- `HealthStats.backlog`: the size of what waits now;
- `HealthStats.idle`: the node has nothing to do (no input yet, finished), so a pause
  is no stall;
- `HealthStats.note`: a node's own key-value, optionally with a level and a reason.

The statistics cover the last `WINDOW_S` seconds. The levels (`Level`, the values of
diagnostic_msgs/DiagnosticStatus):

- ERROR: not idle and no step for a deadline plus `STALL_PERIODS` periods, or a p99
  latency above `ERROR_LATENCY_FACTOR` deadlines;
- WARN: a p99 latency above the deadline, more than `LATE_WARN_FRACTION` of the periods
  late, or any input dropped in the window;
- OK otherwise.

`HealthMonitor` turns the stream of levels into the two log lines a person needs: one
when the node falls behind (the level leaves OK) and one when it has recovered (OK again
for `RECOVER_S`), never one per report.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
import enum
import math

import numpy as np
from swarm_core.params import SwarmClfError

__all__ = ['ERROR_LATENCY_FACTOR', 'Health', 'HealthMonitor', 'HealthStats',
           'LATE_WARN_FRACTION', 'Level', 'RECOVER_S', 'STALL_PERIODS', 'Transition',
           'WINDOW_S']

#: Span of the statistics: rate, latency percentiles, late and dropped counts [s].
WINDOW_S = 5.0
#: ERROR when a node that is not idle has made no step for this many periods past a deadline.
STALL_PERIODS = 5.0
#: ERROR when the p99 latency exceeds this many deadlines.
ERROR_LATENCY_FACTOR = 10.0
#: WARN when more than this fraction of the window's periods were late (1 %).
LATE_WARN_FRACTION = 0.01
#: A node that fell behind has recovered once it has been OK for this long [s].
RECOVER_S = 2.0
#: Most latencies kept (the window is cut to these at very high rates).
MAX_SAMPLES = 65536


class Level(enum.IntEnum):
    """Level of a status: the values of diagnostic_msgs/DiagnosticStatus."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3


class Transition(enum.Enum):
    """What a new status changed: the node fell behind, or recovered."""

    BEHIND = 'behind'
    RECOVERED = 'recovered'


@dataclass(frozen=True)
class Health:
    """One report of a node's health.

    Attributes:
        level: OK, WARN or ERROR.
        message: 'OK', or the reasons for the level, most severe first.
        values: Key-value pairs (key with its unit, value as text), in a fixed order.

    """

    level: Level
    message: str
    values: tuple[tuple[str, str], ...]


def _positive(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or value <= 0.0:
        raise SwarmClfError(name, value, 'a finite number > 0')
    return float(value)


def _count(name: str, value: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise SwarmClfError(name, value, 'an integer >= 0')
    return int(value)


class HealthStats:
    """Rolling statistics of one periodic node, and its level (see the module doc).

    Args:
        period_s: The node's period T [s] (its nominal time between steps).
        deadline_s: Latency above which a step is late [s]; default `period_s`.
        window_s: Span of the statistics [s].
        now: Wall time of the start [s]; a stall is counted from it.

    Raises:
        SwarmClfError: A period, deadline or window that is not a finite number > 0.

    """

    def __init__(self, period_s: float, *, deadline_s: float | None = None,
                 window_s: float = WINDOW_S, now: float = 0.0) -> None:
        self.period_s = _positive('period_s', period_s)
        self.deadline_s = self.period_s if deadline_s is None else _positive(
            'deadline_s', deadline_s)
        self.window_s = _positive('window_s', window_s)
        self._start = float(now)
        #: (time, latency) of each step in the window.
        self._steps: deque[tuple[float, float]] = deque(maxlen=MAX_SAMPLES)
        #: (time, count) of missed periods and of drops in the window.
        self._missed: deque[tuple[float, int]] = deque()
        self._dropped: deque[tuple[float, int]] = deque()
        self._last_progress = float(now)
        self._idle = False
        self._backlog = 0
        self._notes: dict[str, tuple[str, Level, str]] = {}
        self.steps_total = 0
        self.late_total = 0
        self.dropped_total = 0

    def step(self, now: float, latency_s: float) -> None:
        """Record one step done at `now` [s] with its latency [s] (late if > deadline)."""
        latency = float(latency_s)
        if not math.isfinite(latency):
            raise SwarmClfError('latency_s', latency_s, 'a finite number')
        self._steps.append((float(now), max(0.0, latency)))
        self._last_progress = max(self._last_progress, float(now))
        self.steps_total += 1
        if latency > self.deadline_s:
            self.late_total += 1

    def miss(self, now: float, count: int = 1) -> None:
        """Record `count` periods that passed with no step (each one is late)."""
        count = _count('count', count)
        if count:
            self._missed.append((float(now), count))
            self.late_total += count

    def drop(self, now: float, count: int = 1) -> None:
        """Record `count` inputs dropped at `now` (a discarded backlog, a stale set)."""
        count = _count('count', count)
        if count:
            self._dropped.append((float(now), count))
            self.dropped_total += count

    def backlog(self, size: int) -> None:
        """Set the size of what waits to be processed now."""
        self._backlog = _count('size', size)

    def idle(self, now: float, idle: bool = True) -> None:
        """Say whether the node has nothing to do; a stall counts from its last call."""
        if self._idle and not idle:
            self._last_progress = max(self._last_progress, float(now))
        self._idle = bool(idle)

    def note(self, key: str, value: object, level: Level = Level.OK, why: str = '') -> None:
        """Set a key-value of the node's own; a level above OK gives the report `why`."""
        self._notes[str(key)] = (str(value), Level(level), str(why or key))

    def _prune(self, now: float) -> None:
        horizon = now - self.window_s
        for store in (self._steps, self._missed, self._dropped):
            while store and store[0][0] < horizon:
                store.popleft()

    def report(self, now: float) -> Health:
        """Return the health at `now` [s], over the last `window_s` seconds."""
        now = float(now)
        self._prune(now)
        span = min(self.window_s, max(now - self._start, self.period_s))
        latencies = np.array([lat for _, lat in self._steps], dtype=float)
        late = int(np.count_nonzero(latencies > self.deadline_s)) + sum(
            c for _, c in self._missed)
        periods = latencies.size + sum(c for _, c in self._missed)
        dropped = sum(c for _, c in self._dropped)
        p50, p99, worst = (np.percentile(latencies, (50, 99, 100)) if latencies.size
                           else (math.nan, math.nan, math.nan))
        fraction = late / periods if periods else 0.0
        silent = now - self._last_progress
        reasons: list[tuple[Level, str]] = []
        if not self._idle and silent > self.deadline_s + STALL_PERIODS * self.period_s:
            reasons.append((Level.ERROR, f'no step for {silent:.2f} s '
                                         f'({silent / self.period_s:.0f} periods)'))
        if latencies.size and p99 > ERROR_LATENCY_FACTOR * self.deadline_s:
            reasons.append((Level.ERROR, f'p99 latency {p99 * 1e3:.1f} ms > '
                                         f'{ERROR_LATENCY_FACTOR:g} x deadline '
                                         f'{self.deadline_s * 1e3:.1f} ms'))
        elif latencies.size and p99 > self.deadline_s:
            reasons.append((Level.WARN, f'p99 latency {p99 * 1e3:.1f} ms > deadline '
                                        f'{self.deadline_s * 1e3:.1f} ms'))
        if fraction > LATE_WARN_FRACTION:
            reasons.append((Level.WARN, f'{late} of {periods} periods late '
                                        f'({fraction:.1%})'))
        if dropped:
            reasons.append((Level.WARN, f'{dropped} dropped'))
        for _, level, why in self._notes.values():
            if level > Level.OK:
                reasons.append((level, why))
        reasons.sort(key=lambda r: -r[0])
        level = reasons[0][0] if reasons else Level.OK
        message = '; '.join(text for _, text in reasons) if reasons else (
            'idle' if self._idle else 'OK')

        def ms(value: float) -> str:
            return 'n/a' if math.isnan(value) else f'{value * 1e3:.2f}'

        values = [
            ('rate [Hz]', f'{latencies.size / span:.2f}'),
            ('latency p50 [ms]', ms(p50)),
            ('latency p99 [ms]', ms(p99)),
            ('latency max [ms]', ms(worst)),
            ('late periods', str(late)),
            ('late fraction [%]', f'{100.0 * fraction:.2f}'),
            ('dropped', str(dropped)),
            ('backlog', str(self._backlog)),
            ('since last step [s]', f'{silent:.3f}'),
            ('idle', str(self._idle).lower()),
            ('period [ms]', f'{self.period_s * 1e3:.2f}'),
            ('deadline [ms]', f'{self.deadline_s * 1e3:.2f}'),
            ('window [s]', f'{self.window_s:g}'),
            ('steps total', str(self.steps_total)),
            ('late total', str(self.late_total)),
            ('dropped total', str(self.dropped_total)),
        ]
        values += [(key, value) for key, (value, _, _) in self._notes.items()]
        return Health(level, message, tuple(values))


class HealthMonitor:
    """Which reports change the story: falling behind, and recovering.

    Args:
        recover_s: Time a node that fell behind must stay OK before it has recovered [s].

    """

    def __init__(self, recover_s: float = RECOVER_S) -> None:
        self.recover_s = float(recover_s)
        self.behind = False
        self._ok_since: float | None = None

    def update(self, now: float, health: Health) -> Transition | None:
        """Return BEHIND when `health` leaves OK, RECOVERED once OK again long enough."""
        if health.level > Level.OK:
            self._ok_since = None
            if not self.behind:
                self.behind = True
                return Transition.BEHIND
            return None
        if not self.behind:
            return None
        if self._ok_since is None:
            self._ok_since = float(now)
        if now - self._ok_since >= self.recover_s:
            self.behind = False
            self._ok_since = None
            return Transition.RECOVERED
        return None
