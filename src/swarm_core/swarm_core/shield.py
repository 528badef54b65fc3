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

"""The collision shield: demote robots to mode 0 until no pair comes too close (pure).

The laws are continuous-time; sampled at T a robot can cross the barrier of eq. 18
within one period. The next period's motion of every robot is known exactly, though:
mode 0 keeps the centre, and mode 1 follows a known arc (a straight segment with forward
Euler, or when omega1 = 0). For a candidate string the shield computes, for every pair
that could come close, the smallest centre distance over the whole period along those
swept paths (not only at the end points), in closed form:

- both robots on arcs of the same angular speed omega: their relative position is
  c + rho w(psi0 + omega tau), with w(psi) = (cos psi, sin psi), a point on a circle;
  one robot on an arc and the other still: the same form;
- straight segments (Euler, omega1 = 0): c + s dm, s in [0, 1]; a nearly straight arc
  is taken as its chord less its sagitta, a lower bound.

A pair is unsafe when that distance falls below its threshold, min(d_safe, d0) (d0 the
distance now): pairs at least d_safe apart must stay so, and a pair already closer must
not come closer. Static robots never make a pair unsafe, so demoting robots to mode 0
always ends with a safe string (all mode 0 moves no centre).

Which robots are demoted: one per run and round, until the string is safe: among the
movers of the unsafe pairs, the one in the most unsafe pairs (a greedy vertex cover),
ties going to the largest priority (for the CLF laws g_i, i.e. the move that lowers V
least), then to the lowest index. A pair with one mover forces that mover out.

The cost does not grow with the demotions: a pair's swept distance depends only on its
own two robots' modes, so each candidate pair's distance is computed once for each state
the demotions can reach (both move, either alone), and only where a rigorous lower bound
does not clear the threshold (`shield_kernels.swept_uncertain`); the rule then runs on the counts
of unsafe pairs (`shield_kernels.demote_greedy`), giving the strings and round counts of the
round-by-round rescan (tested against it in test_shield_reference.py).

Obstacles (e.g. the last pose of a robot that stopped reporting) are still points that
robots must keep d_safe plus a margin away from.

A rectangle (`Bounds`, e.g. the Robotarium arena less the robot radius) keeps every centre
inside: a mover whose swept path over the period would leave it is demoted, whatever the
other robots do (the extreme x and y of an arc, `swept_extent`, are in closed form too).
A robot already outside may not move further out. These demotions come first; the pair
rounds follow on what is left.

A collision disc that is not at the axle (`OffsetCollider`: the GRITSbot's, as the
Robotarium's simulator V2 checks it, sits ahead of the axle along the heading) is kept
through its axle: the collider is at the fixed distance `offset` from the axle centre
whatever the heading, so by the triangle inequality two colliders are at least the axle
distance less 2 offset apart, at every instant of the swept paths. The shield keeps the
axles `OffsetCollider.axle_distance` (clearance + 2 offset) apart, and so the colliders
`clearance` apart; mode 0 still moves no axle, so it stays the safe fallback (an exact
collider distance would not: turning on the spot swings the collider on a circle of
radius offset about the axle). Each collider stays inside the rectangle less its margin
when the axle keeps `offset` further in.

The guarantee assumes that the plant follows the model within one period: the shield is
exact for the model's motion, not for wheel slip, latency or a pose error.

A robust margin (`shield(..., margin=e)`) is a bound e [m] on each robot's position error
over a period: how far its true centre may be, at any instant of the period, from the
model's path from its measured pose (a plant's model mismatch per period, plus latency
times the largest speed, plus the noise bound; e.g. mujoco_plant's
`declared_pose_error`). Two robots' errors add up, so a pair's threshold is
min(safety + 2 e, d0) and the rectangle's margin grows by e: a pair measured at least
safety + 2 e apart keeps at least `safety` apart in truth over the period, and a centre
that stays e inside the rectangle's margin in the model stays inside it in truth. What it
cannot hold: an error beyond e (unbounded noise, latency beyond the declared, a
collision), and a pair already measured closer than safety + 2 e, which the shield only
keeps from coming closer in the model, so that in truth it may lose up to 2 e per period
(mode 0 itself is only exact for the model).
"""

from __future__ import annotations

import importlib.util
import math
from typing import NamedTuple, Sequence

