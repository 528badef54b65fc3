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

"""Compiled (numba) row sums of the collision-avoidance law, with the NumPy law's bits.

`swarm_core.laws.collision_avoidance_law` reduces every robot i to five row sums over
the other robots k of its run: gx, gy (sum of phi'(d)/d (p_i - p_k)), size (the
magnitudes that bound the rounding of g), vrow (sum of phi) and pole (the signed infinite
terms of pairs at exactly d_min). `row_sums` computes them in O(N^2) time in three steps:

1. far pairs, dx^2 + dy^2 >= (NEAR_FACTOR d_bar)^2 (so d > d_bar for np.hypot too, the
   far branch): phi'(d)/d = (d - d_bar)/d with d = sqrt(dx^2 + dy^2), in a vectorised
   loop, parallel over rows; each row is reduced by one thread in a fixed order, so no
   result depends on the number of threads;
2. near pairs, found through a cell grid of side about d_bar: the exact operations of
   the NumPy law (np.hypot, both branches of `laws.pair_potential`, coincident robots,
   the pole), so every near term has the NumPy law's bits;
3. rows whose switching bit is not certain. sqrt and np.hypot differ by at most 2.5 eps d,
   which moves a far term by at most 2.5 eps (d_bar / d)(|dx| + |dy|) (their sum is
   `band`) beyond a few eps of its size; with the other order of summation, |g - g_numpy|
   <= tol_i + 2.5 eps |v_t| band_i + 2 eps (|g_i| + |h_i|), tol_i the law's tie tolerance.
   A row whose g + threshold is within CERTAIN_FACTOR tol_i + 3 eps |v_t| band_i + 4 eps
   (|g_i| + |h_i| + h_tol_i) of 0 is summed again exactly as NumPy sums it (np.hypot for
   every pair, NumPy's pairwise summation, bit for bit), so g_i has NumPy's bits there.

The switching string is therefore always the NumPy law's, bit for bit; g and V agree to
rounding (a few eps of the terms' size) elsewhere. The collision shield's compiled parts
are in `swarm_core.shield_kernels`, the tree code's in `swarm_core.treecode`.

Threads: below PARALLEL_MIN_PAIRS pair evaluations a call runs on the calling thread
alone, above it on numba's threads (NUMBA_NUM_THREADS or ``numba.set_num_threads``); the
GIL is released while compiled code runs. numba is optional, and the compiled functions
are cached on disk (`swarm_core.compiled`).
"""

from __future__ import annotations

import contextlib
import math
from typing import Iterator, NamedTuple

import numpy as np
from swarm_core.compiled import flat, jit, OPTIONS, prange

try:
    import numba
except ImportError:  # pragma: no cover - the venv pins numba
    numba = None  # type: ignore[assignment]  # numba absent: one thread, no numba API

__all__ = [
    'CERTAIN_FACTOR',
    'GRID_MAX_CELLS',
    'NEAR_FACTOR',
    'PARALLEL_MIN_PAIRS',
    'RowSums',
    'exact_rows',
    'near_grid',
    'near_sums',
    'row_sums',
    'supported',
    'threads_for',
]

#: A row is certain when |g_i + threshold_i| exceeds this many tie tolerances tol_i
#: (plus 4 eps of |g_i|, |h_i| and h's tolerance); the bound of |g - g_numpy| is 2 tol_i.
CERTAIN_FACTOR = 3.0

#: Largest extent of a run, in cells of the near grid, that the kernels accept (the cell
#: keys are int64 and a cell index must be exact); `supported` is False beyond it.
GRID_MAX_CELLS = 1e8

#: Pairs with dx^2 + dy^2 < (NEAR_FACTOR d_bar)^2 are near (summed exactly, both branches);
#: every other pair has d > d_bar in NumPy's np.hypot too, i.e. the far branch.
NEAR_FACTOR = 1.0 + 1e-9

#: Below this many pairs (B N^2) the kernels run on the calling thread alone: on a
#: shared machine a parallel region waits for a descheduled worker (measured at N = 1000,
#: load 2.2 on 2 cores: 16.8 ms median on 2 threads against 2.5 ms on one).
PARALLEL_MIN_PAIRS = 2 ** 22

_EPS = float(np.finfo(np.float64).eps)


