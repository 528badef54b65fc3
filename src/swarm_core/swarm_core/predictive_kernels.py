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

"""Compiled (numba) descent of the predictive law, with the NumPy law's strings.

`swarm_core.predictive` descends on V_{k+1} over single-robot flips; its NumPy search
evaluates every pair with np.hypot (about 20 ns each here, 2 N^2 of them to set up and
4 N per flip). This kernel runs the same search, decision by decision, on values that
carry a rigorous bound of their distance to the NumPy search's bits:

- pair terms from sqrt(dx^2 + dy^2), within 3 eps d of np.hypot; a term's error is
  bounded from its branch's derivative (far branch: 8 eps |e| (d + |e|); barrier branch:
  8 eps d |w| (d_bar - d_min) / gap^2 + 16 eps phi). Pairs within a relative 1e-9 of
  d_bar, or within 1e-6 of d_min or closer (the pole and its measure), are evaluated
  with np.hypot's bits and NumPy's formula, and carry no error;
- sums in another order than NumPy's pairwise order: (N + 50) eps of the sum of the
  terms' magnitudes (the mag that the search keeps anyway) for both orders together;
- each flip's update, and the additions, a few eps of the values involved.

Every decision of the search (is a flip improving, which flip is best, does the string
predict a V above V_k, is g infinite) is taken only when the bounds make it certain;
otherwise the run is marked and `predictive.predictive_law` evaluates it with NumPy.
So the chosen string is always the NumPy law's; g agrees with it to the bounds (a few
hundred eps of mag). The set-up visits each unordered pair once for its four
positions (each robot still or moved), which also gives the start from all mode 0.
"""

from __future__ import annotations

import math

import numpy as np
from swarm_core.kernels import _grid_pairs, _jit, _OPTIONS

__all__ = ['FAR_BAND', 'POLE_BAND', 'descend']

_EPS = float(np.finfo(np.float64).eps)

#: Pair distances within this relative distance of d_bar are evaluated with np.hypot.
FAR_BAND = 1e-9

#: Pair distances below d_min (1 + POLE_BAND) are evaluated with np.hypot.
POLE_BAND = 1e-6

#: Run flags returned by `descend`.
OK, UNSURE = 0, 1


@_jit(**_OPTIONS)
def _far_per_phi(d_bar):  # pragma: no cover - compiled
    """Error of a far term per unit of phi: |phi~ - phi| <= this phi + `_far_per_term`.

    With d~ within 2 eps d of np.hypot's d, |phi~ - phi| <= 3.1 eps d |e| + 5.1 eps phi,
    and d |e| = e d_bar + 2 phi <= d_bar (1/2 + phi) + 2 phi (e <= 1/2 + e^2 / 2).
    """
    return 8.0 * (4.0 + d_bar) * _EPS


@_jit(**_OPTIONS)
def _far_per_term(d_bar):  # pragma: no cover - compiled
    """Error of a far term that does not scale with phi (see `_far_per_phi`)."""
    return 8.0 * d_bar * _EPS


@_jit(**_OPTIONS)
def _term(dx, dy, d_bar, d_min, far2, near2, pole2):  # pragma: no cover - compiled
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


@_jit(**_OPTIONS)
def _rows(n):  # pragma: no cover - compiled
    """Return an (8, S) buffer, S >= n, whose rows are not a multiple of 4 KiB apart.

    The vectorised loops read four rows and update four others; rows whose addresses
    agree modulo 4096 bytes make the processor's loads wait for unrelated stores (4K
    aliasing: measured 5 times slower). S = 316 (mod 512) puts every pair of rows at
    least 352 bytes from a multiple of 4096.
    """
    width = n + (316 - n % 512) % 512
    return np.zeros((8, width))


@_jit(**_OPTIONS)
def _lt(x, ex, y, ey):  # pragma: no cover - compiled
    """Three-valued x < y for values within ex, ey of the exact ones: 1, 0 or -1 (unsure)."""
    if ex == 0.0 and ey == 0.0:
        return 1 if x < y else 0
    slack = (ex + ey) * (1.0 + 1e-6) + 4.0 * _EPS * (abs(x) + abs(y))
    if y - x > slack:
        return 1
    if x - y > slack:
        return 0
    return -1


@_jit(**_OPTIONS)
def _maybe(gain, mag, err, scale):  # pragma: no cover - compiled
    """Whether gain < -scale mag is not certainly false (`_lt` with these bounds)."""
    y = -scale * mag
    slack = (err + scale * err) * (1.0 + 1e-6) + 4.0 * _EPS * (abs(gain) + abs(y))
    return gain - y <= slack


