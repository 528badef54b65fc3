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

"""A predictive one-bit law: Sigma from the exact next-sample value of V (pure).

The laws of `laws` choose Sigma from V-dot at the sampling instant, so over a period of
T = 33 ms a robot may overshoot. Here the string is chosen from the exact value of the
collision-avoidance V (eq. 17-23, plus the tracking term of eq. 24 with a target) at the
next sample: mode 0 keeps a robot's centre and mode 1 moves it along its arc to a point
known in closed form (`dynamics.step_unchecked`), so V_{k+1}(Sigma) is known exactly for
every string. The bit stays one bit and the period stays T.

The search is a descent on V_{k+1} over single-robot flips (a robot changes its mode only
if that lowers V_{k+1} given the modes chosen for the others):

- ``start='sign'`` (default) starts from the sign-rule string of clf_ca (eq. 12),
  ``start='zero'`` from all mode 0;
- ``order='best'`` (default) flips, in each round, the robot whose flip lowers V_{k+1}
  most (lowest index on a tie); ``order='index'`` sweeps robots 0..N-1, flipping each
  that lowers it, until a sweep flips none.

Both end on a string that no single flip improves. With ``monotone=True`` (default), if
the descent from the sign string ends above the all-mode-0 string (which moves no
centre, so V_{k+1} = V_k), the run is descended again from all mode 0, so the chosen
string never predicts a V above V_k: V is a Lyapunov function of the sampled loop.
``monotone=False`` keeps the sign string's descent wherever it ends (it ends above V_k
in about a quarter of the decisions of the Table 2 runs, and aggregates tighter).
Each flip is kept in O(N) (only the pairs of the flipped robot change); a round of
``order='best'`` costs O(N) per run, the set-up O(N^2), evaluated in blocks of rows as in
`laws.collision_avoidance_law`. ``kernel='numba'`` (and 'auto' from N = 64) runs the same
search compiled (`swarm_core.predictive_kernels`), with the NumPy search's string: it
takes each decision only where its rounding bounds make it certain, and hands the other
runs to NumPy. There the sign-rule start (clf_ca's string, and V) is summed by the
compiled search itself, once per unordered pair on its own candidate pairs, instead of
by `laws.collision_avoidance_law`.

The barrier: a pair at or below d_min is a pole of V (eq. 18); below it the paper's
weight attracts. The prediction counts such pairs first, as a pole measure
sum (1 + (d_min - d) / d_min) over the pairs at or below d_min, and V's finite part
second (lexicographically): no flip brings a pair to the pole, and for pairs already
there (possible with a smaller d_safe or noisy poses) that measure never grows.

The result is a `laws.LawResult` whose g is the one-period analogue of eq. 12:
g_i = (V_{k+1}(sigma_i = 1) - V_{k+1}(sigma_i = 0)) / T with the others' chosen modes
(+-inf when the flip changes the pole measure; it tends to the g of clf_ca as T -> 0),
so sigma_i = 1 exactly where g_i < 0 up to rounding, v is V at the current poses (as
clf_ca reports it) and v_dot = sum_i sigma_i g_i <= 0. The collision shield is not
applied here; the strategy layer applies it on top (priority g).
"""

from __future__ import annotations

import numpy as np
from swarm_core.dynamics import step_unchecked
from swarm_core.laws import (_select_kernel, _setup, _tracking, block_rows,
                             collision_avoidance_law, finish, LawResult, row_blocks)
from swarm_core.params import SwarmClfError, SwarmParams, validate_poses

__all__ = ['ORDERS', 'STARTS', 'predicted_terms', 'predictive_law']

#: Initial strings of the descent.
STARTS = ('sign', 'zero')

#: Flip orders of the descent.
ORDERS = ('best', 'index')

_EPS = float(np.finfo(np.float64).eps)


def predicted_terms(d: np.ndarray, params: SwarmParams) -> tuple[np.ndarray, np.ndarray]:
    """Pole measure and finite part of the pair term of V at distances d.

    Args:
        d: Pair distances, m, any shape.
        params: Parameters (d_bar, d_min).

    Returns:
        (pole, finite): pole = 1 + (d_min - d) / d_min for d <= d_min, else 0; finite =
        phi(d) of eq. 19-21 (`laws.pair_potential`) for d > d_min, else 0.

    """
    d = np.asarray(d, dtype=np.float64)
    d_bar, d_min = params.d_bar, params.d_min
    gap = d - d_min
    at_pole = gap <= 0.0
    e = d - d_bar
    with np.errstate(divide='ignore', invalid='ignore'):
        ew = e / gap
    finite = 0.5 * np.where(d >= d_bar, e * e, np.where(at_pole, 0.0, ew * ew))
    pole = np.where(at_pole, 1.0 - gap / d_min, 0.0)
    return pole, finite