import numpy as np
from scipy.spatial import cKDTree
from swarm_core.dynamics import step_unchecked
from swarm_core.metrics import pair_indices
from swarm_core.params import SwarmClfError, SwarmParams

__all__ = ['Bounds', 'DENSE_MAX_N', 'OffsetCollider', 'STRAIGHT_RADIUS', 'ShieldResult',
           'TOLERANCE', 'collider_centres', 'shield', 'swept_extent', 'swept_min_distance',
           'validate_bounds', 'validate_margin']

#: Up to this N every pair is a candidate (dense); above, candidates come from a KD-tree.
DENSE_MAX_N = 64

#: A pair is unsafe when its swept distance is below its threshold by more than this [m]
#: (rounding of the closed forms; a robot's step is 5.6e-3 m with Table 1).
TOLERANCE = 1e-12

#: Margin [m] by which a pair's lower bound of its swept distance must clear its threshold
#: for the shield to skip the exact distance (`shield_kernels.swept_uncertain`).
SHORTCUT_SLACK = 1e-9

#: Above this turning radius [m] an arc is handled as its chord less its sagitta: the arc
#: form subtracts quantities of the radius's size, so it would lose about radius * 1e-16
#: m (1e-13 m here, under TOLERANCE), and the sagitta is then below 1e-8 m per step.
STRAIGHT_RADIUS = 1e3


class ShieldResult(NamedTuple):
    """Outcome of the shield.

    Attributes:
        sigma: bool (N,) or (B, N): the safe string.
        demoted: bool like sigma: robots the shield turned from mode 1 to mode 0.
        rounds: Number of demotion rounds taken (0: the candidate string was safe; the
            rectangle's demotions count as one).

    """

    sigma: np.ndarray
    demoted: np.ndarray
    rounds: int


class Bounds(NamedTuple):
    """A rectangle every robot centre must stay in, m.

    Attributes:
        xmin: Left edge.
        xmax: Right edge.
        ymin: Bottom edge.
        ymax: Top edge.
        margin: Distance the centres keep from every edge (e.g. the robot radius r, so
            that bodies stay inside too).

    """

    xmin: float
    xmax: float
    ymin: float
    ymax: float
    margin: float = 0.0

    @property
    def inner(self) -> tuple[float, float, float, float]:
        """Return the rectangle the centres keep to: (xmin, xmax, ymin, ymax) less margin."""
        m = self.margin
        return self.xmin + m, self.xmax - m, self.ymin + m, self.ymax - m


class OffsetCollider(NamedTuple):
    """A collision disc at a fixed offset ahead of the axle centre, along the heading.

    Attributes:
        offset: Distance of the disc's centre ahead of the axle centre, m (>= 0).
        diameter: The disc's diameter, m: two colliders closer than this collide.
        clearance: Distance the shield keeps between two colliders, m (>= diameter; None
            means the diameter).

    """

    offset: float
    diameter: float
    clearance: float | None = None

    @property
    def keep(self) -> float:
        """Return the distance kept between colliders: clearance, or the diameter."""
        return self.diameter if self.clearance is None else float(self.clearance)

    @property
    def axle_distance(self) -> float:
        """Return the axle distance that keeps two colliders `keep` apart: keep + 2 offset."""
        return self.keep + 2.0 * abs(self.offset)

    def validated(self) -> OffsetCollider:
        """Return self with floats, or raise SwarmClfError for a negative or bad field."""
        offset, diameter = float(self.offset), float(self.diameter)
        keep = diameter if self.clearance is None else float(self.clearance)
        if not (math.isfinite(offset) and offset >= 0.0):
            raise SwarmClfError('collider offset', self.offset, '0 <= offset < inf (m)')
        if not (math.isfinite(diameter) and diameter > 0.0):
            raise SwarmClfError('collider diameter', self.diameter, '0 < diameter < inf (m)')
        if not (math.isfinite(keep) and keep >= diameter):
            raise SwarmClfError('collider clearance', self.clearance,
                                f'diameter={diameter!r} <= clearance < inf (m)')
        return OffsetCollider(offset, diameter, keep)


