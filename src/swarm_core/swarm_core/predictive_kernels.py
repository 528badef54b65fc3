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
carry a rigorous bound of their distance to the NumPy search's bits (pair terms, sums
and set-up in `swarm_core.predictive_setup`); each flip's update and the additions add a
few eps of the values involved.

Every decision of the search (is a flip improving, which flip is best, does the string
predict a V above V_k, is g infinite) is taken only when the bounds make it certain;
otherwise the run is marked and `predictive.predictive_law` evaluates it with NumPy.
So the chosen string is always the NumPy law's; g agrees with it to the bounds (a few
hundred eps of mag).

The start, clf_ca's string (`sign_start`), is summed here too: each unordered pair once
for both of its rows, and the near pairs from the search's candidate pairs
(`neighbours`), which costs half of `kernels.row_sums`' O(N^2) pass; rows whose bit is
not certain are summed as NumPy sums them. A round of ``order='best'`` finds the flips
that lower the pole measure from a set that the flips keep (`_set_pole`), and scans
every robot only when V's finite part decides.
"""

from __future__ import annotations

import math

import numpy as np
from swarm_core.compiled import jit, OPTIONS
from swarm_core.predictive_setup import (_and, _far_per_phi, _far_per_term, _law_sums, _lt,
                                         _maybe, _near, _neighbours, _pole_status, _rows, _setup,
                                         FAR_BAND, POLE_BAND)

__all__ = ['descend', 'neighbours', 'sign_start']

_EPS = float(np.finfo(np.float64).eps)

#: Run flags returned by `descend`.
OK, UNSURE = 0, 1


@jit(fastmath={'reassoc'}, **OPTIONS)
def _far_flip(ax: float, ay: float, bx: float, by: float, qa: np.ndarray, n: int, d_bar: float,
              far2: float, stats: np.ndarray) -> None:  # pragma: no cover - compiled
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


@jit(**OPTIONS)
def _set_pole(k: int, lower_c: int, small_c: int, pole_lc: np.ndarray, pole_small: np.ndarray,
              track: np.ndarray, n: int) -> None:  # pragma: no cover - compiled
    """Set robot k's pole status and keep `track`: the robots whose flip lowers the pole.

    track is (2 n + 2,): track[:count] the robots with pole_lc 1 (in no order), track[n + i]
    robot i's place there (-1 if absent), track[2 n] that count, track[2 n + 1] the
    number of robots with pole_lc -1 (unsure). Only the flipped robot and its candidate
    pairs change their pole terms, so a round of ``order='best'`` need not scan every
    robot while the pole measure decides.
    """
    old = pole_lc[k]
    pole_lc[k] = lower_c
    pole_small[k] = small_c
    if old == lower_c:
        return
    if old == -1:
        track[2 * n + 1] -= 1
    if lower_c == -1:
        track[2 * n + 1] += 1
    if old == 1:
        place = track[n + k]
        last = track[2 * n] - 1
        moved = track[last]
        track[place] = moved
        track[n + moved] = place
        track[n + k] = -1
        track[2 * n] = last
    if lower_c == 1:
        count = track[2 * n]
        track[count] = k
        track[n + k] = count
        track[2 * n] = count + 1


@jit(**OPTIONS)
def _flip(j: int, qa: np.ndarray, stats: np.ndarray, sigma: np.ndarray, start: np.ndarray,
          other: np.ndarray, n: int, d_bar: float, d_min: float, far2: float, near2: float,
          pole2: float, gain_c: np.ndarray, mag_c: np.ndarray, err_c: np.ndarray,
          total: np.ndarray, pole_lc: np.ndarray, pole_small: np.ndarray,
          track: np.ndarray) -> None:  # pragma: no cover - compiled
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
            lower_c, small_c = _pole_status(gain_c[k], mag_c[k], err_c[k], scale)
            _set_pole(k, lower_c, small_c, pole_lc, pole_small, track, n)
    gain[j] = -own_gain
    gain_c[j] = -gain_c[j]
    mag[j] = own_mag
    err[j] = own_err
    stats[3, j] = 1.0 if _maybe(gain[j], mag[j], err[j], scale) else 0.0
    lower_c, small_c = _pole_status(gain_c[j], mag_c[j], err_c[j], scale)
    _set_pole(j, lower_c, small_c, pole_lc, pole_small, track, n)
    sigma[j] = not sigma[j]
    qa[0, j] = bx
    qa[1, j] = by
    qa[2, j] = ax
    qa[3, j] = ay


@jit(**OPTIONS)
def _status(lower_c: int, small_c: int, g: float, m: float, e: float, maybe: float,
            scale: float) -> tuple[int, int]:  # pragma: no cover - compiled
    """Three-valued (lower pole measure, lower finite part) of a robot's flip, fast.

    From its pole status (`_pole_status`, kept by the flips), gain, mag, their bound and
    `_maybe` (kept by the flips, which rules most robots out at once).
    """
    if small_c == 0 or maybe == 0.0:
        return lower_c, 0
    return lower_c, _and(small_c, _lt(g, e, -scale * m, scale * e))


@jit(**OPTIONS)
def _descend(best: bool, qa: np.ndarray, stats: np.ndarray, sigma: np.ndarray, start: np.ndarray,
             other: np.ndarray, n: int, d_bar: float, d_min: float, far2: float, near2: float,
             pole2: float, gain_c: np.ndarray, mag_c: np.ndarray, err_c: np.ndarray,
             total: np.ndarray) -> tuple[int, int]:  # pragma: no cover - compiled
    """Descend from sigma (updated in place); return OK or UNSURE, and the flips."""
    gain = stats[0]
    mag = stats[1]
    err = stats[2]
    maybe = stats[3]
    limit = 4 * n + 16
    scale = (n + 16) * _EPS
    cand_f = np.empty(n, np.int64)
    pole_lc = np.empty(n, np.int64)
    pole_small = np.empty(n, np.int64)
    track = np.zeros(2 * n + 2, np.int64)
    for i in range(n):
        pole_lc[i] = 0
        track[n + i] = -1
        lower_c, small_c = _pole_status(gain_c[i], mag_c[i], err_c[i], scale)
        _set_pole(i, lower_c, small_c, pole_lc, pole_small, track, n)
    flips = 0
    if best:
        for _ in range(limit):
            if track[2 * n + 1]:
                return UNSURE, flips  # a robot whose pole status is unsure
            count_c = track[2 * n]
            # NumPy: the pole measure first (its candidates from track); else V's
            # finite part (a scan of every robot).
            if count_c:
                cand = track[:count_c]
                score = gain_c
                bound = err_c
            else:
                count_f = 0
                unsure_f = False
                for i in range(n):
                    _, f = _status(0, pole_small[i], gain[i], mag[i], err[i], maybe[i], scale)
                    if f == -1:
                        unsure_f = True
                    elif f == 1:
                        cand_f[count_f] = i
                        count_f += 1
                if unsure_f:
                    return UNSURE, flips
                if count_f == 0:
                    return OK, flips
                cand = cand_f[:count_f]
                score = gain
                bound = err
            # NumPy's argmin: the first minimum in index order.
            j = cand[0]
            for i in cand:
                if score[i] < score[j] or (score[i] == score[j] and i < j):
                    j = i
            # The first minimum must be certain against every other candidate.
            for i in cand:
                if i == j or (bound[i] == 0.0 and bound[j] == 0.0):
                    continue  # exact values: the first minimum is NumPy's argmin
                if _lt(score[j], bound[j], score[i], bound[i]) != 1:
                    return UNSURE, flips
            _flip(j, qa, stats, sigma, start, other, n, d_bar, d_min, far2, near2, pole2,
                  gain_c, mag_c, err_c, total, pole_lc, pole_small, track)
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
                      pole2, gain_c, mag_c, err_c, total, pole_lc, pole_small, track)
                flips += 1
        if not flipped:
            return OK, flips
    return OK, flips


@jit(**OPTIONS)
def _rises(total: np.ndarray, mag_c: np.ndarray, err_c: np.ndarray,
           n: int) -> int:  # pragma: no cover - compiled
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


@jit(**OPTIONS)
def _g(sigma: np.ndarray, gain: np.ndarray, gain_c: np.ndarray, mag_c: np.ndarray,
       err_c: np.ndarray, n: int, period: float,
       out: np.ndarray) -> bool:  # pragma: no cover - compiled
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


@jit(**OPTIONS)
def _start(r: int, sx: np.ndarray, sy: np.ndarray, mx: np.ndarray, my: np.ndarray,
           sigma: np.ndarray, gain: np.ndarray, mag: np.ndarray, err: np.ndarray,
           stats: np.ndarray, qa: np.ndarray) -> None:  # pragma: no cover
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


@jit(**OPTIONS)
def _run(stay: np.ndarray, move: np.ndarray, sigma0: np.ndarray, target: np.ndarray,
         has_target: bool, start_sign: bool, best: bool, monotone: bool, d_bar: float,
         d_min: float, period: float, pi: np.ndarray, pk: np.ndarray, start: np.ndarray,
         other: np.ndarray, sigma_out: np.ndarray, g_out: np.ndarray,
         flips_out: np.ndarray) -> int:  # pragma: no cover - compiled
    """One run of the predictive law, with its candidate pairs; return OK or UNSURE."""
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


def neighbours(stay: np.ndarray, move: np.ndarray, d_bar: float) -> list[tuple[np.ndarray, ...]]:
    """Candidate pairs of every run (`predictive_setup._neighbours`), for `descend`.

    Args:
        stay: (B, N, 2) positions now, m.
        move: (B, N, 2) positions one period later in mode 1, m.
        d_bar: CLF target distance, m.

    Returns:
        Per run (pi, pk, start, other): the pairs i < k whose positions, still or moved,
        may come within d_bar (1 + FAR_BAND), and each robot's partners in CSR form.

    """
    stay = np.ascontiguousarray(stay, dtype=np.float64)
    move = np.ascontiguousarray(move, dtype=np.float64)
    return [_neighbours(np.ascontiguousarray(stay[b, :, 0]), np.ascontiguousarray(stay[b, :, 1]),
                        np.ascontiguousarray(move[b, :, 0]), np.ascontiguousarray(move[b, :, 1]),
                        1.0 + 1e-6, float(d_bar) * (1.0 + FAR_BAND))
            for b in range(stay.shape[0])]


def sign_start(stay: np.ndarray, e: np.ndarray, h: np.ndarray, h_tol: np.ndarray,
               pairs: list[tuple[np.ndarray, ...]], *, d_bar: float, d_min: float,
               v_t: float) -> tuple[np.ndarray, np.ndarray]:
    """clf_ca's string (the NumPy law's bits) and V's pair part, on the search's pairs.

    `laws.collision_avoidance_law` with kernel 'numba' sums every ordered pair
    (`kernels.row_sums`). Here each unordered pair is visited once for both rows
    (`predictive_setup._law_sums`: the same terms, summed in another order), the near
    pairs come from the search's candidate pairs, and the rows whose bit is not certain
    are summed again as NumPy sums them (`kernels.exact_rows`), with `kernels.row_sums`'
    certainty margin. So the string is the NumPy law's bit for bit, as clf_ca's is.

    Args:
        stay: (B, N, 2) positions, m.
        e: (B, N, 2) headings (cos theta, sin theta), as the law computes them.
        h: (B, N) tracking terms of g (zeros without a target).
        h_tol: (B, N) their rounding bounds.
        pairs: Candidate pairs of each run (`neighbours`).
        d_bar: CLF target distance, m.
        d_min: Pole distance, m.
        v_t: Mode-1 speed, m/s.

    Returns:
        (sigma, vpair): bool (B, N) the sign rule's string, and (B,) 1/2 the sum of the
        row sums of phi (V without the tracking term, to rounding).

    """
    from swarm_core.kernels import CERTAIN_FACTOR, exact_rows
    from swarm_core.laws import sign_rule

    nb, n = stay.shape[:2]
    px = np.ascontiguousarray(stay[..., 0], dtype=np.float64)
    py = np.ascontiguousarray(stay[..., 1], dtype=np.float64)
    ex = np.ascontiguousarray(e[..., 0], dtype=np.float64)
    ey = np.ascontiguousarray(e[..., 1], dtype=np.float64)
    sums = np.empty((nb, 6, n))
    for b in range(nb):
        _law_sums(px[b], py[b], ex[b], ey[b], pairs[b][0], pairs[b][1], n, float(d_bar),
                  float(d_min), float(v_t), sums[b])
    gx, gy, size, vrow, pole, band = (sums[:, r] for r in range(6))
    # `kernels.row_sums`: a row whose bit its bounds cannot make certain is summed again
    # exactly; then `laws.collision_avoidance_law`'s operations.
    tol = (n + 16) * _EPS * abs(v_t) * size
    g = v_t * (gx * ex + gy * ey) + pole + h
    with np.errstate(invalid='ignore'):
        margin = (CERTAIN_FACTOR * tol + 3.0 * _EPS * abs(v_t) * band
                  + 4.0 * _EPS * (np.abs(g) + np.abs(h) + h_tol))
        certain = np.abs(g + tol + h_tol) > margin
    rows = np.flatnonzero(~certain)
    if rows.size:
        exact = exact_rows(px, py, ex, ey, rows, d_bar, d_min, v_t)
        for r, arr in enumerate((gx, gy, size, vrow, pole)):
            arr.reshape(-1)[rows] = exact[rows, r]
    g = v_t * (gx * ex + gy * ey) + pole
    tol = (n + 16) * _EPS * abs(v_t) * size
    return sign_rule(g + h, tol + h_tol), 0.5 * vrow.sum(axis=-1)


def descend(stay: np.ndarray, move: np.ndarray, sigma: np.ndarray,
            target: np.ndarray | None, *, start: str, order: str, monotone: bool,
            d_bar: float, d_min: float, period: float,
            pairs: list[tuple[np.ndarray, ...]] | None = None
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
        pairs: The runs' candidate pairs (`neighbours`), or None to find them.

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
    if pairs is None:
        pairs = neighbours(stay, move, d_bar)
    for b in range(nb):
        pi, pk, pair_start, other = pairs[b]
        flag = _run(stay[b], move[b], sigma[b], tgt[b], target is not None,
                    start == 'sign', order == 'best', bool(monotone), float(d_bar),
                    float(d_min), float(period), pi, pk, pair_start, other, sigma_out[b],
                    g_out[b], flips[b:b + 1])
        unsure[b] = flag != OK
    return sigma_out, g_out, unsure, flips