def _distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    dist: np.ndarray = np.hypot(a[..., 0] - b[..., 0], a[..., 1] - b[..., 1])
    return dist


class _Search:
    """Descent state of B runs: positions, flip gains and their rounding bounds."""

    def __init__(self, stay: np.ndarray, move: np.ndarray, sigma: np.ndarray,
                 target: np.ndarray | None, params: SwarmParams, rows: int,
                 with_base: bool) -> None:
        self.params = params
        self.sigma = sigma.copy()
        self.q = np.where(sigma[..., None], move, stay)    # next positions chosen
        self.alt = np.where(sigma[..., None], stay, move)  # each robot's other choice
        nb, n = sigma.shape
        self.n = n
        # Gain of flipping robot i: (pole, finite) of V_{k+1}(flip i) - V_{k+1}(sigma).
        self.gain_c = np.empty((nb, n))
        self.gain_f = np.empty((nb, n))
        self.mag_c = np.empty((nb, n))
        self.mag_f = np.empty((nb, n))
        # V_{k+1}(sigma) - V_{k+1}(all mode 0), pole and finite part.
        self.total_c = np.zeros(nb)
        self.total_f = np.zeros(nb)
        self.flips = np.zeros(nb, dtype=np.int64)
        for start, stop in row_blocks(n, rows):
            own = np.arange(start, stop)
            cq, fq = predicted_terms(_distance(self.q[:, start:stop, None],
                                               self.q[:, None, :]), params)
            ca, fa = predicted_terms(_distance(self.alt[:, start:stop, None],
                                               self.q[:, None, :]), params)
            for arr in (cq, fq, ca, fa):
                arr[:, own - start, own] = 0.0
            self.gain_c[:, start:stop] = (ca - cq).sum(axis=-1)
            self.gain_f[:, start:stop] = (fa - fq).sum(axis=-1)
            self.mag_c[:, start:stop] = (ca + cq).sum(axis=-1)
            self.mag_f[:, start:stop] = (np.abs(fa) + np.abs(fq)).sum(axis=-1)
            if with_base:
                c0, f0 = predicted_terms(_distance(stay[:, start:stop, None],
                                                   stay[:, None, :]), params)
                c0[:, own - start, own] = 0.0
                f0[:, own - start, own] = 0.0
                self.total_c += 0.5 * (cq - c0).sum(axis=(-2, -1))
                self.total_f += 0.5 * (fq - f0).sum(axis=(-2, -1))
        if target is not None:
            to_q = 0.5 * ((self.q - target[:, None, :]) ** 2).sum(axis=-1)
            to_alt = 0.5 * ((self.alt - target[:, None, :]) ** 2).sum(axis=-1)
            self.gain_f += to_alt - to_q
            self.mag_f += to_alt + to_q
            if with_base:
                to_stay = 0.5 * ((stay - target[:, None, :]) ** 2).sum(axis=-1)
                self.total_f += (to_q - to_stay).sum(axis=-1)

    def improving(self) -> tuple[np.ndarray, np.ndarray]:
        """Return masks (B, N) of the flips that lower the pole measure, and V's finite part."""
        scale = (self.n + 16) * _EPS
        tol_c = scale * self.mag_c
        lower_c = self.gain_c < -tol_c
        lower_f = (np.abs(self.gain_c) <= tol_c) & (self.gain_f < -scale * self.mag_f)
        return lower_c, lower_f

    def flip(self, runs: np.ndarray, j: np.ndarray) -> None:
        """Flip robot j[m] of run runs[m] and update every other robot's gain in O(N)."""
        if not runs.size:
            return
        a = self.q[runs, j][:, None, :]    # the robot's position before the flip
        b = self.alt[runs, j][:, None, :]  # and after
        q = self.q[runs]
        alt = self.alt[runs]
        terms = [predicted_terms(_distance(x, y), self.params)
                 for x, y in ((alt, b), (q, b), (alt, a), (q, a))]
        (c1, f1), (c2, f2), (c3, f3), (c4, f4) = terms
        delta_c = (c1 - c2) - (c3 - c4)
        delta_f = (f1 - f2) - (f3 - f4)
        own = np.arange(runs.size)
        self.total_c[runs] += self.gain_c[runs, j]
        self.total_f[runs] += self.gain_f[runs, j]
        gain_c = self.gain_c[runs] + delta_c
        gain_f = self.gain_f[runs] + delta_f
        gain_c[own, j] = -self.gain_c[runs, j]
        gain_f[own, j] = -self.gain_f[runs, j]
        mag_c = self.mag_c[runs] + (c1 + c2 + c3 + c4)
        mag_f = self.mag_f[runs] + (np.abs(f1) + np.abs(f2) + np.abs(f3) + np.abs(f4))
        mag_c[own, j] = self.mag_c[runs, j]
        mag_f[own, j] = self.mag_f[runs, j]
        self.gain_c[runs] = gain_c
        self.gain_f[runs] = gain_f
        self.mag_c[runs] = mag_c
        self.mag_f[runs] = mag_f
        self.q[runs, j] = b[:, 0]
        self.alt[runs, j] = a[:, 0]
        self.sigma[runs, j] = ~self.sigma[runs, j]
        self.flips[runs] += 1

    def descend(self, order: str) -> None:
        """Flip until no single flip lowers V_{k+1} (at most 4 N + 16 rounds or sweeps)."""
        limit = 4 * self.n + 16
        if order == 'best':
            for _ in range(limit):
                lower_c, lower_f = self.improving()
                by_pole = np.asarray(lower_c.any(axis=-1))
                score = np.where(by_pole[:, None], np.where(lower_c, self.gain_c, np.inf),
                                 np.where(lower_f, self.gain_f, np.inf))
                j = np.argmin(score, axis=-1)
                runs = np.nonzero(np.isfinite(score[np.arange(j.size), j]))[0]
                if not runs.size:
                    return
                self.flip(runs, j[runs])
            return
        for _ in range(limit):
            flipped = False
            for i in range(self.n):
                lower_c, lower_f = self.improving()
                runs = np.nonzero(lower_c[:, i] | lower_f[:, i])[0]
                if runs.size:
                    flipped = True
                    self.flip(runs, np.full(runs.size, i))
            if not flipped:
                return

    def rises(self) -> np.ndarray:
        """Return the runs whose string predicts a larger V than all mode 0 (pole first)."""
        tol_c = (self.n + 16) * _EPS * self.mag_c.sum(axis=-1)
        rising: np.ndarray = (self.total_c > tol_c) | ((np.abs(self.total_c) <= tol_c)
                                                       & (self.total_f > 0.0))
        return rising

    def g(self, period: float) -> np.ndarray:
        """Return (V_{k+1}(mode 1) - V_{k+1}(mode 0)) / T per robot, +-inf across the pole."""
        sign = np.where(self.sigma, -1.0, 1.0)
        tol_c = (self.n + 16) * _EPS * self.mag_c
        pole = np.abs(self.gain_c) > tol_c
        across = np.where(sign * self.gain_c > 0.0, np.inf, -np.inf)
        return np.where(pole, across, sign * self.gain_f / period)