def collider_centres(poses: np.ndarray, collider: OffsetCollider) -> np.ndarray:
    """Return the colliders' centres, (..., 2): [x, y] + offset [cos theta, sin theta], m."""
    poses = np.asarray(poses, dtype=np.float64)
    th = poses[..., 2]
    out: np.ndarray = poses[..., :2] + collider.offset * np.stack([np.cos(th), np.sin(th)],
                                                                  axis=-1)
    return out


def validate_bounds(bounds: Bounds | Sequence[float]) -> Bounds:
    """Return `bounds` as a checked `Bounds`.

    Args:
        bounds: A `Bounds`, or (xmin, xmax, ymin, ymax) or (xmin, xmax, ymin, ymax,
            margin), m.

    Returns:
        The rectangle, as floats.

    Raises:
        SwarmClfError: Not 4 or 5 finite numbers, a negative margin, or a rectangle
            that the margin leaves empty.

    """
    try:
        values = [float(v) for v in bounds]
    except (TypeError, ValueError):
        raise SwarmClfError('bounds', bounds, '(xmin, xmax, ymin, ymax[, margin]) in m') from None
    if len(values) not in (4, 5) or not all(math.isfinite(v) for v in values):
        raise SwarmClfError('bounds', bounds, '4 or 5 finite numbers (xmin, xmax, ymin, '
                            'ymax[, margin]) in m')
    out = Bounds(*values)
    if out.margin < 0.0:
        raise SwarmClfError('bounds margin', out.margin, '0 <= margin (m)')
    xlo, xhi, ylo, yhi = out.inner
    if not (xlo <= xhi and ylo <= yhi):
        raise SwarmClfError('bounds', bounds, 'xmin + margin <= xmax - margin and ymin + '
                            'margin <= ymax - margin (m)')
    return out


def validate_margin(margin: float) -> float:
    """Return the robust margin `margin` [m] as a float, or raise SwarmClfError.

    Raises:
        SwarmClfError: Not a finite number >= 0.

    """
    try:
        value = float(margin)
    except (TypeError, ValueError):
        raise SwarmClfError('shield margin', margin, '0 <= margin < inf (m)') from None
    if not (math.isfinite(value) and value >= 0.0):
        raise SwarmClfError('shield margin', margin, '0 <= margin < inf (m)')
    return value


def swept_extent(start: np.ndarray, end: np.ndarray, moving: np.ndarray,
                 params: SwarmParams) -> np.ndarray:
    """Smallest and largest x and y of each robot's centre over one period.

    Args:
        start: (M, 3) poses at the start of the period, m and rad.
        end: (M, 3) poses at its end, `step_unchecked(start, moving)`.
        moving: bool (M,): mode 1 (mode 0 keeps the centre).
        params: Robot parameters (v_t1, omega1, T, integrator).

    Returns:
        float64 (M, 4): [x_lo, x_hi, y_lo, y_hi] over tau in [0, T], m. Exact for arcs
        and straight segments; a nearly straight arc (radius > STRAIGHT_RADIUS) is its
        chord grown by its sagitta on every side.

    """
    out = np.column_stack([np.minimum(start[:, 0], end[:, 0]),
                           np.maximum(start[:, 0], end[:, 0]),
                           np.minimum(start[:, 1], end[:, 1]),
                           np.maximum(start[:, 1], end[:, 1])])
    if not moving.any():
        return out
    omega, v_t, period = params.omega1, params.v_t1, params.T
    radius = v_t / omega if omega != 0.0 else np.inf
    if params.integrator == 'euler' or abs(radius) > STRAIGHT_RADIUS:
        # A straight segment has its extremes at its ends; a nearly straight arc stays
        # within its sagitta of its chord.
        if params.integrator == 'exact' and omega != 0.0:
            sagitta = abs(v_t * period) * abs(omega * period) / 8.0
            out += np.where(moving, sagitta, 0.0)[:, None] * np.array([-1.0, 1.0, -1.0, 1.0])
        return out
    # Arc: x = x0 + R (sin(phi) - sin(th)), y = y0 - R (cos(phi) - cos(th)), with phi
    # from th to th + omega T. Inside that range, sin and cos reach +-1 where phi is a
    # multiple of pi / 2.
    x0, y0, th = start[:, 0], start[:, 1], start[:, 2]
    lo = np.minimum(th, th + omega * period)
    hi = np.maximum(th, th + omega * period)
    two_pi = 2.0 * np.pi

    def reaches(angle: float) -> np.ndarray:
        hit: np.ndarray = moving & (angle + two_pi * np.ceil((lo - angle) / two_pi) <= hi)
        return hit

    sin_th, cos_th = np.sin(th), np.cos(th)
    for angle, col, value in ((0.5 * np.pi, 0, x0 + radius * (1.0 - sin_th)),
                              (-0.5 * np.pi, 0, x0 + radius * (-1.0 - sin_th)),
                              (0.0, 2, y0 - radius * (1.0 - cos_th)),
                              (np.pi, 2, y0 - radius * (-1.0 - cos_th))):
        hit = reaches(angle)
        out[:, col] = np.where(hit, np.minimum(out[:, col], value), out[:, col])
        out[:, col + 1] = np.where(hit, np.maximum(out[:, col + 1], value), out[:, col + 1])
    return out


