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

"""The switched-CLF aggregation laws of the paper (eq. 8-25), in NumPy (and compiled).

Only positions enter V. Mode 0 does not move a robot's centre and mode 1 moves it with
velocity v_t e_i, where e_i = (cos theta_i, sin theta_i) and v_t = (v_r1 + v_l1) / 2
(negative with Table 1: mode 1 drives backwards). So V-dot is linear in the switching
string,

    V-dot = sum_i sigma_i g_i,   g_i = v_t (dV/dp_i) . e_i,

and the argmin of eq. 25 over all 2^N strings is the per-robot sign test of eq. 12:
sigma_i = 1 iff g_i < 0 (a tie g_i = 0 gives mode 0). No law ever enumerates strings.
A tie must survive rounding: each law bounds the rounding error of every g_i from the
magnitudes of its terms, and a g_i within that bound of 0 counts as 0, so coincident
robots (the O(N) centroid form gives -2e-17 for three robots at one point) and exactly
cancelling neighbours take mode 0.

Laws (each optionally plus the tracking term of a target p_o, eq. 14-16 and 24):

- plain aggregation, eq. 8-13: V = 1/2 sum_{i<k} d_ik^2 = N/2 sum_i |p_i - p_bar|^2, so
  g_i = v_t N (p_i - p_bar) . e_i, computed in O(N);
- collision avoidance, eq. 17-23: V = sum_{i<k} phi(d_ik) with
  phi(d) = (d - d_bar)^2 / 2 for d >= d_bar and (d - d_bar)^2 / (2 (d - d_min)^2) for
  d < d_bar (the weight W^alpha of eq. 21), so phi'(d) = d - d_bar, respectively
  (d - d_bar)(d_bar - d_min) / (d - d_min)^3, and
  g_i = v_t sum_k phi'(d_ik) / d_ik (p_i - p_k) . e_i. The weight of the pair (i, k)
  uses d_ik (eq. 23 misprints it as d_ij). O(N^2) time, evaluated in blocks of rows so
  that no N x N array is ever allocated for large N, or by the compiled kernel
  (`swarm_core.kernels`, numba, optional) with the same switching bits;
- tracking: V += 1/2 sum_i |p_i - p_o|^2, g_i += h_i = v_t (p_i - p_o) . e_i.

V is C^1 at d = d_bar (phi = phi' = 0 on both sides). It has a pole at d = d_min; the
barrier only repels while d > d_min (for d < d_min the paper's weight attracts), so the
law relies on pairs never jumping below d_min within one period, which the collision
shield (`swarm_core.shield`) enforces. A pair at exactly d_min adds -inf times the sign
of (p_i - p_k) . v_t e_i to g_i, whatever the pair's orientation: mode 1 only for a
robot whose move takes it away from every such pair (0 when the move is perpendicular,
NaN, i.e. mode 0, when the pairs disagree).

Units: positions in m, V in m^2 (the barrier branch of the collision-avoidance V is
dimensionless, as the paper's W^alpha makes it), g and V-dot in V's unit per second.
"""

from __future__ import annotations

import importlib.util
from typing import Iterator, NamedTuple

import numpy as np
from swarm_core.params import SwarmClfError, SwarmParams, validate_poses, validate_target

__all__ = [
    'AUTO_MIN_N',
    'BLOCK_ELEMENTS',
    'KERNELS',
    'KINDS',
    'LawResult',
    'block_rows',
    'collision_avoidance_law',
    'finish',
    'lyapunov',
    'pair_potential',
    'plain_law',
    'row_blocks',
    'sign_rule',
]

#: Kinds of V accepted by `lyapunov` (the CLF strategies of `strategies.STRATEGIES`).
KINDS = ('clf', 'clf_ca', 'clf_track')

#: Target number of elements of one block of pair temporaries (B x rows x N): 2**18
#: float64 values are 2 MiB, and a block holds about ten such arrays.
BLOCK_ELEMENTS = 2 ** 18

#: Kernels of `collision_avoidance_law`: 'auto', the NumPy reference, the compiled exact
#: kernel and the O(N log N) tree code.
KERNELS = ('auto', 'numpy', 'numba', 'tree')

