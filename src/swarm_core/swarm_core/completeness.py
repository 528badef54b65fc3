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

"""Which steps of a run a recorder holds, per topic, against the run's extent (pure).

A plant says how long its run is: steps 0 to K (``final_step``), one every period T. A
recorder tallies what it wrote of each topic that carries one message per step (poses,
bits, switching strings, metrics) with `StepTally`, in constant memory: a count and the
gaps. `RunExtent` and `completeness` turn the tallies into the record a bag keeps
(``completeness`` in its run info):

- ``lockstep``: step k is stamped exactly k T, so the missed steps are exact;
- ``realtime``: stamps are the plant's clock at publishing. The plant reports how many
  steps it published, which makes the missed count exact; the missed steps themselves are
  estimated from the time gaps (``estimated``: true).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ['RunExtent', 'StepTally', 'completeness', 'step_ranges']


@dataclass(frozen=True)
class RunExtent:
    """The run as its plant describes it.

    Attributes:
        period_ns: T [ns].
        final_step: K, the index of the last step, or None: the run has no planned end.
        first_stamp_ns: Stamp of step 0 [ns] (0 in lockstep), or None while unknown.
        lockstep: True when step k is stamped k T exactly.
        published: Steps the plant published in all (known once it finished), or None.

    """

    period_ns: int
    final_step: int | None
    first_stamp_ns: int | None = 0
    lockstep: bool = True
    published: int | None = None

    @property
    def expected_steps(self) -> int | None:
        """Return how many steps each per-step topic must hold, or None while unknown."""
        if self.published is not None:
            return self.published
        return None if self.final_step is None else self.final_step + 1

    def step_of(self, stamp_ns: int) -> int:
        """Return the index of the step stamped `stamp_ns` (estimated in realtime)."""
        first = self.first_stamp_ns or 0
        return int(round((stamp_ns - first) / self.period_ns))


@dataclass
class StepTally:
    """What a recorder wrote of one per-step topic, in constant memory (but its gaps).

    Attributes:
        count: Distinct stamps written (a repeated stamp counts once).
        first_ns: The first stamp written, or None.
        last_ns: The newest stamp written, or None.
        gaps: (after_ns, before_ns) of each pair of consecutive stamps more than 1.5 T
            apart: the steps between them are missing (or were never published).
        stamped: False for a topic whose messages carry no stamp (counted only).

    """

    period_ns: int
    count: int = 0
    first_ns: int | None = None
    last_ns: int | None = None
    gaps: list[tuple[int, int]] = field(default_factory=list)
    stamped: bool = True

    def add_unstamped(self) -> None:
        """Tally one message that carries no stamp (a Bool bit): counted, not placed."""
        self.stamped = False
        self.count += 1

    def add(self, stamp_ns: int) -> None:
        """Tally one message stamped `stamp_ns` (one older than the newest is ignored)."""
        if self.last_ns is not None and stamp_ns <= self.last_ns:
            return
        if self.last_ns is None:
            self.first_ns = stamp_ns
        elif 2 * (stamp_ns - self.last_ns) > 3 * self.period_ns:
            self.gaps.append((self.last_ns, stamp_ns))
        self.last_ns = stamp_ns
        self.count += 1

    def missed_steps(self, extent: RunExtent) -> list[int]:
        """Return the ends of each range of missed steps, flat [a0, b0, a1, b1, ...]."""
        final = extent.final_step
        if not self.stamped:
            return []  # counted only: where the missing messages were is not known
        if self.first_ns is None or self.last_ns is None:
            return [] if final is None else [0, final]
        out: list[int] = []
        first = extent.step_of(self.first_ns)
        if first > 0:
            out += [0, first - 1]
        for after, before in self.gaps:
            a, b = extent.step_of(after) + 1, extent.step_of(before) - 1
            if a <= b:
                out += [a, b]
        last = extent.step_of(self.last_ns)
        end = final if extent.published is None else extent.published - 1
        if end is not None and last < end:
            out += [last + 1, end]
        return out


def step_ranges(flat: list[int]) -> list[list[int]]:
    """Return [[a0, b0], [a1, b1], ...] of a flat list of range ends."""
    return [[flat[i], flat[i + 1]] for i in range(0, len(flat), 2)]


def _sized(steps: list[int], count: int, last: int) -> list[int]:
    """Return the one range of missed steps resized to the exact `count` missed.

    In realtime the ends of a gap are estimated from stamps (a late timer makes steps
    longer than T), but when it is the only gap its size is exact: the steps published
    less those recorded. A gap at the start or the end keeps that end.
    """
    a, b = steps
    if a == 0:
        return [0, count - 1]
    if b == last:
        return [last - count + 1, last]
    return [a, min(last, a + count - 1)]


def completeness(extent: RunExtent | None, tallies: dict[str, StepTally], *,
                 ended: str) -> dict[str, Any]:
    """Return the bag's completeness record (JSON-serialisable).

    Args:
        extent: The plant's run, or None when no plant described one (real robots).
        tallies: Topic name -> what was written of it.
        ended: Why the recording ended: 'complete' and 'missed steps' are decided here
            from the tallies; any other reason (e.g. 'stopped', 'write failed: ...') is
            kept as it is.

    Returns:
        {final_step, expected_steps, ended, missed: {topic: {expected, recorded, steps,
        estimated}}}: `missed` lists the topics that hold fewer steps than the plant
        published, `steps` the inclusive ranges of step indices missing there.

    """
    expected = None if extent is None else extent.expected_steps
    missed: dict[str, Any] = {}
    if extent is not None and expected is not None:
        for topic, tally in sorted(tallies.items()):
            if tally.count < expected:
                steps = step_ranges(tally.missed_steps(extent))
                if not extent.lockstep and len(steps) == 1:
                    steps = [_sized(steps[0], expected - tally.count, expected - 1)]
                missed[topic] = {
                    'expected': expected, 'recorded': tally.count, 'steps': steps,
                    'estimated': not extent.lockstep,
                }
    if ended == 'complete' and missed:
        ended = 'missed steps'
    return {
        'final_step': None if extent is None else extent.final_step,
        'expected_steps': expected, 'ended': ended, 'missed': missed,
    }
