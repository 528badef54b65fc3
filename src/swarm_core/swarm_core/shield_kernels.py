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

"""Compiled (numba) parts of the collision shield: candidate pairs, the swept bound, demotions.

`swarm_core.shield` finds the pairs of a run that can come close by a cell grid
(`grid_pairs`), skips the exact swept distance of every pair that a rigorous lower bound
already clears (`swept_uncertain`; `shield.swept_min_distance` for the others), and runs
its greedy demotions on the pairs' precomputed unsafe states with a heap
(`demote_greedy`). The cell grid of `swarm_core.predictive_setup` is `grid_pairs` as
well. numba is optional, and the compiled functions are cached on disk
(`swarm_core.compiled`).
"""

from __future__ import annotations

import math

import numpy as np
from swarm_core.compiled import flat, jit, OPTIONS

__all__ = ['demote_greedy', 'grid_pairs', 'swept_uncertain']


@jit(**OPTIONS)
def _swept_uncertain(sx: np.ndarray, sy: np.ndarray, ex: np.ndarray, ey: np.ndarray,
                     mi: np.ndarray, mj: np.ndarray, pi: np.ndarray, pj: np.ndarray,
                     threshold: np.ndarray, sagitta: float, slack: float,
                     out: np.ndarray) -> None:  # pragma: no cover - compiled
    """Mark pairs whose swept distance may fall below their threshold (see the caller)."""
    for p in range(pi.size):
        a = pi[p]
        b = pj[p]
        cx = sx[a] - sx[b]
        cy = sy[a] - sy[b]
        mx = 0.0
        my = 0.0
        movers = 0
        if mi[p]:
            mx += ex[a] - sx[a]
            my += ey[a] - sy[a]
            movers += 1
        if mj[p]:
            mx -= ex[b] - sx[b]
            my -= ey[b] - sy[b]
            movers += 1
        span = mx * mx + my * my
        t = 0.0
        if span > 0.0:
            t = min(1.0, max(0.0, -(cx * mx + cy * my) / span))
        bound = math.sqrt((cx + t * mx) ** 2 + (cy + t * my) ** 2) - movers * sagitta
        scale = abs(sx[a]) + abs(sy[a]) + abs(sx[b]) + abs(sy[b])
        out[p] = bound - slack - 1e-12 * scale < threshold[p]


def swept_uncertain(start: np.ndarray, end: np.ndarray, mi: np.ndarray, mj: np.ndarray,
                    i: np.ndarray, j: np.ndarray, threshold: np.ndarray, sagitta: float,
                    slack: float) -> np.ndarray:
    """Pairs whose swept distance over the period might be below their threshold.

    A lower bound of the centre distance of pair (i, j) over the period, with the given
    robots moving: p_i - p_j runs along the straight segment between its ends (each
    mover along its chord, at constant speed) up to each mover's deviation from its
    chord at the same instant, at most |v| T |omega T| / 8 (the arc's acceleration
    R omega^2 bounds the second derivative of the deviation, which is 0 at both ends).
    A pair is certain (False) where that bound exceeds its threshold by `slack` plus
    1e-12 of the coordinates' size, far beyond the rounding of
    `shield.swept_min_distance` (which is exact, or the chord less the same sagitta),
    which then cannot find it below the threshold either.

    Args:
        start: (M, 3) poses at the start of the period.
        end: (M, 3) poses at its end with every robot moving.
        mi: bool (P,) the first robot of the pair moves.
        mj: bool (P,) the second one moves.
        i: int64 (P,) first robot of each pair.
        j: int64 (P,) second robot of each pair.
        threshold: float64 (P,) thresholds of the pairs, m.
        sagitta: Largest deviation of a mover from its chord (0 when straight), m.
        slack: Margin for the rounding of the exact distance, m.

    Returns:
        bool (P,): True where the exact distance is needed.

    """
    out = np.empty(i.size, np.bool_)
    _swept_uncertain(flat(start[:, 0]), flat(start[:, 1]), flat(end[:, 0]),
                     flat(end[:, 1]), np.ascontiguousarray(mi, np.bool_),
                     np.ascontiguousarray(mj, np.bool_), np.ascontiguousarray(i, np.int64),
                     np.ascontiguousarray(j, np.int64), flat(threshold), float(sagitta),
                     float(slack), out)
    return out


@jit(**OPTIONS)
def _before(count_a: int, a: int, count_b: int, b: int,
            prio: np.ndarray) -> bool:  # pragma: no cover - compiled
    """Whether heap entry (count_a, a) comes before (count_b, b) in the demotion order."""
    if count_a != count_b:
        return count_a > count_b
    if prio[a] != prio[b]:
        higher: bool = prio[a] > prio[b]
        return higher
    return a < b