@_jit(**_OPTIONS)
def _and(a, b):  # pragma: no cover - compiled
    """Three-valued and."""
    if a == 0 or b == 0:
        return 0
    if a == 1 and b == 1:
        return 1
    return -1


@_jit(**_OPTIONS)
def _neighbours(sx, sy, mx, my, reach_factor, d_near):  # pragma: no cover - compiled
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


@_jit(fastmath={'reassoc'}, **_OPTIONS)
def _far_setup(pos, on, n, d_bar, far2, acc, total):  # pragma: no cover - compiled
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


@_jit(**_OPTIONS)
def _setup(sx, sy, mx, my, sigma, tx, ty, has_target, n, d_bar, d_min, far2, near2,
           pole2, pi, pk, gain, gain_c, mag, mag_c, err, err_c, total):  # pragma: no cover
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


@_jit(fastmath={'reassoc'}, **_OPTIONS)
def _far_flip(ax, ay, bx, by, qa, n, d_bar, far2, stats):  # pragma: no cover - compiled
    """Far part of a flip from (ax, ay) to (bx, by): every robot's gain, mag and bound.

    qa is (4, n): each robot's chosen position (x, y) and its other one; stats (4, n)
    its gain, mag, error bound and whether its flip may lower V (`_maybe`).
    """
    per_phi = _far_per_phi(d_bar)
    per_term = 4.0 * _far_per_term(d_bar)
    scale = (n + 16) * _EPS
    for t in range(n):
        k = np.uint64(t)
        qx = qa[0, k]
        qy = qa[1, k]
        altx = qa[2, k]
        alty = qa[3, k]
        dx = altx - bx
        dy = alty - by
        d2 = dx * dx + dy * dy
        e = math.sqrt(d2) - d_bar
        f1 = 0.5 * (e * e) if d2 >= far2 else 0.0
        dx = qx - bx
        dy = qy - by
        d2 = dx * dx + dy * dy
        e = math.sqrt(d2) - d_bar
        f2 = 0.5 * (e * e) if d2 >= far2 else 0.0
        dx = altx - ax
        dy = alty - ay
        d2 = dx * dx + dy * dy
        e = math.sqrt(d2) - d_bar
        f3 = 0.5 * (e * e) if d2 >= far2 else 0.0
        dx = qx - ax
        dy = qy - ay
        d2 = dx * dx + dy * dy
        e = math.sqrt(d2) - d_bar
        f4 = 0.5 * (e * e) if d2 >= far2 else 0.0
        absf = f1 + f2 + f3 + f4
        gain = stats[0, k] + ((f1 - f2) - (f3 - f4))
        mag = stats[1, k] + absf
        err = stats[2, k] + per_phi * absf + per_term + 4.0 * _EPS * (abs(gain) + mag + absf)
        stats[0, k] = gain
        stats[1, k] = mag
        stats[2, k] = err
        stats[3, k] = 1.0 if _maybe(gain, mag, err, scale) else 0.0


