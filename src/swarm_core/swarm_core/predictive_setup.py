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

"""Compiled (numba) set-up of the predictive search: pair terms with error bounds.

`swarm_core.predictive_kernels` runs the search of `swarm_core.predictive` on values that
carry a rigorous bound of their distance to the NumPy search's bits. This module holds
those values' arithmetic and the search's start:

- pair terms from sqrt(dx^2 + dy^2), within 3 eps d of np.hypot; a term's error is
  bounded from its branch's derivative (far branch: 8 eps |e| (d + |e|); barrier branch:
  8 eps d |w| (d_bar - d_min) / gap^2 + 16 eps phi). Pairs within a relative FAR_BAND of
  d_bar, or within POLE_BAND of d_min or closer (the pole and its measure), are
  evaluated with np.hypot's bits and NumPy's formula, and carry no error (`_term`);
- sums in another order than NumPy's pairwise order: (N + 50) eps of the sum of the
  terms' magnitudes (the mag that the search keeps anyway) for both orders together;
- three-valued comparisons of bounded values: true, false or unsure (`_lt`, `_and`,
  `_maybe`, `_pole_status`);
- the candidate pairs (`_neighbours`, by `shield_kernels.grid_pairs`' cell grid) and the
  set-up (`_setup`), which visits each unordered pair once for its four positions (each
  robot still or moved), giving the gains of both starts, the sign string and all mode 0;
- clf_ca's row sums for the sign string (`_law_sums`: `kernels.row_sums`' terms, each
  unordered pair visited once for both rows, the near pairs among the candidate pairs).

The search's modules import these private functions from here; numba is optional, and
the compiled functions are cached on disk (`swarm_core.compiled`).
"""

from __future__ import annotations

import math

import numpy as np
from swarm_core.compiled import jit, OPTIONS
from swarm_core.kernels import _pair, NEAR_FACTOR
from swarm_core.shield_kernels import _grid_pairs

__all__ = ['FAR_BAND', 'POLE_BAND']

_EPS = float(np.finfo(np.float64).eps)

#: Pair distances within this relative distance of d_bar are evaluated with np.hypot.
FAR_BAND = 1e-9

#: Pair distances below d_min (1 + POLE_BAND) are evaluated with np.hypot.
POLE_BAND = 1e-6


@jit(**OPTIONS)
def _far_per_phi(d_bar: float) -> float:  # pragma: no cover - compiled
    """Error of a far term per unit of phi: |phi~ - phi| <= this phi + `_far_per_term`.

    With d~ within 2 eps d of np.hypot's d, |phi~ - phi| <= 3.1 eps d |e| + 5.1 eps phi,
    and d |e| = e d_bar + 2 phi <= d_bar (1/2 + phi) + 2 phi (e <= 1/2 + e^2 / 2).
    """
    return 8.0 * (4.0 + d_bar) * _EPS


@jit(**OPTIONS)
def _far_per_term(d_bar: float) -> float:  # pragma: no cover - compiled
    """Error of a far term that does not scale with phi (see `_far_per_phi`)."""
    return 8.0 * d_bar * _EPS


@jit(**OPTIONS)
def _term(dx: float, dy: float, d_bar: float, d_min: float, far2: float, near2: float,
          pole2: float) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """Pole measure, finite part and error bound of the pair term at offset (dx, dy)."""
    d2 = dx * dx + dy * dy
    if d2 >= far2:
        d = math.sqrt(d2)
        e = d - d_bar
        return 0.0, 0.5 * (e * e), 8.0 * _EPS * abs(e) * (d + abs(e))
    if pole2 <= d2 <= near2:
        d = math.sqrt(d2)
        gap = d - d_min
        e = d - d_bar
        ew = e / gap
        f = 0.5 * (ew * ew)
        err = 8.0 * _EPS * d * abs(ew) * (d_bar - d_min) / (gap * gap) + 16.0 * _EPS * f
        return 0.0, f, err
    # NumPy's bits (`predictive.predicted_terms` of np.hypot).
    d = math.hypot(dx, dy)
    gap = d - d_min
    e = d - d_bar
    if gap <= 0.0:
        return 1.0 - gap / d_min, 0.0, 0.0
    if d >= d_bar:
        return 0.0, 0.5 * (e * e), 0.0
    ew = e / gap
    return 0.0, 0.5 * (ew * ew), 0.0


