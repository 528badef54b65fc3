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

"""Decisions on a clock: each robot's latest pose, aged and brought to the decision time.

Real localisation stamps each robot's pose on its own (odometry, many motion-capture
drivers), so in realtime mode the controller does not wait for a set of poses that share
one stamp: every T it decides at its own time t on each robot's latest pose. Pure
(NumPy only); the controller keeps the two records and calls `clocked_poses`:

- :class:`LatestPoses`: the newest pose [x, y, theta] of every robot and its stamp;
- :class:`SentBits`: the switching strings sent, each with its send time.

`clocked_poses` says which robots are stale (no pose yet, or a pose older than
``max_age`` at t) and returns the poses of the others, either as received or
extrapolated to t with the model: `swarm_core.dynamics.step_unchecked` over the time
from the pose's stamp to t, split where the bits changed, in the modes that were sent.
The model assumes each robot applied every bit from its send time on (no latency, no
loss) and mode 0 before the first; with the ``exact`` integrator the arcs compose, so a
robot that follows the model is brought to its pose at t exactly, whatever its stamp.
With ``euler`` each piece is one forward Euler step, which equals the simulator's
integration only over whole periods. Times are integer nanoseconds, as stamps are.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import NamedTuple

import numpy as np
from swarm_core.dynamics import step_unchecked
from swarm_core.params import SwarmClfError, SwarmParams, validate_modes
from swarm_core.pose_sets import Offer

__all__ = ['ClockedPoses', 'LatestPoses', 'NO_STAMP', 'SentBits', 'clocked_poses']

#: Stamp of a robot that has no pose yet.
NO_STAMP = -1


def _check_count(num_robots: int) -> int:
    if isinstance(num_robots, bool) or not isinstance(num_robots, (int, np.integer)) \
            or num_robots < 1:
        raise SwarmClfError('num_robots', num_robots, 'an integer >= 1')
    return int(num_robots)


def _check_index(index: int, num_robots: int) -> int:
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) \
            or not 0 <= index < num_robots:
        raise SwarmClfError('robot index', index, f'an integer in [0, {num_robots})')
    return int(index)


@dataclass
class LatestPoses:
    """The newest pose of every robot, and its stamp.

    Attributes:
        num_robots: N.
        max_ahead_ns: A pose stamped more than this after the caller's clock is refused
            (`Offer.FUTURE`), so one bad clock cannot hold a robot's slot.
        poses: (N, 3) float64 [x, y, theta] (NaN where no pose yet).
        stamps_ns: (N,) int64 stamps (`NO_STAMP` where no pose yet).

    """

    num_robots: int
    max_ahead_ns: int = 10_000_000_000
    poses: np.ndarray = field(init=False)
    stamps_ns: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        """Start with no pose of any robot."""
        self.num_robots = _check_count(self.num_robots)
        if int(self.max_ahead_ns) < 0:
            raise SwarmClfError('max_ahead_ns', self.max_ahead_ns, '>= 0')
        self.poses = np.full((self.num_robots, 3), np.nan)
        self.stamps_ns = np.full(self.num_robots, NO_STAMP, dtype=np.int64)

    def offer(self, index: int, stamp_ns: int, pose: np.ndarray, now_ns: int) -> Offer:
        """Take robot `index`'s pose if it is newer than the one held.

        Args:
            index: The robot, 0 <= index < N.
            stamp_ns: The pose's stamp [ns].
            pose: [x, y, theta] [m, m, rad], finite.
            now_ns: The caller's clock, in the stamps' time [ns].

        Returns:
            `Offer.ACCEPTED`; `Offer.DUPLICATE` (the stamp held), `Offer.BACKWARDS` (an
            older stamp) or `Offer.FUTURE` (more than `max_ahead_ns` after `now_ns`),
            which leave the record unchanged.

        Raises:
            SwarmClfError: A bad index, or a pose that is not three finite numbers.

        """
        index = _check_index(index, self.num_robots)
        stamp_ns = int(stamp_ns)
        row = np.asarray(pose, dtype=np.float64)
        if row.shape != (3,) or not np.isfinite(row).all():
            raise SwarmClfError('pose', pose, 'three finite numbers [x, y, theta]')
        if stamp_ns > int(now_ns) + int(self.max_ahead_ns):
            return Offer.FUTURE
        held = int(self.stamps_ns[index])
        if stamp_ns == held:
            return Offer.DUPLICATE
        if stamp_ns < held:
            return Offer.BACKWARDS
        self.poses[index] = row
        self.stamps_ns[index] = stamp_ns
        return Offer.ACCEPTED


@dataclass
class SentBits:
    """The switching strings sent to the robots, each with its send time.

    Attributes:
        num_robots: N.
        times_ns: Send times [ns], non-decreasing.
        modes: (K, N) bool, one string per send time (True = mode 1).

    """

    num_robots: int
    times_ns: np.ndarray = field(init=False)
    modes: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        """Start with nothing sent."""
        self.num_robots = _check_count(self.num_robots)
        self.times_ns = np.zeros(0, dtype=np.int64)
        self.modes = np.zeros((0, self.num_robots), dtype=bool)

    def record(self, t_ns: int, modes: np.ndarray) -> None:
        """Record the string `modes` (N,) sent at `t_ns`.

        A string sent at the time of the last one replaces it.

        Raises:
            SwarmClfError: `t_ns` before the last send time, or modes not (N,) booleans.

        """
        t_ns = int(t_ns)
        modes = validate_modes(modes, (self.num_robots,))
        if self.times_ns.size and t_ns < self.times_ns[-1]:
            raise SwarmClfError('send time t_ns', t_ns,
                                f'>= the last send time {int(self.times_ns[-1])} ns')
        if self.times_ns.size and t_ns == self.times_ns[-1]:
            self.modes[-1] = modes
            return
        self.times_ns = np.append(self.times_ns, np.int64(t_ns))
        self.modes = np.vstack((self.modes, modes[None]))

    def modes_at(self, t_ns: int) -> np.ndarray:
        """Return the string in effect at `t_ns`: the last sent at or before it, else mode 0."""
        k = int(np.searchsorted(self.times_ns, int(t_ns), side='right'))
        if k == 0:
            return np.zeros(self.num_robots, dtype=bool)
        string: np.ndarray = self.modes[k - 1].copy()
        return string

    def forget_before(self, t_ns: int) -> None:
        """Drop the strings no time from `t_ns` on needs (keeps the one in effect at t_ns)."""
        k = int(np.searchsorted(self.times_ns, int(t_ns), side='right')) - 1
        if k > 0:
            self.times_ns = self.times_ns[k:]
            self.modes = self.modes[k:]


class ClockedPoses(NamedTuple):
    """What a decision at time t takes.

    Attributes:
        present: int64 (M,) the robots to decide on, ascending.
        poses: float64 (M, 3) their poses [x, y, theta] at t (or as received).
        stale: int64 (N - M,) the robots left out: no pose, or older than max_age.
        age: float64 (N,) t minus each robot's stamp [s] (inf where no pose; negative
            for a pose stamped after t).

    """

    present: np.ndarray
    poses: np.ndarray
    stale: np.ndarray
    age: np.ndarray


def clocked_poses(poses: np.ndarray, stamps_ns: np.ndarray, t_ns: int, max_age: float,
                  params: SwarmParams, sent: SentBits | None = None, *,
                  extrapolate: bool = True) -> ClockedPoses:
    """Return the poses to decide on at `t_ns` and the robots that are stale.

    A robot is stale when it has no pose (stamp `NO_STAMP`) or its pose is older than
    `max_age` at `t_ns` (t - stamp > max_age; a pose exactly max_age old is fresh). With
    `extrapolate`, each fresh pose stamped before t is advanced to t by the model in the
    modes of `sent` (see the module docstring); a pose stamped at or after t is taken as
    it is. Inputs are not modified.

    Args:
        poses: (N, 3) each robot's latest pose [x, y, theta] (any value where no pose).
        stamps_ns: (N,) their stamps [ns], `NO_STAMP` where no pose.
        t_ns: The decision time, in the stamps' time [ns].
        max_age: Staleness limit [s], > 0.
        params: The robot model (wheel speeds, d_iw, integrator).
        sent: The strings sent so far; None: every robot in mode 0 throughout.
        extrapolate: Advance the poses to t (True) or take them as received.

    Returns:
        A :class:`ClockedPoses`.

    Raises:
        SwarmClfError: Shapes that do not match, a non-finite fresh pose, a bad max_age,
            or `sent` for another N.

    """
    stamps = np.asarray(stamps_ns)
    if stamps.ndim != 1 or stamps.dtype.kind not in 'iu':
        raise SwarmClfError('stamps_ns', stamps_ns, 'a 1-D integer array of ns (N,)')
    stamps = stamps.astype(np.int64)
    n = stamps.size
    arr = np.asarray(poses, dtype=np.float64)
    if arr.shape != (n, 3):
        raise SwarmClfError('poses shape', arr.shape, f'({n}, 3), one row per stamp')
    max_age = float(max_age)
    if not math.isfinite(max_age) or max_age <= 0.0:
        raise SwarmClfError('max_age', max_age, '0 < max_age < inf (s)')
    if sent is not None and sent.num_robots != n:
        raise SwarmClfError('sent.num_robots', sent.num_robots, f'N = {n}')
    t_ns = int(t_ns)
    known = stamps != NO_STAMP
    age = np.full(n, np.inf)
    age[known] = (t_ns - stamps[known]) * 1e-9
    # In integer ns, so that a pose exactly max_age old is fresh whatever the rounding.
    limit_ns = int(round(max_age * 1e9))
    fresh = known & (t_ns - stamps <= limit_ns)
    present = np.flatnonzero(fresh)
    out = arr[present].copy()
    if present.size and not np.isfinite(out).all():
        raise SwarmClfError('poses', arr, 'finite [x, y, theta] for every robot with a stamp')
    if extrapolate and present.size:
        out = _advance(out, stamps[present], t_ns, params, sent, present, n)
    return ClockedPoses(present, out, np.flatnonzero(~fresh), age)


def _advance(poses: np.ndarray, stamps: np.ndarray, t_ns: int, params: SwarmParams,
             sent: SentBits | None, robots: np.ndarray, n: int) -> np.ndarray:
    """Advance each pose from its stamp to t_ns, one piece per interval of constant bits."""
    now = stamps.copy()
    times = sent.times_ns if sent is not None else np.zeros(0, dtype=np.int64)
    inside = times[(times > now.min()) & (times < t_ns)]
    for end in [*np.unique(inside).tolist(), t_ns]:
        moving = np.flatnonzero(now < end)
        if not moving.size:
            continue
        # Robots that start this piece at the same time share its duration and its bits.
        starts, inverse = np.unique(now[moving], return_inverse=True)
        groups = np.split(moving[np.argsort(inverse, kind='stable')],
                          np.cumsum(np.bincount(inverse))[:-1])
        for start, group in zip(starts.tolist(), groups):
            modes = (sent.modes_at(start) if sent is not None
                     else np.zeros(n, dtype=bool))[robots[group]]
            piece = params.replace(T=(end - start) * 1e-9)
            poses[group] = step_unchecked(poses[group], modes, piece)
        now[moving] = end
    return poses