@jit(**OPTIONS)
def _push(heap_c: np.ndarray, heap_k: np.ndarray, size: int, c: int, k: int,
          prio: np.ndarray) -> int:  # pragma: no cover - compiled
    """Push entry (c, k) on the binary heap of `size` entries; return the new size."""
    pos = size
    while pos > 0:
        parent = (pos - 1) >> 1
        if not _before(c, k, heap_c[parent], heap_k[parent], prio):
            break
        heap_c[pos] = heap_c[parent]
        heap_k[pos] = heap_k[parent]
        pos = parent
    heap_c[pos] = c
    heap_k[pos] = k
    return size + 1


@jit(**OPTIONS)
def _pop(heap_c: np.ndarray, heap_k: np.ndarray, size: int,
         prio: np.ndarray) -> int:  # pragma: no cover - compiled
    """Remove the first entry of the heap of `size` entries; return the new size."""
    size -= 1
    c = heap_c[size]
    k = heap_k[size]
    pos = 0
    while True:
        child = 2 * pos + 1
        if child >= size:
            break
        if child + 1 < size and _before(heap_c[child + 1], heap_k[child + 1],
                                        heap_c[child], heap_k[child], prio):
            child += 1
        if not _before(heap_c[child], heap_k[child], c, k, prio):
            break
        heap_c[pos] = heap_c[child]
        heap_k[pos] = heap_k[child]
        pos = child
    heap_c[pos] = c
    heap_k[pos] = k
    return size


@jit(**OPTIONS)
def _state(moving: np.ndarray, a: int, b: int) -> int:  # pragma: no cover - compiled
    """State of pair (a, b): 0 both move, 1 a alone, 2 b alone, 3 neither (b may be >= N)."""
    ma = moving[a]
    mb = b < moving.size and moving[b]
    if ma and mb:
        return 0
    if ma:
        return 1
    return 2 if mb else 3


