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

"""The one pose-set join: per-robot poses assembled into sets that share one stamp (pure).

The controller decides, the metrics node measures and the bag reader reads only sets of
poses that share one stamp; all three join them with :class:`PoseCollector`. It holds
the open set and says when it is ready:

- complete: every robot not known to be absent delivered a pose with the open stamp;
- timed out: ``timeout`` seconds (caller's monotonic clock) after the first pose of the
  open stamp arrived, the robots still missing are declared absent;
- superseded: a newer stamp became a step before the open set completed.

A set closed on time-out or supersession lists the robots that did not deliver as
``stale``; they get mode 0 and are left out of the decision until they deliver again.
A pose repeating the stamp of the set just decided is a duplicate (the simulator resends
a step nobody answered), and a set that closes with fewer than two robots is not a
decided step: it does not move the reference, and its robots' stamps are forgotten.

The swarm's time is what its robots agree on, so that no one message, and no one robot's
clock, can move it:

- Per robot (`PoseCollector.offer`, live): a pose stamped after the newest step is held
  until a quorum of robots (more than half of those not absent, and at least two) has
  delivered the same stamp; then that stamp opens a set (superseding the open one) with
  all of them. A robot whose held pose is overtaken (the swarm opened another step while
  it waited) and which sends another pose ahead is skewed (`Offer.SKEWED`): its clock
  disagrees with the swarm's, it stays absent, and the others go on at full rate. Poses
  stamped more than ``max_ahead_ns`` ahead are held the same way (`Offer.FUTURE`). When
  only a minority still reports (the others silent for ``timeout``), the oldest stamp
  held for ``timeout`` opens a set anyway, so the robots that report are decided on.
- A new run is not bad input: when a quorum of robots (at least two) goes back in time to
  one stamp (a restarted simulator publishing its step 0 again), the collector starts
  over as if new (the offer returns ``Offer.RESTART``), and the poses that went back are
  taken as the new run's. A minority going back stays rejected as running backwards.
- A frame (`PoseCollector.offer_frame`: every robot in one message, one stamp) is one
  message, however many robots it holds: its robots do not vouch for each other. A frame
  is taken at once when it continues the frames' time: its stamp is the open set's, the
  last step's (a duplicate), or at most `HOLD_STEPS` of the frames' own steps (the
  median of their recent advances; ``max_ahead_ns`` until two frames were taken) after
  the newest step. Any other frame (ahead, `Offer.HELD` or `Offer.FUTURE`, or back in
  time, `Offer.BACKWARDS`) is a jump, taken only when `CONFIRM_FRAMES` frames agree on it
  (each at or after the one before, within ``max_ahead_ns``) while the current time has
  been silent for ``timeout``: a frame that continues the current time discards the
  jump. A jump back begins a new run (`Offer.RESTART`). So forged frames interleaved with a live
  plant's never move the swarm's time, and a restarted plant is followed once it has
  published a few frames.

Live, a robot declared absent is not waited for until it delivers again (``skip_absent``),
so one silent robot does not delay every step. Offline (a bag, poses offered in stamp
order, ``timeout`` infinite), ``skip_absent=False`` makes every set wait for every robot,
so a set is complete exactly when all N poses of its stamp are there; and offline every
pose counts as agreed on (there is no live swarm to agree with): a newer stamp opens a set
at once, and a frame is offered pose by pose.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import enum
from typing import Callable, NamedTuple

import numpy as np


#: A robot's latest stamp before its first pose: below every stamp (negative ones too).
_NO_POSE = np.iinfo(np.int64).min

#: Frames that must agree on a jump of the frames' time before it is taken.
CONFIRM_FRAMES = 3

#: A frame more than this many of the frames' own steps after the newest step is a jump.
HOLD_STEPS = 8

#: Recent advances of the frames' time from which their step is learned.
_STEPS_KEPT = 16


class Offer(enum.Enum):
    """What became of one offered pose."""

    ACCEPTED = 'accepted'
    DUPLICATE = 'duplicate'
    LATE = 'late'
    BACKWARDS = 'backwards'
    FUTURE = 'future'
    #: Accepted, and it began a new run: everything collected before was forgotten.
    RESTART = 'restart'
    #: Held ahead of the swarm's time by a robot whose last pose ahead the swarm overtook.
    SKEWED = 'skewed'
    #: A frame's jump ahead, held until further frames confirm it (see the module doc).
    HELD = 'held'


class _Held(NamedTuple):
    """A robot's pose stamped after the newest step, waiting for a quorum."""

    stamp_ns: int
    row: np.ndarray
    since: float
    #: Sets opened before it was held (`PoseCollector._opened`).
    epoch: int