@_jit(**_OPTIONS)
def _flip(j, qa, stats, sigma, start, other, n, d_bar, d_min, far2, near2, pole2,
          gain_c, mag_c, err_c, total, pole_lc, pole_small):  # pragma: no cover - compiled
    """Flip robot j and update every other robot's gain, its bound and statuses (O(N))."""
    scale = (n + 16) * _EPS
    gain = stats[0]
    mag = stats[1]
    err = stats[2]
    ax = qa[0, j]  # j's position before the flip
    ay = qa[1, j]
    bx = qa[2, j]  # and after
    by = qa[3, j]
    total[0] += gain_c[j]
    total[1] += gain[j]
    if total[2] != 0.0 or err_c[j] != 0.0:
        total[2] += err_c[j] + 4.0 * _EPS * abs(total[0])
    total[3] += err[j] + 4.0 * _EPS * abs(total[1])
    own_gain = gain[j]
    own_mag = mag[j]
    own_err = err[j]
    _far_flip(ax, ay, bx, by, qa, n, d_bar, far2, stats)
    for q in range(start[j], start[j + 1]):
        k = other[q]
        qx = qa[0, k]
        qy = qa[1, k]
        altx = qa[2, k]
        alty = qa[3, k]
        c1, f1, e1 = _near(altx - bx, alty - by, d_bar, d_min, far2, near2, pole2)
        c2, f2, e2 = _near(qx - bx, qy - by, d_bar, d_min, far2, near2, pole2)
        c3, f3, e3 = _near(altx - ax, alty - ay, d_bar, d_min, far2, near2, pole2)
        c4, f4, e4 = _near(qx - ax, qy - ay, d_bar, d_min, far2, near2, pole2)
        absf = abs(f1) + abs(f2) + abs(f3) + abs(f4)
        if absf != 0.0:
            gain[k] += (f1 - f2) - (f3 - f4)
            mag[k] += absf
            err[k] += e1 + e2 + e3 + e4 + 4.0 * _EPS * (abs(gain[k]) + mag[k] + absf)
            stats[3, k] = 1.0 if _maybe(gain[k], mag[k], err[k], scale) else 0.0
        # The pole terms with NumPy's operations (far ones are 0 there too).
        absc = c1 + c2 + c3 + c4
        if absc != 0.0:
            gain_c[k] = gain_c[k] + ((c1 - c2) - (c3 - c4))
            mag_c[k] = mag_c[k] + absc
            if err_c[k] != 0.0:
                err_c[k] += 4.0 * _EPS * (abs(gain_c[k]) + mag_c[k] + absc)
            pole_lc[k], pole_small[k] = _pole_status(gain_c[k], mag_c[k], err_c[k], scale)
    gain[j] = -own_gain
    gain_c[j] = -gain_c[j]
    mag[j] = own_mag
    err[j] = own_err
    stats[3, j] = 1.0 if _maybe(gain[j], mag[j], err[j], scale) else 0.0
    pole_lc[j], pole_small[j] = _pole_status(gain_c[j], mag_c[j], err_c[j], scale)
    sigma[j] = not sigma[j]
    qa[0, j] = bx
    qa[1, j] = by
    qa[2, j] = ax
    qa[3, j] = ay


@_jit(**_OPTIONS)
def _near(dx, dy, d_bar, d_min, far2, near2, pole2):  # pragma: no cover - compiled
    """`_term` of a pair closer than far2 (squared), else zeros (the far loops have it)."""
    if dx * dx + dy * dy >= far2:
        return 0.0, 0.0, 0.0
    return _term(dx, dy, d_bar, d_min, far2, near2, pole2)


@_jit(**_OPTIONS)
def _pole_status(g_c, m_c, e_c, scale):  # pragma: no cover - compiled
    """Three-valued (gain_c < -tol_c, |gain_c| <= tol_c) of a robot, tol_c = scale mag_c."""
    tol_c = scale * m_c
    e_tol_c = scale * e_c
    lower_c = _lt(g_c, e_c, -tol_c, e_tol_c)
    small_c = 1 - _lt(tol_c, e_tol_c, abs(g_c), e_c)
    if small_c == 2:
        small_c = -1
    return lower_c, small_c


@_jit(**_OPTIONS)
def _status(lower_c, small_c, g, m, e, maybe, scale):  # pragma: no cover - compiled
    """Three-valued (lower pole measure, lower finite part) of a robot's flip, fast.

    From its pole status (`_pole_status`, kept by the flips), gain, mag, their bound and
    `_maybe` (kept by the flips, which rules most robots out at once).
    """
    if small_c == 0 or maybe == 0.0:
        return lower_c, 0
    return lower_c, _and(small_c, _lt(g, e, -scale * m, scale * e))


