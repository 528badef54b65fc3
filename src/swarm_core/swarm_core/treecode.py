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

"""O(N log N) collision-avoidance law: a multipole tree for the pairs beyond d_bar.

For d >= d_bar the pair term of g is phi'(d)/d (p_i - p_k) = (p_i - p_k) - d_bar u_ik,
u_ik the unit vector from p_k to p_i, and phi(d) = (d - d_bar)^2 / 2. Summed over every
k, the first part is N (p_i - p_bar), O(N) through the centroid, and the rest needs

    U_i = sum_k u_ik = grad Phi(p_i),   Phi(x) = sum_k |x - p_k|

(and Phi itself for V). `far_field` evaluates U and Phi for all i by a fast multipole
method on a quadtree: in complex notation z = x + i y, |z| = z^(1/2) zbar^(1/2), so

    d^m/dz^m d^n/dzbar^n |z| = a_m a_n |z| z^-m zbar^-n,   a_m = (1/2)(1/2 - 1)...(1/2 - m + 1),

which gives multipole moments M_mn = sum_k w_k^m conj(w_k)^n of a cell (w_k = p_k - its
centre = centroid, m + n <= order; parents shift their children's), their translation
into local expansions about a target cell (M2L, in O(order^3), in the frame where the
cells' offset is real), shifted down to the leaves and evaluated at each robot. Cells
interact through expansions when (r_a + r_b) < theta |c_a - c_b| (dual-tree traversal, r
the radius of a cell about its centre), and otherwise pair by pair. Pairs closer than
d_bar (NEAR_FACTOR d_bar) are summed exactly by `swarm_core.kernels.near_sums` (both
branches, coincident robots, the pole), and their far-branch terms are taken out of the
tree's sums. The traversal runs as tasks (the subtrees at TASK_LEVEL, which write
disjoint data) on Python threads from `kernels.PARALLEL_MIN_PAIRS` pairs on (compiled
code releases the GIL): no result depends on the number of threads.

The result approximates the exact law: the error is of order theta^(order + 1) of the
far-field part of each g_i; scripts/bench_kernels.py measures it (the share of switching
bits that differ from the exact kernel, and max |g - g_exact| / max |g|). Ties use a
bound of the rounding of these sums (not of the approximation): coincident robots still
tie (mode 0), but a g the exact law cancels only by symmetry may not cancel here.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
import functools
import math

import numpy as np
from swarm_core import kernels
from swarm_core.compiled import jit, OPTIONS
from swarm_core.kernels import RowSums

__all__ = ['DEPTH', 'LEAF', 'ORDER', 'THETA', 'far_field', 'tree_row_sums']

#: Opening angle: cells a and b interact through expansions when r_a + r_b < THETA d_ab.
THETA = 0.6

#: Order of the multipole and local expansions (m + n <= ORDER).
ORDER = 6

#: Largest number of robots in a leaf cell.
LEAF = 32

#: Depth of the Morton grid (2^DEPTH cells a side); deeper cells are not split.
DEPTH = 16

#: sqrt(2), with room for the tree's error: size_i <= SIZE_BOUND Phi_i + near terms.
SIZE_BOUND = math.sqrt(2.0) * (1.0 + 1e-3)

#: Level of the cells whose subtrees are the parallel tasks of the traversal.
TASK_LEVEL = 3

_EPS = float(np.finfo(np.float64).eps)


@functools.lru_cache(maxsize=None)
def _pool(threads: int) -> ThreadPoolExecutor:
    """Return the (lazily created, process-wide) pool of `threads` worker threads."""
    return ThreadPoolExecutor(max_workers=threads, thread_name_prefix='swarm_treecode')


def _coefficients(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Return a_m (m = 0..2 order + 1) and 1/m! (m = 0..order + 1)."""
    a = np.ones(2 * order + 2)
    for m in range(1, a.size):
        a[m] = a[m - 1] * (0.5 - (m - 1))
    inv_fact = np.array([1.0 / math.factorial(m) for m in range(order + 2)])
    return a, inv_fact


@jit(**OPTIONS)
def _spread(v: int) -> int:  # pragma: no cover - compiled
    """Spread the 16 low bits of v to the even bits (Morton interleave)."""
    v = v & 0xFFFF
    v = (v | (v << 8)) & 0x00FF00FF
    v = (v | (v << 4)) & 0x0F0F0F0F
    v = (v | (v << 2)) & 0x33333333
    v = (v | (v << 1)) & 0x55555555
    return v


