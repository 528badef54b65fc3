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

"""When the recorder's run ends: the plant's extent and the tally of each per-step topic.

Pure Python (no ROS). The plant's description says the run's last step K; every topic
with one message per step is tallied, and the run is complete once each holds step K, or
``end_timeout`` after its end was due, or ended early once the plant is gone that long.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping, NamedTuple

from swarm_core.completeness import completeness, RunExtent, StepTally


class Ending(NamedTuple):
    """Why a run's recording ends, and what to report as an error first (if anything)."""

    ended: str
    error: str | None = None


def extent_from_info(info: Mapping[str, Any]) -> RunExtent | None:
    """Return the run's extent as the plant's description says it (steps 0 to final_step).

    None for a plant that does not describe its extent (it is recorded until stopped).
    """
    try:
        period = int(info['period_ns'])
        final = info.get('final_step')
        published = info.get('published')
        first = info.get('first_stamp_ns')
        return RunExtent(
            period_ns=period, final_step=None if final is None else int(final),
            first_stamp_ns=None if first is None else int(first),
            lockstep=info.get('timing') == 'lockstep',
            published=None if published is None else int(published))
    except (KeyError, TypeError, ValueError):
        return None


def missed_text(record: Mapping[str, Any], most: int = 4) -> str:
    """Return which steps of which topics a completeness record misses, in one line."""
    parts = []
    for topic, miss in list(record['missed'].items())[:most]:
        steps = ', '.join(f'{a}' if a == b else f'{a}-{b}' for a, b in miss['steps'][:3])
        parts.append(f'{topic} {miss["recorded"]} of {miss["expected"]}'
                     + (f' (steps {steps}{" ..." if len(miss["steps"]) > 3 else ""}'
                        f'{", estimated" if miss["estimated"] else ""})' if steps else ''))
    more = len(record['missed']) - most
    return '; '.join(parts) + (f'; and {more} more topics' if more > 0 else '')


class PoseFlow:
    """Whether the poses flow: a plant's new run id is taken only when they paused.

    A restarted plant's description may come just after its first poses, so a new run
    id is taken while the poses stopped, or within `resume_window_s` after they resumed
    from a pause; while they flow on without a pause, one message does not end a run.
    """

    def __init__(self, resume_window_s: float) -> None:
        """Take a new run id within `resume_window_s` of the poses resuming [s]."""
        self.resume_window_s = resume_window_s
        self._last: float | None = None
        self._resumed_at: float | None = None

    def arrived(self, now: float, timeout: float) -> None:
        """Note a pose's arrival at `now`; after `timeout` [s] without one, they resume."""
        if self._last is not None and now - self._last > timeout:
            self._resumed_at = now
        self._last = now

    def paused(self, now: float, timeout: float) -> bool:
        """Return whether the poses stopped (none for `timeout`), or resumed just now."""
        if self._last is None or now - self._last > timeout:
            return True
        return self._resumed_at is not None and now - self._resumed_at < self.resume_window_s