@_jit(**_OPTIONS)
def _descend(best, qa, stats, sigma, start, other, n, d_bar, d_min, far2, near2, pole2,
             gain_c, mag_c, err_c, total):  # pragma: no cover - compiled
    """Descend from sigma (updated in place); return OK or UNSURE, and the flips."""
    gain = stats[0]
    mag = stats[1]
    err = stats[2]
    maybe = stats[3]
    limit = 4 * n + 16
    scale = (n + 16) * _EPS
    cand_c = np.empty(n, np.int64)
    cand_f = np.empty(n, np.int64)
    pole_lc = np.empty(n, np.int64)
    pole_small = np.empty(n, np.int64)
    for i in range(n):
        pole_lc[i], pole_small[i] = _pole_status(gain_c[i], mag_c[i], err_c[i], scale)
    flips = 0
    if best:
        for _ in range(limit):
            count_c = 0
            count_f = 0
            unsure_f = False
            for i in range(n):
                c, f = _status(pole_lc[i], pole_small[i], gain[i], mag[i], err[i], maybe[i],
                               scale)
                if c == -1:
                    return UNSURE, flips
                if c == 1:
                    cand_c[count_c] = i
                    count_c += 1
                if f == -1:
                    unsure_f = True
                elif f == 1:
                    cand_f[count_f] = i
                    count_f += 1
            # NumPy: the pole measure first; else V's finite part.
            if count_c:
                cand = cand_c[:count_c]
                score = gain_c
                bound = err_c
            else:
                if unsure_f:
                    return UNSURE, flips
                if count_f == 0:
                    return OK, flips
                cand = cand_f[:count_f]
                score = gain
                bound = err
            j = cand[0]
            for i in cand:
                if score[i] < score[j]:
                    j = i
            # The first minimum must be certain against every other candidate.
            for i in cand:
                if i == j or (bound[i] == 0.0 and bound[j] == 0.0):
                    continue  # exact values: the first minimum is NumPy's argmin
                if _lt(score[j], bound[j], score[i], bound[i]) != 1:
                    return UNSURE, flips
            _flip(j, qa, stats, sigma, start, other, n, d_bar, d_min, far2, near2, pole2,
                  gain_c, mag_c, err_c, total, pole_lc, pole_small)
            flips += 1
        return OK, flips
    for _ in range(limit):
        flipped = False
        for i in range(n):
            c, f = _status(pole_lc[i], pole_small[i], gain[i], mag[i], err[i], maybe[i],
                           scale)
            if c != 1 and f != 1 and (c == -1 or f == -1):
                return UNSURE, flips
            if c == 1 or f == 1:
                flipped = True
                _flip(i, qa, stats, sigma, start, other, n, d_bar, d_min, far2, near2,
                      pole2, gain_c, mag_c, err_c, total, pole_lc, pole_small)
                flips += 1
        if not flipped:
            return OK, flips
    return OK, flips


@_jit(**_OPTIONS)
def _rises(total, mag_c, err_c, n):  # pragma: no cover - compiled
    """Three-valued: the string predicts a larger V than all mode 0 (pole first)."""
    scale = (n + 16) * _EPS
    sum_c = 0.0
    sum_e = 0.0
    for i in range(n):
        sum_c += mag_c[i]
        sum_e += err_c[i]
    tol_c = scale * sum_c
    e_tol = scale * (sum_e + (n + 50) * _EPS * sum_c)
    above = _lt(tol_c, e_tol, total[0], total[2])
    small = 1 - _lt(tol_c, e_tol, abs(total[0]), total[2])
    if small == 2:
        small = -1
    pos = _lt(0.0, 0.0, total[1], total[3])
    if above == 1:
        return 1
    both = _and(small, pos)
    if above == 0:
        return both
    return 1 if both == 1 else -1


@_jit(**_OPTIONS)
def _g(sigma, gain, gain_c, mag_c, err_c, n, period, out):  # pragma: no cover - compiled
    """Write `predictive._Search.g` into out; return False if a pole decision is unsure."""
    scale = (n + 16) * _EPS
    for i in range(n):
        sign = -1.0 if sigma[i] else 1.0
        tol_c = scale * mag_c[i]
        pole = _lt(tol_c, scale * err_c[i], abs(gain_c[i]), err_c[i])
        if pole == -1:
            return False
        if pole == 1:
            if abs(gain_c[i]) <= err_c[i] * (1.0 + 1e-6):
                return False
            out[i] = math.inf if sign * gain_c[i] > 0.0 else -math.inf
        else:
            out[i] = sign * gain[i] / period
    return True


@_jit(**_OPTIONS)
def _start(r, sx, sy, mx, my, sigma, gain, mag, err, stats, qa):  # pragma: no cover
    """Load start r's gains into stats and the chosen and other positions into qa."""
    for i in range(sigma.size):
        stats[0, i] = gain[r, i]
        stats[1, i] = mag[r, i]
        stats[2, i] = err[r, i]
        qa[0, i] = mx[i] if sigma[i] else sx[i]
        qa[1, i] = my[i] if sigma[i] else sy[i]
        qa[2, i] = sx[i] if sigma[i] else mx[i]
        qa[3, i] = sy[i] if sigma[i] else my[i]
        stats[3, i] = 1.0 if _maybe(stats[0, i], stats[1, i], stats[2, i],
                                    (sigma.size + 16) * _EPS) else 0.0