@dataclass
class StampGuard:
    """Rejects a stamp that jumps more than `max_ahead_ns` past its stream's reference.

    The caller gives the reference (the newest stamp of the same stream it accepted, in
    the same clock). A rejected stamp is remembered; a later stamp within `max_ahead_ns`
    of a remembered one confirms the jump and is admitted, so rejections never freeze a
    stream whose time really moved on. With `distinct_sources`, only a stamp of another
    source (another robot) confirms: one source with a bad clock stays rejected.
    """

    max_ahead_ns: int
    distinct_sources: bool = False
    _rejected: dict[int, int] = field(default_factory=dict, init=False)

    def admits(self, stamp_ns: int, reference: int | None, source: int = 0) -> bool:
        """Return whether `stamp_ns` of `source` may be taken, given the `reference` stamp."""
        limit = None if reference is None else reference + self.max_ahead_ns
        if limit is None or stamp_ns <= limit:
            return True
        # Forget what the reference has caught up with, and (distinct) this source's own.
        self._rejected = {s: t for s, t in self._rejected.items() if t > limit
                          and not (self.distinct_sources and s == source)}
        if any(abs(stamp_ns - t) <= self.max_ahead_ns for t in self._rejected.values()):
            self._rejected.clear()
            return True
        self._rejected[source] = stamp_ns
        return False


@dataclass(frozen=True)
class PoseSet:
    """Poses of one stamp: rows (M, 6) [x, y, qx, qy, qz, qw] of robots `present`."""

    stamp_ns: int
    present: np.ndarray
    rows: np.ndarray
    stale: np.ndarray
    newly_absent: tuple[int, ...] = ()