@jit(**OPTIONS)
def _near(dx: float, dy: float, d_bar: float, d_min: float, far2: float, near2: float,
          pole2: float) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """`_term` of a pair closer than far2 (squared), else zeros (the far loops have it)."""
    if dx * dx + dy * dy >= far2:
        return 0.0, 0.0, 0.0
    return _term(dx, dy, d_bar, d_min, far2, near2, pole2)


@jit(**OPTIONS)
def _rows(n: int) -> np.ndarray:  # pragma: no cover - compiled
    """Return an (8, S) buffer, S >= n, whose rows are not a multiple of 4 KiB apart.

    The vectorised loops read four rows and update four others; rows whose addresses
    agree modulo 4096 bytes make the processor's loads wait for unrelated stores (4K
    aliasing: measured 5 times slower). S = 316 (mod 512) puts every pair of rows at
    least 352 bytes from a multiple of 4096.
    """
    width = n + (316 - n % 512) % 512
    return np.zeros((8, width))


@jit(**OPTIONS)
def _lt(x: float, ex: float, y: float, ey: float) -> int:  # pragma: no cover - compiled
    """Three-valued x < y for values within ex, ey of the exact ones: 1, 0 or -1 (unsure)."""
    if ex == 0.0 and ey == 0.0:
        return 1 if x < y else 0
    slack = (ex + ey) * (1.0 + 1e-6) + 4.0 * _EPS * (abs(x) + abs(y))
    if y - x > slack:
        return 1
    if x - y > slack:
        return 0
    return -1


@jit(**OPTIONS)
def _maybe(gain: float, mag: float, err: float,
           scale: float) -> bool:  # pragma: no cover - compiled
    """Whether gain < -scale mag is not certainly false (`_lt` with these bounds)."""
    y = -scale * mag
    slack = (err + scale * err) * (1.0 + 1e-6) + 4.0 * _EPS * (abs(gain) + abs(y))
    return gain - y <= slack


@jit(**OPTIONS)
def _and(a: int, b: int) -> int:  # pragma: no cover - compiled
    """Three-valued and."""
    if a == 0 or b == 0:
        return 0
    if a == 1 and b == 1:
        return 1
    return -1


@jit(**OPTIONS)
def _pole_status(g_c: float, m_c: float, e_c: float,
                 scale: float) -> tuple[int, int]:  # pragma: no cover - compiled
    """Three-valued (gain_c < -tol_c, |gain_c| <= tol_c) of a robot, tol_c = scale mag_c."""
    tol_c = scale * m_c
    e_tol_c = scale * e_c
    lower_c = _lt(g_c, e_c, -tol_c, e_tol_c)
    small_c = 1 - _lt(tol_c, e_tol_c, abs(g_c), e_c)
    if small_c == 2:
        small_c = -1
    return lower_c, small_c


@jit(**OPTIONS)
def _neighbours(sx: np.ndarray, sy: np.ndarray, mx: np.ndarray, my: np.ndarray,
                reach_factor: float,
                d_near: float) -> tuple[np.ndarray, ...]:  # pragma: no cover - compiled
    """Pairs (i < k) whose positions, still or moved, may come within d_near; CSR lists.

    Returns (pi, pk, start, other): the pairs, and for each robot the robots it pairs
    with, other[start[i]:start[i + 1]].
    """
    n = sx.size
    reach = 0.0
    for i in range(n):
        reach = max(reach, math.sqrt((mx[i] - sx[i]) ** 2 + (my[i] - sy[i]) ** 2))
    pi, pk = _grid_pairs(sx, sy, (d_near + 2.0 * reach) * reach_factor + 1e-9)
    count = pi.size
    start = np.zeros(n + 1, np.int64)
    for p in range(count):
        start[pi[p] + 1] += 1
        start[pk[p] + 1] += 1
    for i in range(n):
        start[i + 1] += start[i]
    fill = start[:n].copy()
    other = np.empty(2 * count, np.int64)
    for p in range(count):
        other[fill[pi[p]]] = pk[p]
        fill[pi[p]] += 1
        other[fill[pk[p]]] = pi[p]
        fill[pk[p]] += 1
    return pi, pk, start, other