class RunEnd:
    """The end of one run's recording.

    Attributes:
        per_step: Topics with one message per step: True where the message has a stamp.
        plant_topic: A topic only the plant publishes: the plant is gone without publisher.
        extent: The plant's run (from its description), or None while none came.
        tallies: What was recorded of each per-step topic, once a message of it came.

    """

    def __init__(self, per_step: Mapping[str, bool], plant_topic: str) -> None:
        """Watch the topics of `per_step` (read when asked: it may grow), and the plant."""
        self.per_step = per_step
        self.plant_topic = plant_topic
        self.extent: RunExtent | None = None
        self.tallies: dict[str, StepTally] = {}
        self._end_due: float | None = None
        self._plant_gone: float | None = None
        self._complete_since: float | None = None
        self._plant_seen = False

    def tally(self, topic: str, stamp_ns: int | None, period_ns: int) -> None:
        """Count one message of a per-step topic (at its stamp, if it has one)."""
        tally = self.tallies.get(topic)
        if tally is None:
            tally = self.tallies[topic] = StepTally(period_ns)
        if stamp_ns is None:
            tally.add_unstamped()
        else:
            tally.add(stamp_ns)

    def check(self, now: float, plant_there: bool, end_timeout: float,
              clock_ns: Callable[[], int]) -> Ending | None:
        """Return how the run ended, or None while it goes on.

        Args:
            now: Wall time, monotonic [s].
            plant_there: Whether the plant's topic has a publisher now.
            end_timeout: How long to wait past the end, or for a plant gone [s].
            clock_ns: The node's clock (simulated time in lockstep) [ns].

        """
        extent = self.extent
        self._plant_seen |= plant_there
        if extent is None and self._plant_seen and not plant_there:
            return self._plant_left(None, now, end_timeout)  # gone before its description
        if extent is None or extent.final_step is None:
            return None
        expected = extent.expected_steps
        if expected is None:  # pragma: no cover - final_step + 1 at least
            return None
        tallies = [self.tallies.get(topic) for topic in self.per_step]
        if all(t is not None and t.count >= expected for t in tallies):
            # Every step is in; the plant's last description (finished, the steps it
            # published) goes into the bag too, if it comes within end_timeout.
            if self._complete_since is None:
                self._complete_since = now
            if extent.published is not None or now - self._complete_since > end_timeout:
                return Ending('complete')
            return None
        if self._end_due is None and _end_is_due(extent, tallies, clock_ns):
            self._end_due = now
        if self._end_due is not None and now - self._end_due > end_timeout:
            return Ending('complete')
        return self._plant_left(extent.final_step if not plant_there else -1, now,
                                end_timeout)

    def _plant_left(self, final_step: int | None, now: float,
                    end_timeout: float) -> Ending | None:
        """End the run once the plant is gone (killed, crashed) for end_timeout.

        Args:
            final_step: The run's last step, None if the run's description never came, or
                -1 while the plant is there.
            now: Wall time, monotonic [s].
            end_timeout: How long the plant may be gone [s].

        """
        if final_step == -1:
            self._plant_gone = None
            return None
        if self._plant_gone is None:
            self._plant_gone = now
        elif now - self._plant_gone > end_timeout:
            before = 'its last step' if final_step is None else f'the last step {final_step}'
            return Ending('the plant stopped before its last step',
                          f'the plant left before {before}: no publisher on '
                          f'{self.plant_topic} for {end_timeout} s')
        return None

    def waiting_for(self) -> str:
        """Return, in words, which steps of which topics the recorder still waits for."""
        extent = self.extent
        if extent is None or extent.final_step is None:
            return 'recording (no end of the run known: no simulator_info with final_step)'
        expected = extent.expected_steps
        if expected is None:  # pragma: no cover - final_step + 1 at least
            return 'recording'
        short = [(topic, self.tallies[topic].count if topic in self.tallies else 0)
                 for topic in self.per_step]
        short = [(t, c) for t, c in short if c < expected]
        if not short:
            return f'holding all {expected} steps'
        text = ', '.join(f'{t} (has {c})' for t, c in short[:4])
        return (f'waiting for steps up to {extent.final_step} of {len(short)} topics: {text}'
                + (' ...' if len(short) > 4 else ''))

    def completeness(self, ended: str, period_ns: int) -> dict[str, Any]:
        """Return the run's completeness record (see `swarm_core.completeness`)."""
        tallies = {topic: self.tallies.get(topic) or StepTally(period_ns, stamped=stamped)
                   for topic, stamped in self.per_step.items()}
        return completeness(self.extent, tallies, ended=ended)


def _end_is_due(extent: RunExtent, tallies: list[StepTally | None],
                clock_ns: Callable[[], int]) -> bool:
    """Return whether the run's last step should be in by now."""
    if extent.published is not None:
        return True  # the plant said it finished
    first = extent.first_stamp_ns
    if first is None or extent.final_step is None:
        return False
    last_ns = first + extent.final_step * extent.period_ns
    if any(t is not None and t.stamped and t.last_ns is not None
           and 2 * (t.last_ns - last_ns) >= -extent.period_ns for t in tallies):
        return True
    return not extent.lockstep and clock_ns() >= last_ns + extent.period_ns