def _numpy_search(stay: np.ndarray, move: np.ndarray, sign: np.ndarray,
                  tgt: np.ndarray | None, params: SwarmParams, rows: int, start: str,
                  order: str, monotone: bool) -> tuple[np.ndarray, np.ndarray]:
    """Search runs (B', N) with NumPy; return (sigma, g), each (B', N)."""
    nb, n = sign.shape
    if start == 'sign':
        search = _Search(stay, move, sign, tgt, params, rows, monotone)
        search.descend(order)
        redo = np.nonzero(search.rises())[0] if monotone else np.zeros(0, np.int64)
    else:
        search = None
        redo = np.arange(nb)
    if redo.size or search is None:
        zero = _Search(stay[redo], move[redo], np.zeros((redo.size, n), dtype=np.bool_),
                       None if tgt is None else tgt[redo], params, rows, False)
        zero.descend(order)
        if search is None:
            search = zero
        else:
            for name in ('sigma', 'gain_c', 'gain_f', 'mag_c', 'mag_f'):
                getattr(search, name)[redo] = getattr(zero, name)
    return search.sigma, search.g(params.T)


def predictive_law(poses: np.ndarray, params: SwarmParams,
                   target: np.ndarray | None = None, *, start: str = 'sign',
                   order: str = 'best', monotone: bool = True,
                   block: int | None = None, kernel: str = 'auto') -> LawResult:
    """Switching string that descends on the exact next-sample value of the CA CLF.

    See the module docstring for the search, the pole and the meaning of g.

    Args:
        poses: (N, 3) or (B, N, 3) poses [x, y, theta], m and rad.
        params: Robot parameters (T, integrator, v_*, d_bar, d_min).
        target: Optional target p_o, (2,) or (B, 2), m (adds eq. 24's tracking term).
        start: Initial string, one of STARTS.
        order: Flip order, one of ORDERS.
        monotone: Never choose a string that predicts a V above V_k (re-descend from
            all mode 0 where the descent from the sign string ends above it); False
            keeps the sign string's descent wherever it ends.
        block: Rows per block of the O(N^2) set-up, or None (see `laws.block_rows`).
        kernel: One of `laws.KERNELS`, chosen as for `laws.collision_avoidance_law`:
            'numpy' searches with NumPy; 'numba' (and 'tree') with the compiled search
            of `swarm_core.predictive_kernels`, which gives the NumPy search's string
            (runs whose decisions its rounding bounds cannot make certain are searched
            with NumPy) and g to rounding; 'auto' is 'numba' from N = laws.AUTO_MIN_N
            when numba is installed. The sign-rule start is clf_ca's string with the same
            kernel: with 'numba' the compiled search computes it on its own pairs
            (`predictive_kernels.sign_start`, the NumPy law's string bit for bit, V to
            rounding); 'tree' starts from the tree code's string.

    Returns:
        LawResult (g, sigma, v, v_dot, demoted all False); each run of a batch equals
        the run alone, bit for bit.

    Raises:
        SwarmClfError: For invalid poses, target, start, order, block or kernel.

    """
    if start not in STARTS:
        raise SwarmClfError('start', start, 'one of ' + ', '.join(STARTS))
    if order not in ORDERS:
        raise SwarmClfError('order', order, 'one of ' + ', '.join(ORDERS))
    p, e, tgt_full = _setup(poses, target)
    poses = validate_poses(poses)
    lead = poses.shape[:-2]
    n = poses.shape[-2]
    flat = poses.reshape(-1, n, 3)
    nb = flat.shape[0]
    rows = block_rows(nb, n, block)
    stay = np.ascontiguousarray(flat[..., :2])
    chosen = _select_kernel(kernel, stay[..., 0], stay[..., 1], params)
    tgt = None if tgt_full is None else np.broadcast_to(tgt_full, lead + (2,)).reshape(nb, 2)
    move = step_unchecked(flat, np.ones((nb, n), dtype=np.bool_), params)[..., :2]
    pairs = None
    if chosen != 'numba':
        law = collision_avoidance_law(poses, params, target, block=block, kernel=kernel)
        v = law.v
        sign = law.sigma.reshape(nb, n)
    else:
        from swarm_core.predictive_kernels import neighbours, sign_start

        # clf_ca's string and V as `laws.collision_avoidance_law` gives them (V to
        # rounding), on the pairs the search visits anyway.
        pairs = neighbours(stay, move, params.d_bar)
        h, vo, h_tol = _tracking(p, e, tgt_full, params.v_t1)
        flat_h = np.broadcast_to(h, lead + (n,)).reshape(nb, n)
        flat_tol = np.broadcast_to(h_tol, lead + (n,)).reshape(nb, n)
        sign, vpair = sign_start(stay, e.reshape(nb, n, 2), flat_h, flat_tol, pairs,
                                 d_bar=params.d_bar, d_min=params.d_min, v_t=params.v_t1)
        v = vpair.reshape(lead) + vo
    if chosen == 'numpy':
        sigma, g = _numpy_search(stay, move, sign, tgt, params, rows, start, order,
                                 monotone)
    else:
        from swarm_core.predictive_kernels import descend

        sigma, g, unsure, _ = descend(stay, move, sign, tgt, start=start, order=order,
                                      monotone=monotone, d_bar=params.d_bar,
                                      d_min=params.d_min, period=params.T,
                                      pairs=pairs)
        redo = np.flatnonzero(unsure)
        if redo.size:
            sigma[redo], g[redo] = _numpy_search(
                stay[redo], move[redo], sign[redo], None if tgt is None else tgt[redo],
                params, rows, start, order, monotone)
    return finish(g.reshape(lead + (n,)), v, sigma.reshape(lead + (n,)))