#: 'auto' uses the compiled kernel from this N on (scripts/bench_kernels.py measures the
#: break-even point; below it the NumPy kernel is as fast and needs no numba).
AUTO_MIN_N = 64


class LawResult(NamedTuple):
    """Outcome of a switching law at one state.

    Attributes:
        g: Coefficients g_i of sigma_i in V-dot, float64 (N,) or (B, N).
        sigma: Switching string, bool (N,) or (B, N); True = mode 1.
        v: Value of the CLF V, float (or (B,) array for a batch).
        v_dot: V-dot = sum_i sigma_i g_i <= 0, float (or (B,) array).
        demoted: bool like sigma: robots the collision shield turned to mode 0 (all
            False when no shield was applied).

    """

    g: np.ndarray
    sigma: np.ndarray
    v: float | np.ndarray
    v_dot: float | np.ndarray
    demoted: np.ndarray | None = None


def sign_rule(g: np.ndarray, tolerance: np.ndarray | float = 0.0) -> np.ndarray:
    """Switching string of eq. 12: mode 1 iff g_i < 0 (g_i >= 0 or NaN gives mode 0).

    A g_i within `tolerance` (the bound of its rounding error) of 0 is a tie: mode 0.

    Because V-dot = sum_i sigma_i g_i is linear in sigma, this is the argmin of eq. 25
    over all 2^N strings (unique up to robots with g_i = 0, which take mode 0).

    Args:
        g: Coefficients g_i, any shape.
        tolerance: Non-negative bound(s) of the rounding error of g, broadcast to g.

    Returns:
        bool array of the shape of g.

    """
    return np.asarray(g) < -np.asarray(tolerance)


#: Machine epsilon: the rounding bounds of g are multiples of it times the magnitude of
#: the terms of g_i.
_EPS = float(np.finfo(np.float64).eps)


def finish(g: np.ndarray, v: np.ndarray | float, sigma: np.ndarray,
           demoted: np.ndarray | None = None) -> LawResult:
    """Package a LawResult with V-dot = sum_i sigma_i g_i (scalars for a single run)."""
    v_dot = np.where(sigma, g, 0.0).sum(axis=-1)
    if demoted is None:
        demoted = np.zeros(np.shape(sigma), dtype=np.bool_)
    if np.ndim(v) == 0:
        return LawResult(g, sigma, float(v), float(v_dot), demoted)
    return LawResult(g, sigma, v, v_dot, demoted)


def _tracking(p: np.ndarray, e: np.ndarray, target: np.ndarray | None,
              v_t: float) -> tuple[np.ndarray | float, np.ndarray | float,
                                   np.ndarray | float]:
    """Tracking terms h (..., N), 1/2 sum |p_i - p_o|^2 (...) and h's rounding bound."""
    if target is None:
        return 0.0, 0.0, 0.0
    q = p - target[..., None, :]
    h = v_t * (q[..., 0] * e[..., 0] + q[..., 1] * e[..., 1])
    size = np.abs(p).sum(axis=-1) + np.abs(target[..., None, :]).sum(axis=-1)
    return h, 0.5 * (q[..., 0] ** 2 + q[..., 1] ** 2).sum(axis=-1), \
        8.0 * _EPS * abs(v_t) * size


def _setup(poses: object, target: object | None) -> tuple[np.ndarray, np.ndarray,
                                                          np.ndarray | None]:
    """Validate inputs and return positions (..., N, 2), headings (..., N, 2), target."""
    poses = validate_poses(poses)
    tgt = None if target is None else validate_target(target, poses.shape[:-2])
    theta = poses[..., 2]
    e = np.stack((np.cos(theta), np.sin(theta)), axis=-1)
    return poses[..., :2], e, tgt