def _leaving(poses: np.ndarray, moving: np.ndarray, params: SwarmParams,
             bounds: Bounds) -> np.ndarray:
    """Movers (bool, like `moving`) whose swept path leaves `bounds` or goes further out."""
    end = step_unchecked(poses, moving, params)
    ext = swept_extent(poses, end, moving, params)
    xlo, xhi, ylo, yhi = bounds.inner
    x, y = poses[:, 0], poses[:, 1]
    leaving: np.ndarray = moving & ((ext[:, 0] < np.minimum(xlo, x) - TOLERANCE)
                                    | (ext[:, 1] > np.maximum(xhi, x) + TOLERANCE)
                                    | (ext[:, 2] < np.minimum(ylo, y) - TOLERANCE)
                                    | (ext[:, 3] > np.maximum(yhi, y) + TOLERANCE))
    return leaving


def swept_min_distance(start: np.ndarray, end: np.ndarray, moving: np.ndarray,
                       i: np.ndarray, j: np.ndarray, params: SwarmParams) -> np.ndarray:
    """Smallest centre distance of pairs (i, j) over one period, along the swept paths.

    Args:
        start: (M_robots, 3) poses at the start of the period (one flat run or a batch
            flattened to robots), m and rad.
        end: (M_robots, 3) poses at its end, `step_unchecked(start, moving)`.
        moving: bool (M_robots,): mode 1.
        i: int (P,) first robot of each pair (flat index).
        j: int (P,) second robot of each pair.
        params: Robot parameters (v_t1, omega1, T, integrator).

    Returns:
        float64 (P,): min over tau in [0, T] of |p_i(tau) - p_j(tau)|, m.

    """
    d0 = np.hypot(start[i, 0] - start[j, 0], start[i, 1] - start[j, 1])
    d1 = np.hypot(end[i, 0] - end[j, 0], end[i, 1] - end[j, 1])
    out: np.ndarray = np.minimum(d0, d1)
    mi, mj = moving[i], moving[j]
    some = mi | mj
    if not some.any():
        return out
    omega, v_t, period = params.omega1, params.v_t1, params.T
    dx = start[i, 0] - start[j, 0]
    dy = start[i, 1] - start[j, 1]
    radius = v_t / omega if omega != 0.0 else np.inf
    if params.integrator == 'euler' or abs(radius) > STRAIGHT_RADIUS:
        # Straight segments from start to end: r(s) = dp + s (move_i - move_j), s in
        # [0, 1]. Exact for Euler and for omega1 = 0; a nearly straight arc (whose radius
        # would cost the arc form its precision) stays within its sagitta of its chord,
        # which is subtracted once per moving robot, so the result stays a lower bound.
        mx = (end[i, 0] - start[i, 0]) - (end[j, 0] - start[j, 0])
        my = (end[i, 1] - start[i, 1]) - (end[j, 1] - start[j, 1])
        length2 = mx * mx + my * my
        with np.errstate(divide='ignore', invalid='ignore'):
            frac = np.clip(-(dx * mx + dy * my) / length2, 0.0, 1.0)
        frac = np.where(length2 > 0.0, frac, 0.0)
        inner = np.hypot(dx + frac * mx, dy + frac * my)
        if params.integrator == 'exact' and omega != 0.0:
            sagitta = abs(v_t * period) * abs(omega * period) / 8.0
            inner = inner - sagitta * (mi.astype(float) + mj.astype(float))
        closest: np.ndarray = np.minimum(out, np.where(some, inner, out))
        return closest
    # Arcs of radius R = v / omega, written with u(phi) = (sin phi, -cos phi) =
    # w(phi - pi / 2): p(tau) = p0 + R (u(th + omega tau) - u(th)).
    ti, tj = start[i, 2], start[j, 2]
    both = mi & mj
    ui_x, ui_y = np.sin(ti), -np.cos(ti)
    uj_x, uj_y = np.sin(tj), -np.cos(tj)
    cx = dx - radius * (np.where(mi, ui_x, 0.0) - np.where(mj, uj_x, 0.0))
    cy = dy - radius * (np.where(mi, ui_y, 0.0) - np.where(mj, uj_y, 0.0))
    # Both move: R (u(a) - u(b)) = 2 R sin((a - b) / 2) w((a + b) / 2).
    rho = np.where(both, 2.0 * radius * np.sin(0.5 * (ti - tj)),
                   np.where(mi, radius, -radius))
    psi0 = np.where(both, 0.5 * (ti + tj), np.where(mi, ti, tj) - 0.5 * np.pi)
    # |c + rho w(psi)| is smallest where rho w(psi) points against c.
    sign = np.where(rho >= 0.0, 1.0, -1.0)
    psi_star = np.arctan2(-sign * cy, -sign * cx)
    two_pi = 2.0 * np.pi
    if omega > 0.0:
        tau = np.mod(psi_star - psi0, two_pi) / omega
    else:
        tau = np.mod(psi0 - psi_star, two_pi) / -omega
    interior = some & (tau <= period) & (rho != 0.0)
    inner = np.abs(np.hypot(cx, cy) - np.abs(rho))
    closest_arc: np.ndarray = np.where(interior, np.minimum(out, inner), out)
    return closest_arc