@_jit(**_OPTIONS)
def _run(stay, move, sigma0, target, has_target, start_sign, best, monotone, d_bar,
         d_min, period, sigma_out, g_out, flips_out):  # pragma: no cover - compiled
    """One run of the predictive law; return OK or UNSURE."""
    n = sigma0.size
    sx = np.ascontiguousarray(stay[:, 0])
    sy = np.ascontiguousarray(stay[:, 1])
    mx = np.ascontiguousarray(move[:, 0])
    my = np.ascontiguousarray(move[:, 1])
    far2 = (d_bar * (1.0 + FAR_BAND)) ** 2
    near2 = (d_bar * (1.0 - FAR_BAND)) ** 2
    pole2 = (d_min * (1.0 + POLE_BAND)) ** 2
    gain = np.empty((2, n))
    gain_c = np.empty((2, n))
    mag = np.empty((2, n))
    mag_c = np.empty((2, n))
    err = np.empty((2, n))
    err_c = np.empty((2, n))
    total = np.zeros(6)
    sigma = sigma0.copy()
    pi, pk, start, other = _neighbours(sx, sy, mx, my, 1.0 + 1e-6, d_bar * (1.0 + FAR_BAND))
    _setup(sx, sy, mx, my, sigma, target[0], target[1], has_target, n, d_bar, d_min,
           far2, near2, pole2, pi, pk, gain, gain_c, mag, mag_c, err, err_c, total)
    rows = _rows(n)
    qa = rows[:4]
    stats = rows[4:]
    r = 0
    redo = not start_sign
    flips = 0
    if start_sign:
        _start(0, sx, sy, mx, my, sigma, gain, mag, err, stats, qa)
        flag, flips = _descend(best, qa, stats, sigma, start, other, n, d_bar, d_min, far2,
                               near2, pole2, gain_c[0], mag_c[0], err_c[0], total)
        flips_out[0] = flips
        if flag != OK:
            return flag
        if monotone:
            rise = _rises(total, mag_c[0], err_c[0], n)
            if rise == -1:
                return UNSURE
            redo = rise == 1
    if redo:
        r = 1
        for i in range(n):
            sigma[i] = False
        _start(1, sx, sy, mx, my, sigma, gain, mag, err, stats, qa)
        flag, more = _descend(best, qa, stats, sigma, start, other, n, d_bar, d_min, far2,
                              near2, pole2, gain_c[1], mag_c[1], err_c[1], total)
        flips += more
        flips_out[0] = flips
        if flag != OK:
            return flag
    if not _g(sigma, stats[0], gain_c[r], mag_c[r], err_c[r], n, period, g_out):
        return UNSURE
    for i in range(n):
        sigma_out[i] = sigma[i]
    return OK


def descend(stay: np.ndarray, move: np.ndarray, sigma: np.ndarray,
            target: np.ndarray | None, *, start: str, order: str, monotone: bool,
            d_bar: float, d_min: float, period: float
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Run the predictive law's search on every run, compiled.

    Args:
        stay: (B, N, 2) positions now (mode 0 keeps them), m.
        move: (B, N, 2) positions one period later in mode 1, m.
        sigma: bool (B, N) the sign-rule string (the start 'sign').
        target: (B, 2) targets, or None.
        start: 'sign' or 'zero'.
        order: 'best' or 'index'.
        monotone: Re-descend from all mode 0 where the string predicts a V above V_k.
        d_bar: CLF target distance, m.
        d_min: Pole distance, m.
        period: T, s.

    Returns:
        (sigma, g, unsure, flips): bool (B, N), float64 (B, N), bool (B,) runs whose
        decisions the bounds could not make certain (their sigma and g are not set:
        evaluate them with NumPy), int64 (B,) flips of the descents.

    """
    nb, n = sigma.shape
    sigma_out = np.zeros((nb, n), np.bool_)
    g_out = np.zeros((nb, n))
    unsure = np.zeros(nb, np.bool_)
    flips = np.zeros(nb, np.int64)
    stay = np.ascontiguousarray(stay, dtype=np.float64)
    move = np.ascontiguousarray(move, dtype=np.float64)
    sigma = np.ascontiguousarray(sigma, dtype=np.bool_)
    tgt = (np.zeros((nb, 2)) if target is None
           else np.ascontiguousarray(target, dtype=np.float64).reshape(nb, 2))
    for b in range(nb):
        flag = _run(stay[b], move[b], sigma[b], tgt[b], target is not None,
                    start == 'sign', order == 'best', bool(monotone), float(d_bar),
                    float(d_min), float(period), sigma_out[b], g_out[b], flips[b:b + 1])
        unsure[b] = flag != OK
    return sigma_out, g_out, unsure, flips