def plain_law(poses: np.ndarray, params: SwarmParams,
              target: np.ndarray | None = None) -> LawResult:
    """Plain aggregation law, eq. 8-13 (and eq. 14-16 with a target), in O(N).

    V = 1/2 sum_{i<k} d_ik^2 (+ 1/2 sum_i |p_i - p_o|^2) and
    g_i = v_t N (p_i - p_bar) . e_i (+ v_t (p_i - p_o) . e_i).

    Args:
        poses: (N, 3) or (B, N, 3) poses [x, y, theta], m and rad.
        params: Robot parameters (uses v_t1).
        target: Optional target p_o, (2,) or (B, 2), m.

    Returns:
        LawResult; V in m^2, g and V-dot in m^2/s.

    Raises:
        SwarmClfError: For invalid poses or target.

    """
    p, e, tgt = _setup(poses, target)
    n = p.shape[-2]
    v_t = params.v_t1
    dx = p[..., 0] - p[..., 0].mean(axis=-1, keepdims=True)
    dy = p[..., 1] - p[..., 1].mean(axis=-1, keepdims=True)
    g = (v_t * n) * (dx * e[..., 0] + dy * e[..., 1])
    v = 0.5 * n * (dx * dx + dy * dy).sum(axis=-1)
    h, vo, h_tol = _tracking(p, e, tgt, v_t)
    # dx carries the rounding of p_i and of the mean (at most about N eps max |p|).
    size = np.abs(p).sum(axis=-1) + n * np.abs(p).max(axis=-2).sum(axis=-1)[..., None]
    tol = 8.0 * _EPS * abs(v_t) * n * size + h_tol
    g = g + h
    return finish(g, v + vo, sign_rule(g, tol))


def pair_potential(d: np.ndarray, params: SwarmParams) -> tuple[np.ndarray, np.ndarray]:
    """Pair term phi(d) of the collision-avoidance CLF (eq. 19-21) and its derivative.

    phi(d) = (d - d_bar)^2 / 2 for d >= d_bar, (d - d_bar)^2 / (2 (d - d_min)^2) for
    d < d_bar; phi'(d) = d - d_bar, respectively (d - d_bar)(d_bar - d_min) / (d - d_min)^3.

    Args:
        d: Distances, m, any shape (d = d_min gives inf or NaN).
        params: Parameters (d_bar, d_min).

    Returns:
        (phi, dphi) arrays of the shape of d.

    """
    d = np.asarray(d, dtype=np.float64)
    d_bar, d_min = params.d_bar, params.d_min
    far = d >= d_bar
    e = d - d_bar
    with np.errstate(divide='ignore', invalid='ignore'):
        w = 1.0 / (d - d_min)
        ew = e * w
        phi = np.where(far, 0.5 * e * e, 0.5 * ew * ew)
        dphi = np.where(far, e, (d_bar - d_min) * ew * w * w)
    return phi, dphi


def row_blocks(n: int, rows: int) -> Iterator[tuple[int, int]]:
    """Yield (start, stop) of consecutive blocks of `rows` rows covering range(n).

    Args:
        n: Number of rows.
        rows: Rows per block, >= 1.

    Yields:
        (start, stop) pairs with stop - start <= rows.

    """
    for start in range(0, n, rows):
        yield start, min(n, start + rows)