@jit(fastmath={'reassoc'}, **OPTIONS)
def _far_law(pos: np.ndarray, n: int, r2: float, d_bar: float,
             acc: np.ndarray) -> None:  # pragma: no cover - compiled
    """Far terms (d^2 >= r2) of clf_ca's row sums, each unordered pair visited once.

    pos is (2, n): x, y; acc (5, n) gets gx, gy, size, vrow and band as
    `kernels._far_sums` has them: every term with that function's bits (row k's terms
    are row i's negated, or equal), summed in another order.
    """
    for i in range(n):
        xi = pos[0, i]
        yi = pos[1, i]
        gx = 0.0
        gy = 0.0
        size = 0.0
        vrow = 0.0
        band = 0.0
        for t in range(n - i - 1):
            k = np.uint64(i + 1 + t)
            dx = xi - pos[0, k]
            dy = yi - pos[1, k]
            d2 = dx * dx + dy * dy
            far = d2 >= r2
            d = math.sqrt(d2)
            e = d - d_bar
            coef = e / d if far else 0.0
            manhattan = abs(dx) + abs(dy)
            tx = coef * dx
            ty = coef * dy
            ts = coef * manhattan
            tv = 0.5 * e * e if far else 0.0
            tb = (1.0 - coef) * manhattan if far else 0.0
            gx += tx
            gy += ty
            size += ts
            vrow += tv
            band += tb
            acc[0, k] -= tx
            acc[1, k] -= ty
            acc[2, k] += ts
            acc[3, k] += tv
            acc[4, k] += tb
        acc[0, i] += gx
        acc[1, i] += gy
        acc[2, i] += size
        acc[3, i] += vrow
        acc[4, i] += band


@jit(**OPTIONS)
def _law_sums(sx: np.ndarray, sy: np.ndarray, ex: np.ndarray, ey: np.ndarray, pi: np.ndarray,
              pk: np.ndarray, n: int, d_bar: float, d_min: float, v_t: float,
              out: np.ndarray) -> None:  # pragma: no cover - compiled
    """clf_ca's row sums of one run (`kernels.row_sums` before its exact rows), O(N^2 / 2).

    out is (6, n): gx, gy, size, vrow, pole and the far terms' band. Far pairs come from
    `_far_law`; the near ones (d^2 < (NEAR_FACTOR d_bar)^2, all among the candidate
    pairs pi, pk) with the NumPy law's operations (`kernels._pair`), once per pair for
    both rows. Every term has the bits `kernels.row_sums` gives it; only the order of
    summation differs, which its certainty margin covers.
    """
    r2 = (NEAR_FACTOR * d_bar) ** 2
    c0 = d_bar - d_min
    rows = _rows(n)
    pos = rows[:2]
    acc = rows[2:7]
    for i in range(n):
        pos[0, i] = sx[i]
        pos[1, i] = sy[i]
    _far_law(pos, n, r2, d_bar, acc)
    out[:] = 0.0
    for i in range(n):
        out[0, i] = acc[0, i]
        out[1, i] = acc[1, i]
        out[2, i] = acc[2, i]
        out[3, i] = acc[3, i]
        out[5, i] = acc[4, i]
    for p in range(pi.size):
        i = pi[p]
        k = pk[p]
        dx = sx[i] - sx[k]
        dy = sy[i] - sy[k]
        if dx * dx + dy * dy >= r2:
            continue
        _, coef, phi, term = _pair(dx, dy, d_bar, d_min, c0, v_t, ex[i], ey[i])
        out[0, i] += coef * dx
        out[1, i] += coef * dy
        out[2, i] += abs(coef) * (abs(dx) + abs(dy))
        out[3, i] += phi
        out[4, i] += term
        dx = -dx
        dy = -dy
        _, coef, phi, term = _pair(dx, dy, d_bar, d_min, c0, v_t, ex[k], ey[k])
        out[0, k] += coef * dx
        out[1, k] += coef * dy
        out[2, k] += abs(coef) * (abs(dx) + abs(dy))
        out[3, k] += phi
        out[4, k] += term