def _grid_ok(points: np.ndarray, radius: float) -> bool:
    """Whether the compiled cell grid can list these points' pairs (numba, sane extent)."""
    if importlib.util.find_spec('numba') is None or not np.isfinite(points[:, :2]).all():
        return False
    extent = float(np.ptp(points[:, :2], axis=0).max())
    return radius > 0.0 and extent / radius < 1e8


def _candidates(points: np.ndarray, run: np.ndarray, radius: float,
                n: int) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (i < j, flat indices) of one run closer than `radius` at the start."""
    if n <= DENSE_MAX_N:
        a, b = pair_indices(n)
        runs = points.shape[0] // n
        i = (np.arange(runs)[:, None] * n + a[None, :]).ravel()
        j = (np.arange(runs)[:, None] * n + b[None, :]).ravel()
        near = np.hypot(points[i, 0] - points[j, 0], points[i, 1] - points[j, 1]) < radius
        return i[near], j[near]
    if points.shape[0] == n and _grid_ok(points, radius):
        # One run: the compiled cell grid. Its pairs are those of the KD-tree up to the
        # rounding of d^2 at `radius` itself, where no pair can be unsafe (a pair at
        # least safety + 2 reach apart stays safety apart): the same demotions.
        from swarm_core.shield_kernels import grid_pairs
        return grid_pairs(points[:, 0], points[:, 1], radius * (1.0 + 1e-9))
    # Runs side by side in x, far enough apart that no pair spans two runs.
    span = float(np.ptp(points[:, 0])) + 2.0 * radius + 1.0
    shifted = np.column_stack([points[:, 0] + run * span, points[:, 1]])
    pairs = cKDTree(shifted).query_pairs(radius, output_type='ndarray')
    if pairs.size == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    return pairs[:, 0].astype(np.int64), pairs[:, 1].astype(np.int64)


def _uncertain(flat: np.ndarray, end: np.ndarray, mi: np.ndarray, mj: np.ndarray,
               i: np.ndarray, j: np.ndarray, threshold: np.ndarray,
               params: SwarmParams) -> np.ndarray:
    """Pairs (bool) whose swept distance may be below threshold (all without numba)."""
    if importlib.util.find_spec('numba') is None:
        return np.ones(i.size, np.bool_)
    from swarm_core.shield_kernels import swept_uncertain

    arc = params.integrator == 'exact' and params.omega1 != 0.0
    sagitta = abs(params.v_t1 * params.T) * abs(params.omega1 * params.T) / 8.0
    return swept_uncertain(flat, end, mi, mj, i, j, threshold, sagitta if arc else 0.0,
                           SHORTCUT_SLACK)


def _demote(flat: np.ndarray, end: np.ndarray, move_all: np.ndarray, moving: np.ndarray,
            prio: np.ndarray, i: np.ndarray, j: np.ndarray, bad: np.ndarray,
            threshold: np.ndarray, n: int, params: SwarmParams) -> int:
    """Demote robots of `moving` (in place) by the greedy rule; return the rounds taken.

    A pair's swept distance depends only on its own two robots' modes, and demotions
    only turn movers still, so each candidate pair (i, j) with at least one mover has at
    most three states: both move, i alone, j alone. Their distances are computed once,
    by `swept_min_distance` on the same poses and ends as a round would use (elementwise,
    so with the same bits), and the rule then runs on the counts of unsafe pairs, each
    demotion updating its own pairs only (`shield_kernels.demote_greedy`). The result is the
    string that demoting one robot per run and round, rescanning every pair, would give;
    the rounds are the largest number of demotions of a run.
    """
    from swarm_core.shield_kernels import demote_greedy

    total = flat.shape[0]
    mi, mj = move_all[i], move_all[j]
    states = np.zeros((i.size, 3), dtype=np.bool_)
    states[:, 0] = bad & mi & mj  # both move
    states[:, 1] = bad & mi & ~mj  # i alone
    states[:, 2] = bad & ~mi & mj  # j alone
    both = np.flatnonzero(mi & mj)
    if both.size:
        # Only pairs that the lower bound cannot clear need the exact distances.
        yes = np.ones(both.size, np.bool_)
        first = both[_uncertain(flat, end, yes, ~yes, i[both], j[both], threshold[both],
                                params)]
        second = both[_uncertain(flat, end, ~yes, yes, i[both], j[both], threshold[both],
                                 params)]
        # Robots total.. 2 total - 1 are the same robots held still (mode 0 keeps the
        # centre), with the ends a round would give them.
        still_end = step_unchecked(flat, np.zeros(total, dtype=np.bool_), params)
        alone = swept_min_distance(np.vstack([flat, flat]), np.vstack([end, still_end]),
                                   np.concatenate([move_all, np.zeros(total, np.bool_)]),
                                   np.concatenate([i[first], i[second] + total]),
                                   np.concatenate([j[first] + total, j[second]]), params)
        states[first, 1] = alone[:first.size] < threshold[first]
        states[second, 2] = alone[first.size:] < threshold[second]
    done = demote_greedy(n, moving, prio[:moving.size], i, j, states)
    return int(done.max(initial=0))


def shield(poses: np.ndarray, sigma: np.ndarray, params: SwarmParams, *,
           priority: np.ndarray | None = None, safety: float | None = None,
           obstacles: np.ndarray | None = None,
           margins: np.ndarray | None = None,
           bounds: Bounds | Sequence[float] | None = None,
           collider: OffsetCollider | None = None,
           margin: float = 0.0) -> ShieldResult:
    """Demote robots of a candidate string to mode 0 until the next period is safe.

    Args:
        poses: (N, 3) or (B, N, 3) poses at the start of the period (as the controller
            sees them), m and rad.
        sigma: bool (N,) or (B, N): the candidate string (True = mode 1).
        params: Robot parameters (the motion of the period, and d_safe).
        priority: Like sigma, float: among robots in as many unsafe pairs, the one with
            the largest priority is demoted first (pass g_i); None: all equal.
        safety: Safety distance, m (default `params.d_safe`).
        obstacles: (M, 2) still points robots must keep away from (single run only).
        margins: (M,) extra distance from each obstacle, m (default 0).
        bounds: A rectangle the centres must stay in (`Bounds`, or its 4 or 5 numbers);
            None: no rectangle.
        collider: A collision disc ahead of each axle (`OffsetCollider`); None: the
            axle centres. Given, the axles keep at least its `axle_distance` apart (so
            the colliders keep `clearance`; `safety` and obstacles still apply to the
            axles) and `offset` further inside `bounds` (so the colliders keep inside).
        margin: Robust margin, m (>= 0): a bound on each robot's position error per
            period (see the module docstring). Pairs keep safety + 2 margin apart (after
            the collider's axle distance), centres margin further inside `bounds`. 0: the
            exact shield.

    Returns:
        ShieldResult with the safe string; see the module docstring for the choice.

    Raises:
        SwarmClfError: For invalid bounds, collider or margin.

    """
    safety = params.d_safe if safety is None else float(safety)
    if collider is not None:
        collider = collider.validated()
        safety = max(safety, collider.axle_distance)
        if bounds is not None:
            bounds = validate_bounds(bounds)
            bounds = bounds._replace(margin=bounds.margin + collider.offset)
    margin = validate_margin(margin)
    if margin > 0.0:
        safety += 2.0 * margin
        if bounds is not None:
            bounds = validate_bounds(bounds)
            bounds = bounds._replace(margin=bounds.margin + margin)
    poses = np.asarray(poses, dtype=np.float64)
    sigma = np.asarray(sigma, dtype=np.bool_)
    shape = sigma.shape
    n = shape[-1]
    flat = poses.reshape(-1, 3)
    runs = flat.shape[0] // n
    wanted = sigma.reshape(-1)
    moving = wanted.copy()
    prio = (np.zeros(flat.shape[0]) if priority is None
            else np.nan_to_num(np.asarray(priority, dtype=np.float64).reshape(-1),
                               nan=-np.inf))
    run = np.repeat(np.arange(runs), n)
    rounds = 0
    if bounds is not None:
        leaving = _leaving(flat, moving, params, validate_bounds(bounds))
        if leaving.any():
            moving &= ~leaving
            rounds = 1
    reach = abs(params.v_t1) * params.T  # no centre moves further in one period
    extra = 0.0
    if obstacles is not None and len(obstacles):
        if runs != 1:
            raise ValueError('obstacles are for a single run (poses of shape (N, 3))')
        obstacles = np.asarray(obstacles, dtype=np.float64).reshape(-1, 2)
        margins = (np.zeros(len(obstacles)) if margins is None
                   else np.asarray(margins, dtype=np.float64).reshape(-1))
        extra = float(margins.max(initial=0.0))
        # Obstacles are robots that never move, appended after the N robots.
        flat = np.vstack([flat, np.column_stack([obstacles, np.zeros(len(obstacles))])])
        run = np.concatenate([run, np.zeros(len(obstacles), np.int64)])
        prio = np.concatenate([prio, np.full(len(obstacles), -np.inf)])
    else:
        obstacles = None
    total = flat.shape[0]
    radius = safety + extra + 2.0 * reach + TOLERANCE
    if obstacles is None:
        i, j = _candidates(flat, run, radius, n)
    else:
        tree = cKDTree(flat[:, :2])
        pairs = tree.query_pairs(radius, output_type='ndarray')
        pairs = pairs[pairs[:, 0] < n] if pairs.size else np.zeros((0, 2), np.int64)
        i, j = pairs[:, 0].astype(np.int64), pairs[:, 1].astype(np.int64)
    threshold = np.full(i.shape, safety)
    if obstacles is not None and margins is not None:  # margins is set with obstacles
        obstacle_pair = j >= n
        threshold[obstacle_pair] += margins[j[obstacle_pair] - n]
    d0 = np.hypot(flat[i, 0] - flat[j, 0], flat[i, 1] - flat[j, 1])
    threshold = np.minimum(threshold, d0) - TOLERANCE
    move_all = np.zeros(total, dtype=np.bool_)
    move_all[:moving.size] = moving
    live = move_all[i] | move_all[j]
    if live.any():
        li, lj = i[live], j[live]
        end = step_unchecked(flat, move_all, params)
        bad = np.zeros(li.size, np.bool_)
        unsure = np.flatnonzero(_uncertain(flat, end, move_all[li], move_all[lj], li, lj,
                                           threshold[live], params))
        if unsure.size:
            dmin = swept_min_distance(flat, end, move_all, li[unsure], lj[unsure], params)
            bad[unsure] = dmin < threshold[live][unsure]
        if bad.any():
            rounds += _demote(flat, end, move_all, moving, prio, li, lj, bad,
                              threshold[live], n, params)
    final = moving.reshape(shape)
    return ShieldResult(final, wanted.reshape(shape) & ~final, rounds)