@jit(**OPTIONS)
def _morton(px: np.ndarray, py: np.ndarray,
            depth: int) -> np.ndarray:  # pragma: no cover - compiled
    """Morton codes of the points on a 2^depth grid over their bounding square."""
    n = px.size
    x0 = px.min()
    y0 = py.min()
    side = max(px.max() - x0, py.max() - y0)
    cells = 1 << depth
    scale = cells / side if side > 0.0 else 0.0
    code = np.empty(n, np.int64)
    for i in range(n):
        qx = min(int((px[i] - x0) * scale), cells - 1)
        qy = min(int((py[i] - y0) * scale), cells - 1)
        code[i] = _spread(qx) | (_spread(qy) << 1)
    return code


@jit(**OPTIONS)
def _build(code: np.ndarray, leaf: int,
           depth: int) -> tuple[np.ndarray, ...]:  # pragma: no cover - compiled
    """Quadtree over sorted Morton codes, breadth first: node ranges, levels, children."""
    n = code.size
    cap = 1 + 4 * (depth * n // (leaf + 1) + 1)
    start = np.empty(cap, np.int64)
    stop = np.empty(cap, np.int64)
    level = np.empty(cap, np.int64)
    first = np.full(cap, -1, np.int64)
    count = np.zeros(cap, np.int64)
    start[0] = 0
    stop[0] = n
    level[0] = 0
    nodes = 1
    head = 0
    while head < nodes:
        a = start[head]
        b = stop[head]
        if b - a > leaf and level[head] < depth:
            shift = 2 * (depth - 1 - level[head])
            first[head] = nodes
            j = a
            for q in range(4):
                k = j
                while k < b and ((code[k] >> shift) & 3) == q:
                    k += 1
                if k > j:
                    start[nodes] = j
                    stop[nodes] = k
                    level[nodes] = level[head] + 1
                    nodes += 1
                j = k
            count[head] = nodes - first[head]
        head += 1
    return (start[:nodes].copy(), stop[:nodes].copy(), level[:nodes].copy(),
            first[:nodes].copy(), count[:nodes].copy())


@jit(**OPTIONS)
def _moments(xs: np.ndarray, ys: np.ndarray, start: np.ndarray, stop: np.ndarray,
             first: np.ndarray, count: np.ndarray, levels: np.ndarray, order: int,
             inv_fact: np.ndarray) -> tuple[np.ndarray, ...]:  # pragma: no cover
    """Centres, radii and moments of every node, scaled for `_m2l`.

    Moments are kept as S_mn = M_mn / (m! n!): a leaf sums (w^m / m!) (conj(w)^n / n!)
    over its robots, a parent shifts its children's (S_mn of the parent is the sum over
    j <= m, l <= n of delta^(m-j) / (m-j)! conj(delta)^(n-l) / (n-l)! S_jl of the child),
    level by level from the bottom. Returned as real and imaginary parts of (-1)^(m+n) S.
    """
    nodes = start.size
    cx = np.empty(nodes)
    cy = np.empty(nodes)
    radius = np.empty(nodes)
    mom = np.zeros((nodes, order + 1, order + 1), np.complex128)
    for u in range(nodes):
        a = start[u]
        b = stop[u]
        sx = 0.0
        sy = 0.0
        for j in range(a, b):
            sx += xs[j]
            sy += ys[j]
        mx = sx / (b - a)
        my = sy / (b - a)
        cx[u] = mx
        cy[u] = my
        r2 = 0.0
        for j in range(a, b):
            r2 = max(r2, (xs[j] - mx) ** 2 + (ys[j] - my) ** 2)
        radius[u] = math.sqrt(r2)
        if count[u] == 0:
            pw = np.empty(order + 1, np.complex128)
            pb = np.empty(order + 1, np.complex128)
            for j in range(a, b):
                w = complex(xs[j] - mx, ys[j] - my)
                _scaled_powers(w, order, inv_fact, pw, pb)
                for m in range(order + 1):
                    for k in range(order + 1 - m):
                        mom[u, m, k] += pw[m] * pb[k]
    for lev in range(levels.size - 2, -1, -1):
        for u in range(levels[lev], levels[lev + 1]):
            pw = np.empty(order + 1, np.complex128)
            pb = np.empty(order + 1, np.complex128)
            shift = np.empty((order + 1, order + 1), np.complex128)
            for c in range(first[u], first[u] + count[u]):
                _scaled_powers(complex(cx[c] - cx[u], cy[c] - cy[u]), order, inv_fact, pw, pb)
                for i in range(order + 1):
                    for j in range(order + 1 - i):
                        shift[i, j] = pw[i] * pb[j]
                for m in range(order + 1):
                    for k in range(order + 1 - m):
                        s = complex(0.0, 0.0)
                        for j in range(m + 1):
                            for el in range(k + 1):
                                s += shift[m - j, k - el] * mom[c, j, el]
                        mom[u, m, k] += s
    re = np.zeros((nodes, order + 1, order + 1))
    im = np.zeros((nodes, order + 1, order + 1))
    for u in range(nodes):
        for m in range(order + 1):
            for k in range(order + 1 - m):
                sign = 1.0 if (m + k) % 2 == 0 else -1.0
                re[u, m, k] = sign * mom[u, m, k].real
                im[u, m, k] = sign * mom[u, m, k].imag
    return cx, cy, radius, re, im


@jit(**OPTIONS)
def _scaled_powers(w: complex, order: int, inv_fact: np.ndarray, pw: np.ndarray,
                   pb: np.ndarray) -> None:  # pragma: no cover - compiled
    """Fill pw[k] = w^k / k! and pb[k] = conj(w)^k / k! for k = 0..order."""
    pw[0] = 1.0
    pb[0] = 1.0
    for k in range(1, order + 1):
        pw[k] = pw[k - 1] * w * (inv_fact[k] / inv_fact[k - 1])
        pb[k] = pw[k].conjugate()


@jit(fastmath={'contract', 'reassoc'}, **OPTIONS)
def _m2l(loc_re: np.ndarray, loc_im: np.ndarray, m_re: np.ndarray, m_im: np.ndarray, zx: float,
         zy: float, order: int, a_coef: np.ndarray, work: np.ndarray) -> None:  # pragma: no cover
    """Add the local expansion, about the target centre, of a source cell's moments.

    local[p, q] += |Z| sum_{m, n} mom[m, n] a_{m+p} a_{n+q} Z^-(m+p) conj(Z)^-(n+q), with
    Z = target centre - source centre (the 1/(p! q!) is applied at evaluation). Done in
    the frame where Z is real: with u = conj(Z) / |Z|, the moments turn by u^(m - n), the
    translation is H R H with the real Hankel matrix H_ij = a_(i+j) |Z|^-(i+j), and the
    result turns back by u^(p - q).
    """
    size = order + 1
    r = math.sqrt(zx * zx + zy * zy)
    inv_r = 1.0 / r
    hankel = work[0]
    rot_re = work[1]
    rot_im = work[2]
    t_re = work[3]
    t_im = work[4]
    s_re = work[5]
    s_im = work[6]
    u_re = work[7, 0]
    u_im = work[7, 1]
    alpha = work[8].reshape(-1)
    scale = 1.0
    for k in range(2 * order + 1):
        alpha[k] = a_coef[k] * scale
        scale *= inv_r
    for i in range(size):
        for j in range(size):
            hankel[i, j] = alpha[i + j]
    c = zx * inv_r
    sn = -zy * inv_r
    u_re[0] = 1.0
    u_im[0] = 0.0
    for k in range(1, size):
        u_re[k] = u_re[k - 1] * c - u_im[k - 1] * sn
        u_im[k] = u_re[k - 1] * sn + u_im[k - 1] * c
    for m in range(size):
        for k in range(size - m):
            j = m - k
            pr = u_re[abs(j)]
            pi = u_im[abs(j)] if j >= 0 else -u_im[abs(j)]
            rot_re[m, k] = m_re[m, k] * pr - m_im[m, k] * pi
            rot_im[m, k] = m_re[m, k] * pi + m_im[m, k] * pr
    # t[q, m] = sum_k rot[m, k] H[k, q] (H is symmetric: row q of H), then
    # s[p, q] = sum_m H[p, m] t[q, m]: dot products of contiguous rows.
    for m in range(size):
        for q in range(size):
            sr = 0.0
            si = 0.0
            for k in range(size - m):
                sr += rot_re[m, k] * hankel[q, k]
                si += rot_im[m, k] * hankel[q, k]
            t_re[q, m] = sr
            t_im[q, m] = si
    for p in range(size):
        for q in range(size - p):
            sr = 0.0
            si = 0.0
            for m in range(size):
                sr += hankel[p, m] * t_re[q, m]
                si += hankel[p, m] * t_im[q, m]
            s_re[p, q] = sr
            s_im[p, q] = si
    for p in range(size):
        for q in range(size - p):
            j = p - q
            pr = u_re[abs(j)]
            pi = u_im[abs(j)] if j >= 0 else -u_im[abs(j)]
            loc_re[p, q] += r * (s_re[p, q] * pr - s_im[p, q] * pi)
            loc_im[p, q] += r * (s_re[p, q] * pi + s_im[p, q] * pr)


@jit(fastmath={'reassoc'}, **OPTIONS)
def _p2p(xs: np.ndarray, ys: np.ndarray, a0: int, a1: int, b0: int, b1: int, ux: np.ndarray,
         uy: np.ndarray, phi: np.ndarray) -> None:  # pragma: no cover - compiled
    """Add the exact sums of unit vectors and distances of sources b0:b1 to targets a0:a1."""
    for i in range(a0, a1):
        xi = xs[i]
        yi = ys[i]
        sx = 0.0
        sy = 0.0
        sd = 0.0
        for k in range(b0, b1):
            dx = xi - xs[k]
            dy = yi - ys[k]
            d2 = dx * dx + dy * dy
            d = math.sqrt(d2)
            inv = 1.0 / d if d2 > 0.0 else 0.0
            sx += dx * inv
            sy += dy * inv
            sd += d
        ux[i] += sx
        uy[i] += sy
        phi[i] += sd


@jit(**OPTIONS)
def _traverse_task(task: int, xs: np.ndarray, ys: np.ndarray, start: np.ndarray, stop: np.ndarray,
                   first: np.ndarray, count: np.ndarray, cx: np.ndarray, cy: np.ndarray,
                   radius: np.ndarray, m_re: np.ndarray, m_im: np.ndarray, theta: float,
                   order: int, a_coef: np.ndarray, ux: np.ndarray, uy: np.ndarray, phi: np.ndarray,
                   loc_re: np.ndarray, loc_im: np.ndarray) -> None:  # pragma: no cover
    """Dual-tree traversal of one task: the subtree of `task` against the whole tree.

    Cells are split (the larger one) until a pair meets the opening criterion (M2L into
    the target's local expansion) or both are leaves (exact pair sums). Only nodes and
    robots of the task's subtree are written.
    """
    work = np.empty((9, order + 1, order + 1))
    # Each pop pushes at most 16 pairs and a path splits at most 2 (DEPTH + 1) times.
    stack = np.empty((16 * (2 * DEPTH + 3), 2), np.int64)
    stack[0, 0] = task
    stack[0, 1] = 0
    top = 1
    while top > 0:
        top -= 1
        a = stack[top, 0]
        b = stack[top, 1]
        if a == b:
            if count[a] == 0:
                _p2p(xs, ys, start[a], stop[a], start[a], stop[a], ux, uy, phi)
            else:
                for i in range(first[a], first[a] + count[a]):
                    for j in range(first[a], first[a] + count[a]):
                        stack[top, 0] = i
                        stack[top, 1] = j
                        top += 1
            continue
        zx = cx[a] - cx[b]
        zy = cy[a] - cy[b]
        if radius[a] + radius[b] < theta * math.sqrt(zx * zx + zy * zy):
            _m2l(loc_re[a], loc_im[a], m_re[b], m_im[b], zx, zy, order, a_coef, work)
        elif count[a] == 0 and count[b] == 0:
            _p2p(xs, ys, start[a], stop[a], start[b], stop[b], ux, uy, phi)
        elif count[b] == 0 or (count[a] > 0 and radius[a] >= radius[b]):
            for i in range(first[a], first[a] + count[a]):
                stack[top, 0] = i
                stack[top, 1] = b
                top += 1
        else:
            for j in range(first[b], first[b] + count[b]):
                stack[top, 0] = a
                stack[top, 1] = j
                top += 1


@jit(**OPTIONS)
def _traverse(tasks: np.ndarray, xs: np.ndarray, ys: np.ndarray, start: np.ndarray,
              stop: np.ndarray, first: np.ndarray, count: np.ndarray, cx: np.ndarray,
              cy: np.ndarray, radius: np.ndarray, m_re: np.ndarray, m_im: np.ndarray, theta: float,
              order: int, a_coef: np.ndarray, ux: np.ndarray, uy: np.ndarray, phi: np.ndarray,
              loc_re: np.ndarray, loc_im: np.ndarray) -> None:  # pragma: no cover - compiled
    """Run `_traverse_task` for each of the given tasks (the GIL is released meanwhile)."""
    for t in range(tasks.size):
        _traverse_task(tasks[t], xs, ys, start, stop, first, count, cx, cy, radius, m_re,
                       m_im, theta, order, a_coef, ux, uy, phi, loc_re, loc_im)


@jit(**OPTIONS)
def _downward(xs: np.ndarray, ys: np.ndarray, start: np.ndarray, stop: np.ndarray,
              first: np.ndarray, count: np.ndarray, levels: np.ndarray, cx: np.ndarray,
              cy: np.ndarray, loc_re: np.ndarray, loc_im: np.ndarray, order: int,
              inv_fact: np.ndarray, ux: np.ndarray, uy: np.ndarray,
              phi: np.ndarray) -> None:  # pragma: no cover - compiled
    """Shift every local expansion down to the leaves (L2L), evaluate it at their robots.

    With the stored local L_pq (the expansion is sum L_pq xi^p conj(xi)^q / (p! q!)), a
    child at delta from its parent receives L'_jl = sum_{p >= j, q >= l} L_pq
    delta^(p-j) / (p-j)! conj(delta)^(q-l) / (q-l)!.
    """
    nodes = start.size
    loc = np.empty((nodes, order + 1, order + 1), np.complex128)
    for u in range(nodes):
        for p in range(order + 1):
            for q in range(order + 1):
                loc[u, p, q] = complex(loc_re[u, p, q], loc_im[u, p, q])
    for lev in range(levels.size - 1):
        for u in range(levels[lev], levels[lev + 1]):
            pw = np.empty(order + 1, np.complex128)
            pb = np.empty(order + 1, np.complex128)
            shift = np.empty((order + 1, order + 1), np.complex128)
            for c in range(first[u], first[u] + count[u]):
                _scaled_powers(complex(cx[c] - cx[u], cy[c] - cy[u]), order, inv_fact, pw, pb)
                for i in range(order + 1):
                    for j in range(order + 1 - i):
                        shift[i, j] = pw[i] * pb[j]
                for j in range(order + 1):
                    for el in range(order + 1 - j):
                        s = complex(0.0, 0.0)
                        for p in range(j, order + 1):
                            for q in range(el, order + 1 - p):
                                s += loc[u, p, q] * shift[p - j, q - el]
                        loc[c, j, el] += s
    for u in range(nodes):
        if count[u] != 0:
            continue
        pw = np.empty(order + 1, np.complex128)
        pb = np.empty(order + 1, np.complex128)
        for i in range(start[u], stop[u]):
            _scaled_powers(complex(xs[i] - cx[u], ys[i] - cy[u]), order, inv_fact, pw, pb)
            value = complex(0.0, 0.0)
            grad = complex(0.0, 0.0)
            for p in range(order + 1):
                for q in range(order + 1 - p):
                    value += loc[u, p, q] * pw[p] * pb[q]
                    if q > 0:
                        grad += loc[u, p, q] * pw[p] * pb[q - 1]
            phi[i] += value.real
            ux[i] += 2.0 * grad.real
            uy[i] += 2.0 * grad.imag


def far_field(px: np.ndarray, py: np.ndarray, *, theta: float = THETA, order: int = ORDER,
              leaf: int = LEAF) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sum the unit vectors and the distances to all other robots, by the tree.

    Args:
        px: x of the robots of one run, (N,), m.
        py: y of the robots, (N,), m.
        theta: Opening angle (smaller: more accurate, slower).
        order: Order of the expansions.
        leaf: Largest number of robots in a leaf cell.

    Returns:
        (ux, uy, phi), each (N,): sum over k with d_ik > 0 of (p_i - p_k) / d_ik, and
        sum over k of d_ik (m).

    """
    px = np.ascontiguousarray(px, dtype=np.float64)
    py = np.ascontiguousarray(py, dtype=np.float64)
    n = px.size
    code = _morton(px, py, DEPTH)
    order_idx = np.argsort(code, kind='stable')
    xs, ys = px[order_idx], py[order_idx]
    start, stop, level, first, count = _build(code[order_idx], leaf, DEPTH)
    a_coef, inv_fact = _coefficients(order)
    levels = np.searchsorted(level, np.arange(level.max() + 2))
    cx, cy, radius, m_re, m_im = _moments(xs, ys, start, stop, first, count, levels,
                                          order, inv_fact)
    tasks = np.flatnonzero((level == TASK_LEVEL) | ((count == 0) & (level < TASK_LEVEL)))
    ux = np.zeros(n)
    uy = np.zeros(n)
    phi = np.zeros(n)
    loc_re = np.zeros((start.size, order + 1, order + 1))
    loc_im = np.zeros((start.size, order + 1, order + 1))
    args = (xs, ys, start, stop, first, count, cx, cy, radius, m_re, m_im, float(theta),
            order, a_coef, ux, uy, phi, loc_re, loc_im)
    threads = kernels.threads_for(n * n)
    if threads == 1:
        _traverse(tasks, *args)
    else:
        # Tasks write disjoint nodes and robots: run them on Python threads (the
        # compiled function releases the GIL), in chunks taken as threads free up.
        chunks = [tasks[k::4 * threads] for k in range(4 * threads)]
        list(_pool(threads).map(lambda chunk: _traverse(chunk, *args), chunks))
    _downward(xs, ys, start, stop, first, count, levels, cx, cy, loc_re, loc_im, order,
              inv_fact, ux, uy, phi)
    out_x = np.empty(n)
    out_y = np.empty(n)
    out_phi = np.empty(n)
    out_x[order_idx] = ux
    out_y[order_idx] = uy
    out_phi[order_idx] = phi
    return out_x, out_y, out_phi


def tree_row_sums(px: np.ndarray, py: np.ndarray, ex: np.ndarray, ey: np.ndarray,
                  d_bar: float, d_min: float, v_t: float) -> tuple[RowSums, np.ndarray]:
    """Row sums of the collision-avoidance law by the tree (see the module docstring).

    Args:
        px: x of the robots, (B, N), m.
        py: y of the robots, (B, N), m.
        ex: cos(theta), (B, N).
        ey: sin(theta), (B, N).
        d_bar: CLF target distance, m.
        d_min: Pole distance, m.
        v_t: Mode-1 speed, m/s.

    Returns:
        (RowSums of (B N,) arrays, extra tie tolerance (B N,)): size is a bound of the
        exact law's, and the extra tolerance bounds the rounding of N (p_i - p_bar).

    """
    nb, n = px.shape
    near = kernels.near_sums(px, py, ex, ey, kernels.NEAR_FACTOR * d_bar, d_bar, d_min, v_t)
    gx = np.empty((nb, n))
    gy = np.empty((nb, n))
    size = np.empty((nb, n))
    vrow = np.empty((nb, n))
    extra = np.empty((nb, n))
    for b in range(nb):
        x, y = px[b], py[b]
        nr = near[b * n:(b + 1) * n]
        ux, uy, phi = far_field(x, y)
        dx = x - x.mean()
        dy = y - y.mean()
        # All pairs by the far branch, less the far branch of the near pairs, plus their
        # exact terms: sum_k (p_i - p_k) = N (p_i - p_bar), sum_k d_ik^2 = N |p_i -
        # p_bar|^2 + sum_k |p_k - p_bar|^2.
        gx[b] = n * dx - d_bar * ux - nr[:, 5] + nr[:, 0]
        gy[b] = n * dy - d_bar * uy - nr[:, 6] + nr[:, 1]
        square = n * (dx * dx + dy * dy) + (dx * dx + dy * dy).sum()
        far_v = 0.5 * square - d_bar * phi + 0.5 * d_bar * d_bar * (n - 1)
        vrow[b] = far_v - nr[:, 7] + nr[:, 3]
        # |phi'(d) / d| <= 1 beyond d_bar and |dx| + |dy| <= sqrt(2) d: sqrt(2) Phi_i bounds
        # the far part of size (with room for the tree's relative error of Phi).
        size[b] = SIZE_BOUND * phi + nr[:, 2]
        magnitude = np.abs(x) + np.abs(y) + n * (np.abs(x).max() + np.abs(y).max())
        extra[b] = 8.0 * _EPS * abs(v_t) * n * magnitude
    sums = RowSums(gx.reshape(-1), gy.reshape(-1), size.reshape(-1), vrow.reshape(-1),
                   near[:, 4].copy())
    return sums, extra.reshape(-1)
