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

"""The recorder's keyed join of each decision with its robots' poses of the same stamp.

Pure Python and NumPy (no ROS): poses are kept by stamp and robot until the decision of
that stamp is measured, since a recorder out of the lockstep loop may get one robot's
poses late. Each robot's poses come in order, so a robot past a stamp never brings that
stamp's pose, and a decision waits only for the robots that may still bring it.
"""

from __future__ import annotations

import dataclasses
from typing import Generic, Iterable, Iterator, TypeVar

import numpy as np

D = TypeVar('D')


@dataclasses.dataclass(frozen=True)
class Step(Generic[D]):
    """A decision whose wait is over, and the poses of its stamp that came.

    Attributes:
        stamp_ns: Stamp of the decision and of the poses [ns].
        decision: The decision, as it was given to `StepJoin.decide`.
        robots: Indices (M,) int64 of the robots it decided on whose poses came, in order.
        rows: Their pose rows stacked (M, F) as floats, or None when M < 2 (nothing to
            measure).
        decided: How many robots it decided on (all but its stale ones).

    """

    stamp_ns: int
    decision: D
    robots: np.ndarray
    rows: np.ndarray | None
    decided: int


@dataclasses.dataclass
class _Poses:
    """The pose rows of one stamp: `block` (N, F), row i robot i's where `has` (N,)."""

    block: np.ndarray
    has: np.ndarray


class StepJoin(Generic[D]):
    """Poses by stamp and robot, joined with the decisions of those stamps.

    Attributes:
        rows: Pose rows by stamp (for each, every robot's row and whether it came), until
            the decision of that stamp is measured.
        robot_newest: The newest stamp (N,) of each robot's poses [ns].
        decisions: Decisions waiting for poses by stamp: (decision, stale robots, since).
        early: Decisions stamped before the run's metrics written: a next run's, kept
            for it (`next_run`).
        limit: Stamps of poses, and of decisions, kept at most.

    """

    def __init__(self, num_robots: int, *, max_pending: int, row_budget: int) -> None:
        """Join the poses of `num_robots` robots; keep at most `max_pending` early decisions.

        Args:
            num_robots: N, robots 0 to N - 1.
            max_pending: Early decisions kept at most; also the least `limit`.
            row_budget: Poses (robots x stamps) kept at most, unless `max_pending` stamps
                are more.

        """
        self.num_robots = num_robots
        self.max_pending = max_pending
        self.limit = max(max_pending, row_budget // num_robots)
        self.early: dict[int, tuple[D, frozenset[int], float]] = {}
        self.next_run()

    def next_run(self) -> None:
        """Forget the run's poses and decisions; the early decisions become the new run's."""
        self.rows: dict[int, _Poses] = {}
        self.robot_newest = np.full(self.num_robots, np.iinfo(np.int64).min, dtype=np.int64)
        self.decisions: dict[int, tuple[D, frozenset[int], float]] = self.early
        self.early = {}

    def store(self, index: int, stamp_ns: int, row: np.ndarray, floor_ns: int) -> None:
        """Keep robot `index`'s pose row of `stamp_ns`, unless no later than `floor_ns`.

        `floor_ns` is the stamp of the newest step measured: a pose of it or before is not
        kept, but it still says that the robot's poses have passed its stamp.
        """
        if stamp_ns > self.robot_newest[index]:
            self.robot_newest[index] = stamp_ns
        if stamp_ns <= floor_ns:
            return
        at = self.rows.get(stamp_ns)
        if at is None:
            at = self._at(stamp_ns, np.shape(row))
        at.block[index] = row
        at.has[index] = True
        if len(self.rows) > self.limit:
            self._trim()

    def store_frame(self, robots: np.ndarray, stamp_ns: int, rows: np.ndarray,
                    floor_ns: int) -> None:
        """Keep the rows (M, F) of robots (M,), each once, of one stamp: `store` of each.

        In NumPy over the frame, whatever M.
        """
        robots = np.asarray(robots, dtype=np.int64)
        if robots.size == 0:
            return
        self.robot_newest[robots] = np.maximum(self.robot_newest[robots], stamp_ns)
        if stamp_ns <= floor_ns:
            return
        rows = np.asarray(rows, dtype=float)
        at = self._at(stamp_ns, rows.shape[1:])
        at.block[robots] = rows
        at.has[robots] = True
        if len(self.rows) > self.limit:
            self._trim()

    def _at(self, stamp_ns: int, shape: tuple[int, ...]) -> _Poses:
        """Return the poses of `stamp_ns`, new (float rows of `shape`) if none yet."""
        at = self.rows.get(stamp_ns)
        if at is None:
            at = self.rows[stamp_ns] = _Poses(np.zeros((self.num_robots, *shape)),
                                              np.zeros(self.num_robots, dtype=bool))
        return at

    def _trim(self) -> None:
        while len(self.rows) > self.limit:
            del self.rows[min(self.rows)]

    def decide(self, stamp_ns: int, decision: D, stale: Iterable[int], now: float) -> None:
        """Let `decision` of `stamp_ns` (on all robots but `stale`) wait for its poses."""
        self.decisions[stamp_ns] = (decision, frozenset(int(i) for i in stale), now)

    def hold_early(self, stamp_ns: int, decision: D, stale: Iterable[int], now: float) -> None:
        """Keep a decision stamped before the steps measured, for a next run.

        The newest `max_pending` are kept.
        """
        self.early[stamp_ns] = (decision, frozenset(int(i) for i in stale), now)
        while len(self.early) > self.max_pending:
            del self.early[min(self.early)]

    def forget_early(self, now: float, hold_s: float) -> None:
        """Drop the early decisions kept longer than `hold_s` (seconds of `now`)."""
        self.early = {s: e for s, e in self.early.items() if now - e[2] <= hold_s}

    def bound(self) -> None:
        """Drop the oldest waiting decisions beyond `limit` (poses that never come)."""
        while len(self.decisions) > self.limit:
            del self.decisions[min(self.decisions)]

    def take(self, now: float, timeout: float) -> Iterator[Step[D]]:
        """Yield, in stamp order, the decisions whose wait is over, and their poses.

        A decision waits for the pose of every robot it decided on, at its stamp, until
        that robot's poses have passed the stamp or `timeout` (seconds of `now`) after it
        came; the first one still waiting stops the walk, so decisions come out in stamp
        order. A decision is taken, and the poses of its stamp and before forgotten, as it
        is yielded: what the caller does not draw stays.
        """
        while self.decisions:
            stamp = min(self.decisions)
            decision, stale, since = self.decisions[stamp]
            at = self.rows.get(stamp)
            decided = np.ones(self.num_robots, dtype=bool)
            decided[[i for i in stale if 0 <= i < self.num_robots]] = False
            has = at.has if at is not None else np.zeros(self.num_robots, dtype=bool)
            have = np.flatnonzero(decided & has)
            waiting = decided & ~has & (self.robot_newest <= stamp)
            if waiting.any() and now - since <= timeout:
                return
            del self.decisions[stamp]
            for old in [s for s in self.rows if s <= stamp]:
                del self.rows[old]
            stacked = at.block[have] if at is not None and have.size >= 2 else None
            yield Step(stamp, decision, have.astype(np.int64), stacked, int(decided.sum()))