@dataclass
class PoseCollector:
    """Collects per-robot poses into :class:`PoseSet`; see the module docstring."""

    num_robots: int
    timeout: float
    max_ahead_ns: int = 10_000_000_000
    skip_absent: bool = True
    _latest: np.ndarray = field(init=False)
    _absent: np.ndarray = field(init=False)
    _open_stamp: int | None = field(default=None, init=False)
    _open_since: float = field(default=0.0, init=False)
    _rows: dict[int, np.ndarray] = field(default_factory=dict, init=False)
    last_closed: int | None = field(default=None, init=False)
    #: Runs begun after the first (see ``Offer.RESTART``).
    restarts: int = field(default=0, init=False)
    _went_back: dict[int, tuple[int, np.ndarray]] = field(default_factory=dict, init=False)
    _held: dict[int, _Held] = field(default_factory=dict, init=False)
    #: The robots of `_held` by stamp (one look-up per pose, whatever N).
    _held_at: dict[int, set[int]] = field(default_factory=dict, init=False)
    _opened: int = field(default=0, init=False)
    _alive_at: float | None = field(default=None, init=False)
    _jump: list[int] = field(default_factory=list, init=False)
    _advances: list[int] = field(default_factory=list, init=False)
    _skewed: set[int] = field(default_factory=set, init=False)
    #: Take a frame in one NumPy step where possible (False: pose by pose, for tests).
    _fast: bool = field(default=True, init=False, repr=False)

    def __post_init__(self) -> None:
        """Start expecting a pose from every robot."""
        self.reset()

    def reset(self) -> None:
        """Forget every pose and stamp: the next pose begins a run."""
        self._latest = np.full(self.num_robots, _NO_POSE, dtype=np.int64)
        self._absent = np.zeros(self.num_robots, dtype=bool)
        self._absent_count = 0
        self._open_stamp = None
        self._rows = {}
        self.last_closed = None
        self._went_back = {}
        self._held = {}
        self._held_at = {}
        self._alive_at = None
        self._jump = []
        self._advances = []
        self._skewed = set()

    @property
    def absent(self) -> list[int]:
        """Robots currently left out because they missed a set."""
        return np.flatnonzero(self._absent).tolist()

    @property
    def skewed(self) -> list[int]:
        """Robots whose poses run ahead of the swarm's time (see ``Offer.SKEWED``)."""
        return sorted(self._skewed)

    @property
    def reference(self) -> int | None:
        """Newest step: the open set's stamp, else the last decided one (None: none)."""
        last, open_ = self.last_closed, self._open_stamp
        if last is None or open_ is None:
            return open_ if last is None else last
        return max(last, open_)

    @property
    def quorum(self) -> int:
        """Robots that must agree on a stamp before it becomes a step (1 offline)."""
        if not self.skip_absent:
            return 1
        return max(2, (self.num_robots - self._absent_count) // 2 + 1)

    def silent(self, now: float) -> bool:
        """Return whether no pose was taken on the current time for `timeout` (or ever).

        A caller told of a new run by other means (a new run id) can ask whether the
        current run's poses have really stopped.
        """
        return self._alive_at is None or now - self._alive_at > self.timeout

    @property
    def frame_hold_ns(self) -> int:
        """How far after the newest step a frame is taken at once [ns]."""
        if not self._advances:
            return self.max_ahead_ns
        return min(self.max_ahead_ns, HOLD_STEPS * int(np.median(self._advances)))

    def offer(self, index: int, stamp_ns: int, row: np.ndarray,
              now: float) -> tuple[Offer, list[PoseSet]]:
        """Offer robot `index`'s pose; return its fate and the sets it closed."""
        latest = self._latest[index]
        if stamp_ns < latest:
            return self._back_in_time(index, stamp_ns, row, now)
        reference = self.reference
        if stamp_ns != latest and (reference is None or stamp_ns > reference):
            return self._ahead(index, stamp_ns, row, now, reference)
        return self._take(index, stamp_ns, row, now)

    def offer_frame(self, robots: np.ndarray, stamp_ns: int, rows: np.ndarray,
                    now: float) -> tuple[list[Offer], list[PoseSet]]:
        """Offer the poses of one frame (one stamp, one message).

        Args:
            robots: Robot indices (M,), ascending, each once.
            stamp_ns: The frame's stamp.
            rows: Their rows (M, 6).
            now: The caller's monotonic clock [s].

        Returns:
            The fate of each pose, and the sets closed. A frame that continues the frames'
            time is joined as its poses would be one by one (one NumPy step where it can);
            any other is a jump of the frames' time (see the module docstring): every pose
            gets the frame's fate, `Offer.HELD`, `Offer.FUTURE` or `Offer.BACKWARDS`,
            until `CONFIRM_FRAMES` frames confirm it (then the first pose's fate is
            `Offer.RESTART` if it went back). Offline (``skip_absent=False``) the same as
            offering its poses in order.

        """
        robots = np.asarray(robots, dtype=np.int64)
        if not self.skip_absent:
            return self._pose_by_pose(robots, stamp_ns, rows, now, self.offer)
        if robots.size == 0:
            return [], []
        reference = self.reference
        if reference is None or self._continues(stamp_ns, reference):
            self._jump = []
            if reference is not None and stamp_ns > reference:
                self._advances = (self._advances + [stamp_ns - reference])[-_STEPS_KEPT:]
            self._alive_at = now
            return self._take_frame(robots, stamp_ns, rows, now)
        if self._jump and not 0 <= stamp_ns - self._jump[-1] <= self.max_ahead_ns:
            self._jump = []  # it disagrees with the jump so far: start over from it
        self._jump = (self._jump + [stamp_ns])[-CONFIRM_FRAMES:]
        back = stamp_ns < reference
        if len(self._jump) < CONFIRM_FRAMES or not self.silent(now):
            fate = (Offer.BACKWARDS if back else Offer.FUTURE
                    if stamp_ns > reference + self.max_ahead_ns else Offer.HELD)
            return [fate] * robots.size, []
        # Confirmed: the frames' time really moved (a restarted plant, a stretch missed).
        if back:
            self.reset()
            self.restarts += 1
        else:
            self._jump = []
            self._advances = []
        self._alive_at = now
        fates, closed = self._take_frame(robots, stamp_ns, rows, now)
        if back:
            fates[0] = Offer.RESTART
        return fates, closed

    def _continues(self, stamp_ns: int, reference: int) -> bool:
        """Return whether a frame stamped `stamp_ns` continues the frames' time."""
        return (stamp_ns in (self.last_closed, self._open_stamp)
                or reference < stamp_ns <= reference + self.frame_hold_ns)

    def _pose_by_pose(self, robots: np.ndarray, stamp_ns: int, rows: np.ndarray, now: float,
                      offer: Callable[[int, int, np.ndarray, float],
                                      tuple[Offer, list[PoseSet]]]
                      ) -> tuple[list[Offer], list[PoseSet]]:
        fates: list[Offer] = []
        closed: list[PoseSet] = []
        for index, row in zip(robots.tolist(), rows):
            fate, more = offer(index, stamp_ns, row, now)
            fates.append(fate)
            closed += more
        return fates, closed

    def _take_frame(self, robots: np.ndarray, stamp_ns: int, rows: np.ndarray,
                    now: float) -> tuple[list[Offer], list[PoseSet]]:
        """Join a frame's poses, as `_take` one by one; at once where that is the same.

        A frame of robots that are not absent, newer than every set, while no set is
        open, is taken in one NumPy step instead of M joins.
        """
        fast = (self._fast and robots.size > 0
                and (self.last_closed is None or stamp_ns > self.last_closed)
                and self._open_stamp is None
                and bool((self._latest[robots] < stamp_ns).all())
                and not self._absent[robots].any())
        if not fast:
            return self._pose_by_pose(robots, stamp_ns, rows, now, self._take)
        closed = []
        self._latest[robots] = stamp_ns
        self._forget_held_through(stamp_ns)
        self._open_stamp = stamp_ns
        self._open_since = now
        self._opened += 1
        if robots.size >= self._expected() and bool((np.diff(robots) > 0).all()):
            # Every robot expected, ascending and each once: the set closes at once, with
            # the frame's arrays as they are (a copy), no per-robot rows.
            closed.append(self._close(robots.copy(), np.array(rows, dtype=float)))
        else:
            self._rows = dict(zip(robots.tolist(), np.asarray(rows, dtype=float)))
            if len(self._rows) >= self._expected():
                closed.append(self._close())
        return [Offer.ACCEPTED] * robots.size, closed

    def _expected(self) -> int:
        return (self.num_robots - self._absent_count if self.skip_absent
                else self.num_robots)

    def _take(self, index: int, stamp_ns: int, row: np.ndarray,
              now: float) -> tuple[Offer, list[PoseSet]]:
        """Join one pose whose stamp is taken as the swarm's (no quorum asked)."""
        if stamp_ns < self._latest[index]:
            return Offer.BACKWARDS, []
        if stamp_ns == self._latest[index]:
            if stamp_ns == self.last_closed:
                self._alive_at = now
                return Offer.DUPLICATE, []
            return Offer.LATE, []
        self._latest[index] = stamp_ns
        closed = []
        if self._open_stamp is not None and stamp_ns > self._open_stamp:
            closed.append(self._close())
        if self._open_stamp is None:
            if self.last_closed is not None and stamp_ns <= self.last_closed:
                return Offer.LATE, closed
            self._open(stamp_ns, now)
        elif stamp_ns < self._open_stamp:
            return Offer.LATE, closed
        self._add(index, row, now)
        if len(self._rows) >= self._expected():
            closed.append(self._close())
        return Offer.ACCEPTED, closed

    def _open(self, stamp_ns: int, since: float) -> None:
        self._open_stamp = stamp_ns
        self._open_since = since
        self._opened += 1
        # Held poses behind the new step will never be in a set.
        self._forget_held_through(stamp_ns)

    def _forget_held_through(self, stamp_ns: int) -> None:
        """Forget the held poses stamped at or before `stamp_ns`."""
        if any(s <= stamp_ns for s in self._held_at):
            self._held = {i: h for i, h in self._held.items() if h.stamp_ns > stamp_ns}
            self._held_at = {s: r for s, r in self._held_at.items() if s > stamp_ns}

    def _add(self, index: int, row: np.ndarray, now: float) -> None:
        """Put robot `index`'s row in the open set (it is present again)."""
        if self._absent[index]:
            self._absent[index] = False
            self._absent_count -= 1
        self._rows[index] = np.asarray(row, dtype=float)
        self._skewed.discard(index)
        self._alive_at = now

    def _ahead(self, index: int, stamp_ns: int, row: np.ndarray, now: float,
               reference: int | None) -> tuple[Offer, list[PoseSet]]:
        """Hold a pose stamped after the newest step until a quorum has its stamp."""
        old = self._held.get(index)
        skewed = (old is not None and reference is not None and old.stamp_ns > reference
                  and old.epoch < self._opened and old.stamp_ns != stamp_ns)
        if old is not None:
            self._held_at[old.stamp_ns].discard(index)
            if not self._held_at[old.stamp_ns]:
                del self._held_at[old.stamp_ns]
        self._held[index] = _Held(stamp_ns, row, now, self._opened)
        agree = self._held_at.setdefault(stamp_ns, set())
        agree.add(index)
        if len(agree) >= self.quorum:
            return Offer.ACCEPTED, self._open_held(stamp_ns, sorted(agree), now)
        if reference is not None and stamp_ns > reference + self.max_ahead_ns:
            return Offer.FUTURE, []
        if skewed:
            self._skewed.add(index)
        return (Offer.SKEWED if index in self._skewed else Offer.ACCEPTED), []

    def _open_held(self, stamp_ns: int, robots: list[int], now: float) -> list[PoseSet]:
        """Make `stamp_ns` a step with the held poses of `robots`; return the sets closed."""
        closed = []
        if self._open_stamp is not None:
            closed.append(self._close())
        held = [self._held[i] for i in robots]
        self._open(stamp_ns, min(h.since for h in held))
        for i, h in zip(robots, held):
            self._latest[i] = stamp_ns
            self._add(i, h.row, now)
        if len(self._rows) >= self._expected():
            closed.append(self._close())
        return closed

    def _back_in_time(self, index: int, stamp_ns: int, row: np.ndarray,
                      now: float) -> tuple[Offer, list[PoseSet]]:
        """Reject a pose that goes back, unless a quorum of robots went back to its stamp."""
        self._went_back[index] = (stamp_ns, np.asarray(row, dtype=float))
        back = {i: entry for i, entry in self._went_back.items() if entry[0] == stamp_ns}
        if len(back) < max(2, self.quorum):
            return Offer.BACKWARDS, []
        # A new run: start over, with the poses that went back (this one last).
        self.reset()
        self.restarts += 1
        closed = []
        for i, (stamp, earlier) in sorted(back.items(), key=lambda e: e[0] == index):
            closed += self.offer(i, stamp, earlier, now)[1]
        return Offer.RESTART, closed

    def poll(self, now: float) -> PoseSet | None:
        """Close the open set if it waited longer than `timeout`; else return None.

        Live, when no set is open and nothing joined a set for `timeout`, the oldest
        stamp held that long (within ``max_ahead_ns``) opens a set with the robots that
        hold it, and closes as timed out: the robots still reporting go on when too few
        for a quorum do.
        """
        if self._open_stamp is not None:
            if now - self._open_since > self.timeout:
                return self._close()
            return None
        if not self._held or (self._alive_at is not None
                              and now - self._alive_at <= self.timeout):
            return None
        reference = self.reference
        waited = [h.stamp_ns for h in self._held.values() if now - h.since > self.timeout
                  and (reference is None or h.stamp_ns <= reference + self.max_ahead_ns)]
        if not waited:
            return None
        stamp = min(waited)
        closed = self._open_held(stamp, sorted(self._held_at[stamp]), now)
        return closed[0] if closed else self._close()

    def _close(self, present: np.ndarray | None = None,
               rows: np.ndarray | None = None) -> PoseSet:
        """Close the open set: its rows, or `present` (ascending, each once) and `rows`."""
        stamp = self._open_stamp
        if stamp is None:  # pragma: no cover - only an open set is closed
            raise RuntimeError('no open pose set to close')
        if present is None or rows is None:
            present = np.array(sorted(self._rows), dtype=np.int64)
            rows = (np.stack([self._rows[int(i)] for i in present]) if present.size
                    else np.zeros((0, 6)))
        # The robots not in the set, ascending (np.setdiff1d of 0..N-1, in O(N)).
        out = np.ones(self.num_robots, dtype=bool)
        out[present] = False
        missing = np.flatnonzero(out)
        if present.size >= 2:
            newly = tuple(missing[~self._absent[missing]].tolist())
            self._absent[missing] = True
            self._absent_count = int(self._absent.sum())
            self.last_closed = stamp
        else:
            # Not a step anyone can decide on (a lone robot, or a bad clock): forget it.
            newly = ()
            self._latest[present] = _NO_POSE
        result = PoseSet(stamp, present, rows, missing, newly)
        self._open_stamp = None
        self._rows = {}
        return result