@jit(fastmath={'reassoc'}, **OPTIONS)
def _far_setup(pos: np.ndarray, on: np.ndarray, n: int, d_bar: float, far2: float, acc: np.ndarray,
               total: np.ndarray) -> None:  # pragma: no cover - compiled
    """Far pair terms (d^2 >= far2) of both starts, and their part of the totals.

    pos is (4, n): x, y still, x, y moved; acc (4, n) gets gain and mag of the given
    string, then gain and mag of all mode 0. total[1] += sum fq - f0, total[4] += sum
    |fq - f0|, total[5] += sum fq + f0 (pairs with a mover), over the pairs i < k. The
    inner loops index with unsigned integers: no negative-index wraparound, so they
    vectorise.
    """
    tot_f = 0.0
    tot_m = 0.0
    tot_s = 0.0
    for i in range(n):
        xs = pos[0, i]
        ys = pos[1, i]
        xm = pos[2, i]
        ym = pos[3, i]
        si = on[i]
        g0 = 0.0
        g1 = 0.0
        m0 = 0.0
        m1 = 0.0
        row_f = 0.0
        row_m = 0.0
        row_s = 0.0
        for t in range(n - i - 1):
            k = np.uint64(i + 1 + t)
            # Terms of the four positions (i still or moved) x (k still or moved).
            dx = xs - pos[0, k]
            dy = ys - pos[1, k]
            d2 = dx * dx + dy * dy
            e = math.sqrt(d2) - d_bar
            f_ss = 0.5 * (e * e) if d2 >= far2 else 0.0
            dx = xs - pos[2, k]
            dy = ys - pos[3, k]
            d2 = dx * dx + dy * dy
            e = math.sqrt(d2) - d_bar
            f_sm = 0.5 * (e * e) if d2 >= far2 else 0.0
            dx = xm - pos[0, k]
            dy = ym - pos[1, k]
            d2 = dx * dx + dy * dy
            e = math.sqrt(d2) - d_bar
            f_ms = 0.5 * (e * e) if d2 >= far2 else 0.0
            dx = xm - pos[2, k]
            dy = ym - pos[3, k]
            d2 = dx * dx + dy * dy
            e = math.sqrt(d2) - d_bar
            f_mm = 0.5 * (e * e) if d2 >= far2 else 0.0
            sk = on[k]
            # i's chosen position at k's chosen one, i's other one, k's other one.
            f_s = f_sm if sk else f_ss  # i still, k chosen
            f_m = f_mm if sk else f_ms  # i moved, k chosen
            f_q = f_m if si else f_s
            f_ai = f_s if si else f_m
            f_o = f_ms if si else f_ss  # i chosen, k still
            f_p = f_mm if si else f_sm  # i chosen, k moved
            f_ak = f_o if sk else f_p
            g0 += f_ai - f_q
            m0 += f_ai + f_q
            acc[0, k] += f_ak - f_q
            acc[1, k] += f_ak + f_q
            g1 += f_ms - f_ss
            m1 += f_ms + f_ss
            acc[2, k] += f_sm - f_ss
            acc[3, k] += f_sm + f_ss
            diff = f_q - f_ss
            row_f += diff
            row_m += abs(diff)
            row_s += f_q + f_ss if si or sk else 0.0
        acc[0, i] += g0
        acc[1, i] += m0
        acc[2, i] += g1
        acc[3, i] += m1
        tot_f += row_f
        tot_m += row_m
        tot_s += row_s
    total[1] += tot_f
    total[4] += tot_m
    total[5] += tot_s