class RowSums(NamedTuple):
    """Row sums of the collision-avoidance law, each float64 (R,) for R = B N rows."""

    gx: np.ndarray
    gy: np.ndarray
    size: np.ndarray
    vrow: np.ndarray
    pole: np.ndarray


@jit(**OPTIONS)
def _block_sum(a: np.ndarray, lo: int, n: int) -> float:  # pragma: no cover - compiled
    """Sum of a[lo:lo + n], n <= 128, as NumPy sums such a block (8 accumulators)."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[lo + i]
        return res
    r0: float = a[lo]
    r1: float = a[lo + 1]
    r2: float = a[lo + 2]
    r3: float = a[lo + 3]
    r4: float = a[lo + 4]
    r5: float = a[lo + 5]
    r6: float = a[lo + 6]
    r7: float = a[lo + 7]
    stop = n - n % 8
    i = 8
    while i < stop:
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@jit(**OPTIONS)
def _pairwise_sum(a: np.ndarray, n: int) -> float:  # pragma: no cover - compiled
    """Sum a[:n] in NumPy's pairwise order (float64 add.reduce of a row, bit for bit).

    NumPy halves a segment of more than 128 values (the first half a multiple of 8) and
    adds the two halves' sums; that recursion runs here on an explicit stack (numba
    cannot cache a recursive function).
    """
    if n <= 128:
        return _block_sum(a, 0, n)
    seg_lo = np.empty(192, np.int64)
    seg_n = np.empty(192, np.int64)
    seg_done = np.zeros(192, np.bool_)
    values = np.empty(72)
    seg_lo[0] = 0
    seg_n[0] = n
    top = 1
    count = 0
    while top > 0:
        top -= 1
        lo = seg_lo[top]
        m = seg_n[top]
        if m <= 128:
            values[count] = _block_sum(a, lo, m)
            count += 1
        elif seg_done[top]:
            values[count - 2] = values[count - 2] + values[count - 1]
            count -= 1
        else:
            half = m // 2
            half -= half % 8
            seg_done[top] = True
            top += 1
            seg_lo[top] = lo + half
            seg_n[top] = m - half
            seg_done[top] = False
            top += 1
            seg_lo[top] = lo
            seg_n[top] = half
            seg_done[top] = False
            top += 1
    result: float = values[0]
    return result


@jit(**OPTIONS)
def _pair(dx: float, dy: float, d_bar: float, d_min: float, c0: float, v_t: float, ex: float,
          ey: float) -> tuple[float, float, float, float]:  # pragma: no cover
    """Terms of one pair with the NumPy law's operations: (d, coef, phi, pole term).

    coef = phi'(d)/d (0 for coincident robots and at the pole), phi = phi(d), and the
    pole term -inf * v_t (dp . e) (0 when the move is perpendicular) of a pair at d_min.
    """
    d = math.hypot(dx, dy)
    e = d - d_bar
    if d >= d_bar:
        phi = 0.5 * e * e
        dphi = e
    else:
        w = 1.0 / (d - d_min)
        ew = e * w
        phi = 0.5 * ew * ew
        dphi = c0 * ew * w * w
    if d == 0.0:
        return d, 0.0, phi, 0.0
    coef = dphi / d
    if math.isinf(coef):
        along = v_t * (dx * ex + dy * ey)
        return d, 0.0, phi, (0.0 if along == 0.0 else -math.inf * along)
    return d, coef, phi, 0.0


@jit(**OPTIONS)
def _cell_keys(px: np.ndarray, py: np.ndarray, n: int,
               h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover
    """Cell keys (cx + 1) w + (cy + 1) on a grid of side h of every run, origin and w."""
    runs = px.size // n
    keys = np.empty(px.size, np.int64)
    origin = np.empty((runs, 2))
    width = np.empty(runs, np.int64)
    for b in range(runs):
        base = b * n
        x0 = px[base]
        y0 = py[base]
        for k in range(base, base + n):
            x0 = min(x0, px[k])
            y0 = min(y0, py[k])
        top = 0
        for k in range(base, base + n):
            top = max(top, int(math.floor((py[k] - y0) / h)))
        w = top + 3
        for k in range(base, base + n):
            cx = int(math.floor((px[k] - x0) / h))
            cy = int(math.floor((py[k] - y0) / h))
            keys[k] = (cx + 1) * w + (cy + 1)
        origin[b, 0] = x0
        origin[b, 1] = y0
        width[b] = w
    return keys, origin, width


@jit(**OPTIONS)
def _lower_bound(keys: np.ndarray, lo: int, hi: int,
                 key: int) -> int:  # pragma: no cover - compiled
    """First index j in [lo, hi) with keys[j] >= key (keys sorted), else hi."""
    while lo < hi:
        mid = (lo + hi) >> 1
        if keys[mid] < key:
            lo = mid + 1
        else:
            hi = mid
    return lo


@jit(**OPTIONS)
def _near_sums(px: np.ndarray, py: np.ndarray, ex: np.ndarray, ey: np.ndarray, n: int, r2: float,
               h: float, order: np.ndarray, keys: np.ndarray, origin: np.ndarray,
               width: np.ndarray, d_bar: float, d_min: float, v_t: float,
               out: np.ndarray) -> None:  # pragma: no cover - compiled
    """Sum the pairs with dx^2 + dy^2 < r2 (k != i) exactly, into out (R, 10).

    Columns: gx, gy, size, vrow, pole (the NumPy law's terms), then, for the tree code,
    the far formula's terms of the same pairs: sum (d - d_bar)/d dp (x, y), sum
    (d - d_bar)^2 / 2, sum dp (x, y).
    """
    c0 = d_bar - d_min
    for i in range(px.size):
        b = i // n
        base = b * n
        w = width[b]
        cx = int(math.floor((px[i] - origin[b, 0]) / h))
        cy = int(math.floor((py[i] - origin[b, 1]) / h))
        xi = px[i]
        yi = py[i]
        gx = 0.0
        gy = 0.0
        size = 0.0
        vrow = 0.0
        pole = 0.0
        fx = 0.0
        fy = 0.0
        fv = 0.0
        sx = 0.0
        sy = 0.0
        for col in range(cx, cx + 3):
            lo = col * w + cy
            first = _lower_bound(keys, base, base + n, lo)
            last = _lower_bound(keys, first, base + n, lo + 3)
            for j in range(first, last):
                k = order[j]
                if k == i:
                    continue
                dx = xi - px[k]
                dy = yi - py[k]
                if dx * dx + dy * dy >= r2:
                    continue
                d, coef, phi, term = _pair(dx, dy, d_bar, d_min, c0, v_t, ex[i], ey[i])
                gx += coef * dx
                gy += coef * dy
                size += abs(coef) * (abs(dx) + abs(dy))
                vrow += phi
                pole += term
                e = d - d_bar
                if d > 0.0:
                    fx += e / d * dx
                    fy += e / d * dy
                fv += 0.5 * e * e
                sx += dx
                sy += dy
        out[i, 0] = gx
        out[i, 1] = gy
        out[i, 2] = size
        out[i, 3] = vrow
        out[i, 4] = pole
        out[i, 5] = fx
        out[i, 6] = fy
        out[i, 7] = fv
        out[i, 8] = sx
        out[i, 9] = sy


@jit(parallel=True, fastmath={'reassoc'}, **OPTIONS)
def _far_sums(px: np.ndarray, py: np.ndarray, n: int, r2: float, d_bar: float,
              out: np.ndarray) -> None:  # pragma: no cover - compiled
    """Sum the pairs with dx^2 + dy^2 >= r2 (d > d_bar there), into out (R, 5).

    Columns: gx, gy, size, vrow, and band = sum (d_bar / d) (|dx| + |dy|), which bounds
    how far an error of d moves these terms.
    """
    for i in prange(px.size):
        base = (i // n) * n
        xi = px[i]
        yi = py[i]
        gx = 0.0
        gy = 0.0
        size = 0.0
        vrow = 0.0
        band = 0.0
        for k in range(base, base + n):
            dx = xi - px[k]
            dy = yi - py[k]
            d2 = dx * dx + dy * dy
            far = d2 >= r2
            d = math.sqrt(d2)
            e = d - d_bar
            coef = e / d if far else 0.0
            manhattan = abs(dx) + abs(dy)
            gx += coef * dx
            gy += coef * dy
            size += coef * manhattan
            vrow += 0.5 * e * e if far else 0.0
            band += (1.0 - coef) * manhattan if far else 0.0
        out[i, 0] = gx
        out[i, 1] = gy
        out[i, 2] = size
        out[i, 3] = vrow
        out[i, 4] = band


@jit(parallel=True, **OPTIONS)
def _exact_rows(px: np.ndarray, py: np.ndarray, ex: np.ndarray, ey: np.ndarray, n: int,
                rows: np.ndarray, d_bar: float, d_min: float, v_t: float,
                out: np.ndarray) -> None:  # pragma: no cover
    """Write the NumPy law's row sums of the given rows, bit for bit, into out (R, 5)."""
    c0 = d_bar - d_min
    for j in prange(rows.size):
        i = rows[j]
        base = (i // n) * n
        tx = np.empty(n)
        ty = np.empty(n)
        ts = np.empty(n)
        tv = np.empty(n)
        pole = 0.0
        for k in range(n):
            dx = px[i] - px[base + k]
            dy = py[i] - py[base + k]
            _, coef, phi, term = _pair(dx, dy, d_bar, d_min, c0, v_t, ex[i], ey[i])
            tx[k] = coef * dx
            ty[k] = coef * dy
            ts[k] = abs(coef) * (abs(dx) + abs(dy))
            tv[k] = 0.0 if base + k == i else phi
            pole += term
        out[i, 0] = 0.0 + _pairwise_sum(tx, n)
        out[i, 1] = 0.0 + _pairwise_sum(ty, n)
        out[i, 2] = 0.0 + _pairwise_sum(ts, n)
        out[i, 3] = 0.0 + _pairwise_sum(tv, n)
        out[i, 4] = pole


def threads_for(pairs: int) -> int:
    """Return the threads the kernels use for `pairs` pair evaluations (numba's, or 1).

    Args:
        pairs: Number of pair evaluations of the call (B N^2).

    Returns:
        1 below PARALLEL_MIN_PAIRS (or without numba), else numba's number of threads.

    """
    if numba is None or pairs < PARALLEL_MIN_PAIRS:
        return 1
    return numba.get_num_threads()


@contextlib.contextmanager
def _threads(pairs: int) -> Iterator[None]:
    """Run the enclosed kernels on one thread when there are fewer than PARALLEL_MIN_PAIRS."""
    if numba is None or pairs >= PARALLEL_MIN_PAIRS:
        yield
        return
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        yield
    finally:
        numba.set_num_threads(before)


def supported(px: np.ndarray, py: np.ndarray, d_bar: float) -> bool:
    """Return whether every run fits the near grid (at most GRID_MAX_CELLS cells wide).

    Args:
        px: x of the robots, (B, N), m.
        py: y of the robots, (B, N), m.
        d_bar: CLF target distance, m (the side of a cell is about d_bar).

    Returns:
        True when the compiled kernels accept these positions.

    """
    extent = max(float(np.ptp(px, axis=-1).max()), float(np.ptp(py, axis=-1).max()))
    return extent <= GRID_MAX_CELLS * NEAR_FACTOR * d_bar


def near_grid(px: np.ndarray, py: np.ndarray, radius: float
              ) -> tuple[float, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """Cell grid for the pairs closer than `radius` (cells slightly larger than it).

    Args:
        px: x of the robots, (B, N), m.
        py: y of the robots, (B, N), m.
        radius: Pair distance below which pairs are near, m.

    Returns:
        (cell side, (order, keys, origin, width)), the arguments of the near sums.

    """
    n = px.shape[-1]
    # Cells a little larger than the radius: a pair closer than it (in rounded d^2) is
    # always in neighbouring cells, even with the rounding of the cell index.
    cell = radius * (1.0 + 1e-6)
    keys, origin, width = _cell_keys(flat(px), flat(py), n, cell)
    local = np.argsort(keys.reshape(-1, n), axis=1, kind='stable')
    order = (local + (np.arange(local.shape[0]) * n)[:, None]).reshape(-1)
    return cell, (order, keys[order], origin, width)


def near_sums(px: np.ndarray, py: np.ndarray, ex: np.ndarray, ey: np.ndarray,
              radius: float, d_bar: float, d_min: float, v_t: float) -> np.ndarray:
    """Exact sums over the near pairs of every row (see `_near_sums` for the columns).

    Args:
        px: x of the robots, (B, N), m.
        py: y of the robots, (B, N), m.
        ex: cos(theta), (B, N).
        ey: sin(theta), (B, N).
        radius: Pairs with dx^2 + dy^2 < radius^2 are near, m.
        d_bar: CLF target distance, m.
        d_min: Pole distance, m.
        v_t: Mode-1 speed, m/s.

    Returns:
        float64 (B N, 10).

    """
    n = px.shape[-1]
    cell, grid = near_grid(px, py, radius)
    out = np.empty((px.size, 10))
    _near_sums(flat(px), flat(py), flat(ex), flat(ey), n, radius * radius, cell, *grid,
               d_bar, d_min, v_t, out)
    return out


def exact_rows(px: np.ndarray, py: np.ndarray, ex: np.ndarray, ey: np.ndarray,
               rows: np.ndarray, d_bar: float, d_min: float, v_t: float) -> np.ndarray:
    """Compute the NumPy law's row sums of the given flat rows, bit for bit.

    Args:
        px: x of the robots, (B, N), m.
        py: y of the robots, (B, N), m.
        ex: cos(theta), (B, N).
        ey: sin(theta), (B, N).
        rows: Flat row indices b N + i, int.
        d_bar: CLF target distance, m.
        d_min: Pole distance, m.
        v_t: Mode-1 speed, m/s.

    Returns:
        float64 (B N, 5): columns gx, gy, size, vrow, pole, filled on the given rows.

    """
    out = np.zeros((px.size, 5))
    with _threads(len(rows) * px.shape[-1]):
        _exact_rows(flat(px), flat(py), flat(ex), flat(ey), px.shape[-1],
                    np.ascontiguousarray(rows, dtype=np.int64), d_bar, d_min, v_t, out)
    return out


def row_sums(px: np.ndarray, py: np.ndarray, ex: np.ndarray, ey: np.ndarray,
             h: np.ndarray | float, h_tol: np.ndarray | float, d_bar: float,
             d_min: float, v_t: float) -> RowSums:
    """Row sums of the collision-avoidance law whose switching bits are NumPy's.

    Args:
        px: x of the robots, (B, N), m.
        py: y of the robots, (B, N), m.
        ex: cos(theta), (B, N).
        ey: sin(theta), (B, N).
        h: Tracking terms added to g, (B, N) or 0.
        h_tol: Their rounding bounds, (B, N) or 0.
        d_bar: CLF target distance, m.
        d_min: Pole distance, m.
        v_t: Mode-1 speed, m/s.

    Returns:
        RowSums of (B N,) arrays; see the module docstring for what is exact.

    """
    n = px.shape[-1]
    radius = NEAR_FACTOR * d_bar
    near = near_sums(px, py, ex, ey, radius, d_bar, d_min, v_t)
    far = np.empty((px.size, 5))
    with _threads(px.size * n):
        _far_sums(flat(px), flat(py), n, radius * radius, d_bar, far)
    gx = far[:, 0] + near[:, 0]
    gy = far[:, 1] + near[:, 1]
    size = far[:, 2] + near[:, 2]
    vrow = far[:, 3] + near[:, 3]
    pole = near[:, 4].copy()
    # The switching bit of a row is certain when g is far enough from the threshold.
    fex, fey = flat(ex), flat(ey)
    h = np.broadcast_to(np.asarray(h, dtype=np.float64), px.shape).reshape(-1)
    h_tol = np.broadcast_to(np.asarray(h_tol, dtype=np.float64), px.shape).reshape(-1)
    tol = (n + 16) * _EPS * abs(v_t) * size
    g = v_t * (gx * fex + gy * fey) + pole + h
    with np.errstate(invalid='ignore'):
        margin = (CERTAIN_FACTOR * tol + 3.0 * _EPS * abs(v_t) * far[:, 4]
                  + 4.0 * _EPS * (np.abs(g) + np.abs(h) + h_tol))
        certain = np.abs(g + tol + h_tol) > margin
    rows = np.flatnonzero(~certain)
    if rows.size:
        exact = exact_rows(px, py, ex, ey, rows, d_bar, d_min, v_t)
        gx[rows], gy[rows], size[rows], vrow[rows], pole[rows] = exact[rows].T
    return RowSums(gx, gy, size, vrow, pole)