def block_rows(batch: int, n: int, block: int | None) -> int:
    """Rows per block so that a (batch, rows, n) temporary has ~BLOCK_ELEMENTS entries.

    Args:
        batch: Number of runs B (1 for a single run).
        n: Number of robots N.
        block: Explicit rows per block, or None for the automatic choice.

    Returns:
        Rows per block, between 1 and n.

    Raises:
        SwarmClfError: For an explicit block < 1.

    """
    if block is None:
        return max(1, min(n, BLOCK_ELEMENTS // max(1, batch * n)))
    if isinstance(block, bool) or not isinstance(block, (int, np.integer)) or block < 1:
        raise SwarmClfError('block', block, 'an integer >= 1 (rows per block) or None')
    return int(min(block, n))


def _numpy_row_sums(px: np.ndarray, py: np.ndarray, ex: np.ndarray, ey: np.ndarray,
                    params: SwarmParams, rows: int) -> tuple[np.ndarray, ...]:
    """Row sums gx, gy, size, vrow, pole (each (B, N)) by blocks of `rows` rows, NumPy."""
    nb, n = px.shape
    gx = np.empty((nb, n))
    gy = np.empty((nb, n))
    size = np.empty((nb, n))
    pole = np.zeros((nb, n))
    vrow = np.empty((nb, n))
    v_t = params.v_t1
    for start, stop in row_blocks(n, rows):
        dx = px[:, start:stop, None] - px[:, None, :]
        dy = py[:, start:stop, None] - py[:, None, :]
        d = np.hypot(dx, dy)
        phi, dphi = pair_potential(d, params)
        with np.errstate(divide='ignore', invalid='ignore'):
            coef = dphi / d
        # A robot's own entry, and coincident robots (no direction between them), add 0.
        coef[d == 0.0] = 0.0
        infinite = np.isinf(coef)
        if infinite.any():
            # At the pole, only the sign of the projection on the move counts (see the
            # module docstring); summing coef dx and coef dy would depend on orientation.
            along = v_t * (dx * ex[:, start:stop, None] + dy * ey[:, start:stop, None])
            with np.errstate(invalid='ignore'):
                term = np.where(infinite, np.where(along == 0.0, 0.0, -np.inf * along),
                                0.0)
                pole[:, start:stop] = term.sum(axis=-1)  # +inf - inf: NaN, mode 0
            coef[infinite] = 0.0
        own = np.arange(start, stop)
        phi[:, own - start, own] = 0.0
        gx[:, start:stop] = (coef * dx).sum(axis=-1)
        gy[:, start:stop] = (coef * dy).sum(axis=-1)
        size[:, start:stop] = (np.abs(coef) * (np.abs(dx) + np.abs(dy))).sum(axis=-1)
        vrow[:, start:stop] = phi.sum(axis=-1)
    return gx, gy, size, vrow, pole


def _select_kernel(kernel: object, px: np.ndarray, py: np.ndarray,
                   params: SwarmParams) -> str:
    """Return the kernel that evaluates the collision-avoidance law for these positions."""
    if not isinstance(kernel, str) or kernel not in KERNELS:
        raise SwarmClfError('kernel', kernel, 'one of ' + ', '.join(KERNELS))
    if kernel == 'numpy' or (kernel == 'auto' and px.shape[-1] < AUTO_MIN_N):
        return 'numpy'
    if importlib.util.find_spec('numba') is None:
        if kernel == 'auto':
            return 'numpy'
        raise SwarmClfError('kernel', kernel,
                            "'numpy' or 'auto' (numba is not installed, and kernel "
                            f"'{kernel}' needs it)")
    from swarm_core import kernels
    # Runs spread over more than GRID_MAX_CELLS cells of d_bar (1.6e7 m with Table 1)
    # exceed the compiled kernels' integer cell keys; NumPy evaluates them.
    if not kernels.supported(px, py, params.d_bar):
        return 'numpy'
    return 'numba' if kernel == 'auto' else kernel


def collision_avoidance_law(poses: np.ndarray, params: SwarmParams,
                            target: np.ndarray | None = None, *,
                            block: int | None = None, kernel: str = 'auto') -> LawResult:
    """Collision-avoidance law, eq. 17-23 (and eq. 24 with a target).

    V = sum_{i<k} phi(d_ik) (+ 1/2 sum_i |p_i - p_o|^2), see `pair_potential`, and
    g_i = v_t sum_{k != i} phi'(d_ik) / d_ik (p_i - p_k) . e_i (+ v_t (p_i - p_o) . e_i).

    Kernels (`KERNELS`):

    - 'numpy': O(N^2) time; pairs are evaluated in blocks of rows, so temporaries hold
      about max(BLOCK_ELEMENTS, B N) values and never B x N x N for large N. The result
      does not depend on the block size, bit for bit (each row is reduced on its own).
    - 'numba': the same O(N^2) law compiled (`swarm_core.kernels`), parallel over rows.
      The switching string is the NumPy kernel's bit for bit; g and V agree with it to
      rounding (a few eps of the size of the terms), and g exactly on every robot whose
      bit is close to a tie. Needs numba.
    - 'tree': O(N log N), approximate (`swarm_core.treecode`): the d >= d_bar branch by
      the centroid and a multipole expansion of the sum of unit vectors, the d < d_bar
      branch and the pole exactly. Needs numba. Its error is measured by
      scripts/bench_kernels.py; ties are ties of its own g.
    - 'auto': 'numba' from N = AUTO_MIN_N on when numba is installed, else 'numpy'.

    Args:
        poses: (N, 3) or (B, N, 3) poses [x, y, theta], m and rad.
        params: Robot parameters (v_t1, d_bar, d_min).
        target: Optional target p_o, (2,) or (B, 2), m.
        block: Rows per block of the 'numpy' kernel, or None to choose it from
            BLOCK_ELEMENTS.
        kernel: One of KERNELS.

    Returns:
        LawResult. Coincident robots add nothing to each other's g; a pair at exactly
        d_min gives an infinite V and the g described in the module docstring.

    Raises:
        SwarmClfError: For invalid poses, target, block or kernel, or kernel 'numba' or
            'tree' without numba.

    """
    p, e, tgt = _setup(poses, target)
    batch_shape = p.shape[:-2]
    n = p.shape[-2]
    px = p[..., 0].reshape(-1, n)
    py = p[..., 1].reshape(-1, n)
    ex = e[..., 0].reshape(-1, n)
    ey = e[..., 1].reshape(-1, n)
    rows = block_rows(px.shape[0], n, block)
    v_t = params.v_t1
    h, vo, h_tol = _tracking(p, e, tgt, v_t)
    extra_tol: float | np.ndarray = 0.0
    chosen = _select_kernel(kernel, px, py, params)
    if chosen == 'numpy':
        gx, gy, size, vrow, pole = _numpy_row_sums(px, py, ex, ey, params, rows)
    else:
        flat_h = np.broadcast_to(h, batch_shape + (n,)).reshape(-1, n)
        flat_tol = np.broadcast_to(h_tol, batch_shape + (n,)).reshape(-1, n)
        if chosen == 'numba':
            from swarm_core.kernels import row_sums
            sums = row_sums(px, py, ex, ey, flat_h, flat_tol, params.d_bar, params.d_min,
                            v_t)
        else:
            from swarm_core.treecode import tree_row_sums
            sums, tree_tol = tree_row_sums(px, py, ex, ey, params.d_bar, params.d_min, v_t)
            extra_tol = tree_tol.reshape(batch_shape + (n,))
        gx, gy, size, vrow, pole = (a.reshape(-1, n) for a in sums)
    g = (v_t * (gx * ex + gy * ey) + pole).reshape(batch_shape + (n,))
    tol = ((n + 16) * _EPS * abs(v_t) * size).reshape(batch_shape + (n,)) + extra_tol
    v = (0.5 * vrow.sum(axis=-1)).reshape(batch_shape)
    g = g + h
    return finish(g, v + vo, sign_rule(g, tol + h_tol))


def lyapunov(poses: np.ndarray, params: SwarmParams, kind: str,
             target: np.ndarray | None = None) -> float | np.ndarray:
    """Value of the CLF V of a law (for finite-difference checks and plots).

    Args:
        poses: (N, 3) or (B, N, 3) poses, m and rad.
        params: Robot parameters.
        kind: 'clf' (eq. 8, + eq. 14 with a target), 'clf_ca' (eq. 19, + eq. 24 with a
            target) or 'clf_track' (eq. 24; target required).
        target: Target p_o, (2,) or (B, 2), m.

    Returns:
        V, float (or (B,) array).

    Raises:
        SwarmClfError: For an unknown kind, a missing target, or invalid inputs.

    """
    if kind == 'clf':
        return plain_law(poses, params, target).v
    if kind in ('clf_ca', 'clf_track'):
        if kind == 'clf_track' and target is None:
            raise SwarmClfError('target', None, "a point [x, y] (m) for kind 'clf_track'")
        return collision_avoidance_law(poses, params, target).v
    raise SwarmClfError('kind', kind, 'one of ' + ', '.join(KINDS))