@jit(**OPTIONS)
def _setup(sx: np.ndarray, sy: np.ndarray, mx: np.ndarray, my: np.ndarray, sigma: np.ndarray,
           tx: float, ty: float, has_target: bool, n: int, d_bar: float, d_min: float, far2: float,
           near2: float, pole2: float, pi: np.ndarray, pk: np.ndarray, gain: np.ndarray,
           gain_c: np.ndarray, mag: np.ndarray, mag_c: np.ndarray, err: np.ndarray,
           err_c: np.ndarray, total: np.ndarray) -> None:  # pragma: no cover
    """Gains of both starts (row 0 the given string, row 1 all mode 0) and the totals.

    gain, gain_c, mag, mag_c, err, err_c are (2, n); total is [total_c, total_f, error
    of total_c, error of total_f, then sums of |fq - f0| and fq + f0 for the bounds].
    Far terms come from `_far_setup`, the others from the candidate pairs (pi, pk) here.
    """
    gain[:] = 0.0
    gain_c[:] = 0.0
    mag[:] = 0.0
    mag_c[:] = 0.0
    err[:] = 0.0
    total[:] = 0.0
    on = np.zeros(n, np.bool_)
    rows = _rows(n)
    pos = rows[:4]
    acc = rows[4:]
    for i in range(n):
        on[i] = sigma[i]
        pos[0, i] = sx[i]
        pos[1, i] = sy[i]
        pos[2, i] = mx[i]
        pos[3, i] = my[i]
    _far_setup(pos, on, n, d_bar, far2, acc, total)
    for i in range(n):
        gain[0, i] = acc[0, i]
        mag[0, i] = acc[1, i]
        gain[1, i] = acc[2, i]
        mag[1, i] = acc[3, i]
    nonzero_c = np.zeros((2, n), np.int64)
    cs = np.empty(4)
    fs = np.empty(4)
    es = np.empty(4)
    tot_c = 0.0
    tot_mc = 0.0
    tot_e = 0.0
    for p in range(pi.size):
        i = pi[p]
        k = pk[p]
        near = False
        for a in range(2):
            xi = mx[i] if a == 1 else sx[i]
            yi = my[i] if a == 1 else sy[i]
            for b in range(2):
                xk = mx[k] if b == 1 else sx[k]
                yk = my[k] if b == 1 else sy[k]
                dx = xi - xk
                dy = yi - yk
                if dx * dx + dy * dy >= far2:
                    c, f, e = 0.0, 0.0, 0.0  # counted by _far_setup
                else:
                    c, f, e = _term(dx, dy, d_bar, d_min, far2, near2, pole2)
                    near = True
                cs[2 * a + b] = c
                fs[2 * a + b] = f
                es[2 * a + b] = e
        if not near:
            continue
        si = 1 if sigma[i] else 0
        sk = 1 if sigma[k] else 0
        q = 2 * si + sk
        ai = 2 * (1 - si) + sk
        ak = 2 * si + (1 - sk)
        for r in range(2):
            qq = q if r == 0 else 0
            qi = ai if r == 0 else 2
            qk = ak if r == 0 else 1
            gain[r, i] += fs[qi] - fs[qq]
            gain[r, k] += fs[qk] - fs[qq]
            gain_c[r, i] += cs[qi] - cs[qq]
            gain_c[r, k] += cs[qk] - cs[qq]
            mag[r, i] += abs(fs[qi]) + abs(fs[qq])
            mag[r, k] += abs(fs[qk]) + abs(fs[qq])
            mag_c[r, i] += cs[qi] + cs[qq]
            mag_c[r, k] += cs[qk] + cs[qq]
            nonzero_c[r, i] += cs[qi] + cs[qq] != 0.0
            nonzero_c[r, k] += cs[qk] + cs[qq] != 0.0
            err[r, i] += es[qi] + es[qq]
            err[r, k] += es[qk] + es[qq]
        if q != 0:  # identical positions give identical terms: no difference
            tot_c += cs[q] - cs[0]
            tot_mc += abs(cs[q] - cs[0])
            total[1] += fs[q] - fs[0]
            total[4] += abs(fs[q] - fs[0])
            total[5] += abs(fs[q]) + abs(fs[0])
            tot_e += es[q] + es[0]
    # Tracking term (eq. 24) with NumPy's operations; its terms are exact.
    track_m = 0.0
    if has_target:
        for i in range(n):
            to_s = 0.5 * ((sx[i] - tx) ** 2 + (sy[i] - ty) ** 2)
            to_m = 0.5 * ((mx[i] - tx) ** 2 + (my[i] - ty) ** 2)
            to_q = to_m if sigma[i] else to_s
            to_a = to_s if sigma[i] else to_m
            gain[0, i] += to_a - to_q
            mag[0, i] += to_a + to_q
            gain[1, i] += to_m - to_s
            mag[1, i] += to_m + to_s
            total[1] += to_q - to_s
            track_m += abs(to_q - to_s)
    # Rounding: both orders of summation (any order: 2 n terms of sum mag), and the far
    # terms' errors (`_far_per_phi`).
    scale = (2 * n + 80) * _EPS
    far_abs = _far_per_phi(d_bar)
    far_one = 2.0 * n * _far_per_term(d_bar)
    for r in range(2):
        for i in range(n):
            err[r, i] += ((scale + far_abs) * mag[r, i] + far_one
                          + 4.0 * _EPS * abs(gain[r, i]))
            # Pole terms are exact; up to two of them add up to the same bits in any order.
            if nonzero_c[r, i] > 2:
                err_c[r, i] = scale * mag_c[r, i] + 4.0 * _EPS * abs(gain_c[r, i])
            else:
                err_c[r, i] = 0.0
    total[0] = tot_c
    # Both sums' rounding: rows then rows' sums here; blocks of pairwise sums in NumPy.
    total[2] = (3 * n + 100) * _EPS * tot_mc
    total[3] = (tot_e + (3 * n + 100) * _EPS * (total[4] + track_m)
                + _far_per_phi(d_bar) * total[5] + n * n * _far_per_term(d_bar)
                + 4.0 * _EPS * abs(total[1]))