@jit(**OPTIONS)
def _demote_greedy(n: int, moving: np.ndarray, prio: np.ndarray, pi: np.ndarray, pj: np.ndarray,
                   bad: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """Greedy demotions of `shield.shield`, one robot at a time, on precomputed pair states.

    bad[p, s] says whether pair p is unsafe in state s (see `_state`; both still is
    never unsafe). moving is updated in place; returns the demotions per run. The robot
    to demote comes from a heap ordered by (unsafe pairs, priority, -index) whose stale
    entries (a count that has changed since) are skipped.
    """
    total = moving.size
    runs = total // n
    # Pairs of every robot (CSR; pj may be an obstacle, index >= total, never demoted).
    start = np.zeros(total + 1, np.int64)
    for p in range(pi.size):
        start[pi[p] + 1] += 1
        if pj[p] < total:
            start[pj[p] + 1] += 1
    for k in range(total):
        start[k + 1] += start[k]
    fill = start[:-1].copy()
    pairs = np.empty(start[total], np.int64)
    for p in range(pi.size):
        pairs[fill[pi[p]]] = p
        fill[pi[p]] += 1
        if pj[p] < total:
            pairs[fill[pj[p]]] = p
            fill[pj[p]] += 1
    count = np.zeros(total, np.int64)
    for p in range(pi.size):
        a = pi[p]
        b = pj[p]
        s = _state(moving, a, b)
        if s < 3 and bad[p, s]:
            if s != 2:
                count[a] += 1
            if s != 1:
                count[b] += 1
    done = np.zeros(runs, np.int64)
    capacity = n + start[total] + 1
    heap_c = np.empty(capacity, np.int64)
    heap_k = np.empty(capacity, np.int64)
    for r in range(runs):
        size = 0
        for k in range(r * n, r * n + n):
            if count[k] > 0:
                size = _push(heap_c, heap_k, size, count[k], k, prio)
        while size > 0:
            c = heap_c[0]
            pick = heap_k[0]
            size = _pop(heap_c, heap_k, size, prio)
            if c != count[pick]:
                continue  # stale: pushed again with its new count
            for q in range(start[pick], start[pick + 1]):
                p = pairs[q]
                a = pi[p]
                b = pj[p]
                if _state(moving, a, b) != 0:
                    continue  # pick alone moves: after the demotion nobody does
                # Both move; after the demotion the other robot alone moves.
                other = b if a == pick else a
                if bad[p, 0]:
                    count[other] -= 1
                if bad[p, 2 if a == pick else 1]:
                    count[other] += 1
                if count[other] > 0:
                    size = _push(heap_c, heap_k, size, count[other], other, prio)
            count[pick] = 0
            moving[pick] = False
            done[r] += 1
    return done


def demote_greedy(n: int, moving: np.ndarray, prio: np.ndarray, i: np.ndarray,
                  j: np.ndarray, bad: np.ndarray) -> np.ndarray:
    """Run the shield's greedy demotions to the end, given every pair's unsafe states.

    The rule of `swarm_core.shield` (one robot per run and round: the mover in the most
    unsafe pairs, then the largest priority, then the lowest index), with the swept
    distances of each candidate pair computed once for each state the demotions can
    reach, so a demotion updates the counts of its own pairs only: O(P log N) in all
    instead of O(P) per demotion.

    Args:
        n: Robots per run.
        moving: bool (B N,) mode 1 now; updated in place to the safe string.
        prio: float64 (B N,) priorities, without NaN.
        i: int64 (P,) first robot of each candidate pair (flat index < B N).
        j: int64 (P,) second robot of each pair (flat index; an obstacle's index is
            >= B N, and it never moves).
        bad: bool (P, 3): the pair is unsafe with both moving, with i alone moving, with
            j alone moving.

    Returns:
        int64 (B,): demotions per run.

    """
    return _demote_greedy(n, moving, np.ascontiguousarray(prio, np.float64),
                          np.ascontiguousarray(i, np.int64), np.ascontiguousarray(j, np.int64),
                          np.ascontiguousarray(bad, np.bool_))


@jit(**OPTIONS)
def _sorted_lower_bound(keys: np.ndarray, order: np.ndarray, lo: int, hi: int,
                        key: int) -> int:  # pragma: no cover - compiled
    """First index j in [lo, hi) with keys[order[j]] >= key, else hi."""
    while lo < hi:
        mid = (lo + hi) >> 1
        if keys[order[mid]] < key:
            lo = mid + 1
        else:
            hi = mid
    return lo


@jit(**OPTIONS)
def _grid_pairs(x: np.ndarray, y: np.ndarray,
                radius: float) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover
    """Pairs (i < k, in no particular order) with (dx^2 + dy^2) < radius^2, by a cell grid."""
    n = x.size
    if n == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    x0 = x[0]
    y0 = y[0]
    for i in range(n):
        x0 = min(x0, x[i])
        y0 = min(y0, y[i])
    top = 0
    for i in range(n):
        top = max(top, int(math.floor((y[i] - y0) / radius)))
    width = top + 3
    keys = np.empty(n, np.int64)
    for i in range(n):
        keys[i] = ((int(math.floor((x[i] - x0) / radius)) + 1) * width
                   + int(math.floor((y[i] - y0) / radius)) + 1)
    order = np.argsort(keys)
    r2 = radius * radius
    cap = 16 * n + 16
    pi = np.empty(cap, np.int64)
    pk = np.empty(cap, np.int64)
    count = 0
    for i in range(n):
        cx = keys[i] // width
        cy = keys[i] % width
        for col in range(cx - 1, cx + 2):
            lo = _sorted_lower_bound(keys, order, 0, n, col * width + cy - 1)
            hi = _sorted_lower_bound(keys, order, lo, n, col * width + cy + 2)
            for q in range(lo, hi):
                k = order[q]
                if k <= i or (x[i] - x[k]) ** 2 + (y[i] - y[k]) ** 2 >= r2:
                    continue
                if count == cap:
                    cap *= 2
                    grow_i = np.empty(cap, np.int64)
                    grow_k = np.empty(cap, np.int64)
                    grow_i[:count] = pi[:count]
                    grow_k[:count] = pk[:count]
                    pi = grow_i
                    pk = grow_k
                pi[count] = i
                pk[count] = k
                count += 1
    return pi[:count].copy(), pk[:count].copy()


def grid_pairs(x: np.ndarray, y: np.ndarray, radius: float
               ) -> tuple[np.ndarray, np.ndarray]:
    """Pairs of points closer than `radius`, found through a cell grid of side radius.

    Args:
        x: float64 (M,) x of the points, m.
        y: float64 (M,) y of the points, m.
        radius: Distance, m (> 0); a pair is listed when dx^2 + dy^2 < radius^2.

    Returns:
        (i, j): int64 (P,) each, i < j, in no particular order.

    """
    return _grid_pairs(flat(x), flat(y), float(radius))
