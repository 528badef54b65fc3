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

"""Performance metrics of section 5.1: kappa (eq. 26), delta (27), delta~ (28), eta (29).

Also the minimum pair distance and the number of colliding pairs (closer than 2 r).
Every function takes poses (N, 3) (or positions (N, 2)) and returns a float, or takes a
batch (B, N, 3) and returns a (B,) array. Pair searches use a KD-tree for large N
(scipy.spatial.cKDTree) and dense arrays for small N; both decide "closer than" with the
same np.hypot distance, so they agree exactly.
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree
from swarm_core.packing import delta_star
from swarm_core.params import SwarmClfError, SwarmParams

__all__ = [
    'DENSE_MAX_N',
    'Metrics',
    'close_pairs',
    'collision_count',
    'collision_events',
    'compute_metrics',
    'dispersion',
    'eta',
    'kappa',
    'min_pair_distance',
    'modified_dispersion',
    'pair_indices',
    'second_moment',
]

#: Largest N for which the pair searches use dense (B, N, N) arrays.
DENSE_MAX_N = 64


@lru_cache(maxsize=DENSE_MAX_N + 1)
def pair_indices(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Return the pairs i < j of n robots, ``np.triu_indices(n, 1)``, read-only and cached.

    The dense pair searches ask for the same few N at every step; building the indices
    is most of their cost at small N (about 25 us each at N = 6).
    """
    i, j = np.triu_indices(n, 1)
    i.flags.writeable = False
    j.flags.writeable = False
    return i, j


class Metrics(NamedTuple):
    """All metrics of one state (floats) or of a batch ((B,) arrays).

    Attributes:
        kappa: Largest cluster size / N, adjacency distance < 4 r (eq. 26).
        delta: Dispersion sum |p_i - p_bar|^2 / (4 r^2) (eq. 27).
        delta_tilde: Modified dispersion sum |p_i - p_bar|^2 / d_bar^2 (eq. 28).
        eta: |delta~ - delta*| / delta* * 100, percent (eq. 29).
        delta_star: Optimal dispersion delta*(N) of N unit-diameter pennies.
        min_distance: Smallest centre-to-centre distance, m.
        collisions: Number of pairs closer than 2 r.

    """

    kappa: float | np.ndarray
    delta: float | np.ndarray
    delta_tilde: float | np.ndarray
    eta: float | np.ndarray
    delta_star: float
    min_distance: float | np.ndarray
    collisions: int | np.ndarray


def _positions(poses: object) -> tuple[np.ndarray, bool]:
    """Return positions as (B, N, 2) float64 and whether the input was a batch."""
    arr = np.asarray(poses, dtype=np.float64)
    if arr.ndim not in (2, 3) or arr.shape[-1] not in (2, 3) or arr.shape[-2] < 2 \
            or arr.shape[0] < 1:
        raise SwarmClfError('poses shape', arr.shape,
                            '(N, 3), (N, 2), (B, N, 3) or (B, N, 2) with N >= 2')
    p = arr[..., :2]
    if not np.isfinite(p).all():
        raise SwarmClfError('poses', arr, 'finite positions')
    batch = arr.ndim == 3
    return (p if batch else p[None]), batch


def _out(values: np.ndarray, batch: bool) -> float | np.ndarray:
    """Return a (B,) array for a batch, else its only element as a Python scalar."""
    return values if batch else values[0].item()


def _check_length(name: str, value: float) -> float:
    """Return a positive finite length or raise SwarmClfError."""
    out = float(value)
    if not np.isfinite(out) or out <= 0.0:
        raise SwarmClfError(name, value, f'0 < {name} < inf (m)')
    return out


def second_moment(poses: np.ndarray) -> float | np.ndarray:
    """Second moment sum_i |p_i - p_bar|^2 of the positions about their centroid, m^2.

    Args:
        poses: (N, 3)/(N, 2) or a batch (B, N, 3)/(B, N, 2).

    Returns:
        float, or (B,) array.

    """
    p, batch = _positions(poses)
    dx = p[..., 0] - p[..., 0].mean(axis=-1, keepdims=True)
    dy = p[..., 1] - p[..., 1].mean(axis=-1, keepdims=True)
    return _out((dx * dx + dy * dy).sum(axis=-1), batch)


def dispersion(poses: np.ndarray, r: float) -> float | np.ndarray:
    """Dispersion delta of eq. 27: sum_i |p_i - p_bar|^2 / (4 r^2).

    Args:
        poses: (N, 3) or (B, N, 3) poses (m).
        r: Robot radius, m.

    Returns:
        float, or (B,) array (dimensionless).

    """
    r = _check_length('r', r)
    return second_moment(poses) / (4.0 * r * r)


def modified_dispersion(poses: np.ndarray, d_bar: float) -> float | np.ndarray:
    """Compute the modified dispersion delta~ of eq. 28: sum_i |p_i - p_bar|^2 / d_bar^2.

    Args:
        poses: (N, 3) or (B, N, 3) poses (m).
        d_bar: CLF target distance, m (fictitious radius d_bar / 2).

    Returns:
        float, or (B,) array (dimensionless).

    """
    d_bar = _check_length('d_bar', d_bar)
    return second_moment(poses) / (d_bar * d_bar)


def eta(delta_tilde: float | np.ndarray, delta_star: float) -> float | np.ndarray:
    """Percentage error of eq. 29: |delta~ - delta*| / delta* * 100.

    Args:
        delta_tilde: Modified dispersion(s).
        delta_star: Optimal dispersion delta*(N) (> 0), e.g. packing.delta_star(N).

    Returns:
        Percent, float or array of the shape of delta_tilde.

    """
    ds = float(delta_star)
    if not np.isfinite(ds) or ds <= 0.0:
        raise SwarmClfError('delta_star', delta_star, '0 < delta_star < inf')
    out = np.abs((np.asarray(delta_tilde, dtype=np.float64) - ds) / ds) * 100.0
    return out.item() if out.ndim == 0 else out


#: Largest N for which kappa uses the dense transitive closure instead of a sparse graph.
CLOSURE_MAX_N = 64


def close_pairs(positions: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """All pairs i < j of one run whose centres are closer than `radius` (strictly).

    Args:
        positions: (N, 2) positions, m.
        radius: Distance threshold, m.

    Returns:
        (i, j) int arrays of equal length.

    """
    positions = np.asarray(positions, dtype=np.float64)[:, :2]
    n = positions.shape[0]
    if n <= DENSE_MAX_N:
        i, j = pair_indices(n)
    else:
        # Slightly inflated radius so no pair the exact test keeps is lost to the tree's
        # own rounding; the exact test below decides.
        pairs = cKDTree(positions).query_pairs(radius * (1.0 + 1e-9) + 1e-300,
                                               output_type='ndarray')
        i, j = pairs[:, 0], pairs[:, 1]
    d = np.hypot(positions[i, 0] - positions[j, 0], positions[i, 1] - positions[j, 1])
    keep = d < radius
    return i[keep], j[keep]


def collision_events(poses: np.ndarray, r: float) -> tuple[int, int]:
    """Count collisions in a pose sequence.

    Args:
        poses: (K, N, 3) poses over time, m.
        r: Robot radius, m; two bodies overlap when their centres are closer than 2 r.

    Returns:
        (events, steps): pairs starting to overlap (an overlap at the first sample counts
        as an event), and samples with at least one overlapping pair.

    """
    poses = np.asarray(poses, dtype=np.float64)
    k, n = poses.shape[:2]
    if k == 0 or n < 2:
        return 0, 0
    if n <= DENSE_MAX_N:
        i, j = pair_indices(n)
        d = np.hypot(poses[:, i, 0] - poses[:, j, 0], poses[:, i, 1] - poses[:, j, 1])
        hit = d < 2.0 * r
        onsets = int(hit[0].sum()) + int((hit[1:] & ~hit[:-1]).sum())
        return onsets, int(hit.any(axis=1).sum())
    events = steps = 0
    previous: set[tuple[int, int]] = set()
    for pose in poses:
        ii, jj = close_pairs(pose[:, :2], 2.0 * r)
        current = set(zip(ii.tolist(), jj.tolist()))
        events += len(current - previous)
        steps += bool(current)
        previous = current
    return events, steps


def kappa(poses: np.ndarray, r: float) -> float | np.ndarray:
    """Cluster metric kappa of eq. 26: largest connected cluster / N (adjacent: < 4 r).

    Args:
        poses: (N, 3) or (B, N, 3) poses (m).
        r: Robot radius, m.

    Returns:
        float in [1/N, 1], or (B,) array.

    """
    r = _check_length('r', r)
    p, batch = _positions(poses)
    nb, n = p.shape[:2]
    if n <= CLOSURE_MAX_N:
        # Small swarms: transitive closure of the adjacency by repeated boolean squaring
        # (log2 N matrix products), several times faster than building a sparse graph.
        diff = p[:, :, None, :] - p[:, None, :, :]
        reach = (np.hypot(diff[..., 0], diff[..., 1]) < 4.0 * r).astype(np.float64)
        for _ in range(max(1, int(np.ceil(np.log2(n))))):
            reach = np.minimum(reach @ reach, 1.0)
        return _out(reach.sum(axis=-1).max(axis=-1) / n, batch)
    if n <= DENSE_MAX_N:
        # All runs at once: node b * n + i of one graph is robot i of run b.
        iu, ju = pair_indices(n)
        d = np.hypot(p[:, iu, 0] - p[:, ju, 0], p[:, iu, 1] - p[:, ju, 1])
        run, pair = np.nonzero(d < 4.0 * r)
        i = iu[pair] + run * n
        j = ju[pair] + run * n
    else:
        rows, cols = [], []
        for b in range(nb):
            ib, jb = close_pairs(p[b], 4.0 * r)
            rows.append(ib + b * n)
            cols.append(jb + b * n)
        i = np.concatenate(rows)
        j = np.concatenate(cols)
    graph = coo_matrix((np.ones(i.size, dtype=np.int8), (i, j)), shape=(nb * n, nb * n))
    _, labels = connected_components(graph, directed=False)
    sizes = np.bincount(labels)[labels].reshape(nb, n)
    return _out(sizes.max(axis=-1) / n, batch)


def min_pair_distance(poses: np.ndarray) -> float | np.ndarray:
    """Smallest centre-to-centre distance over all pairs, m.

    Args:
        poses: (N, 3) or (B, N, 3) poses (m).

    Returns:
        float, or (B,) array.

    """
    p, batch = _positions(poses)
    nb, n = p.shape[:2]
    if n <= DENSE_MAX_N:
        i, j = pair_indices(n)
        d = np.hypot(p[:, i, 0] - p[:, j, 0], p[:, i, 1] - p[:, j, 1])
        return _out(d.min(axis=-1), batch)
    out = np.empty(nb)
    for b in range(nb):
        _, found = cKDTree(p[b]).query(p[b], k=2)
        nn = np.asarray(found)
        own = np.arange(n)
        other = np.where(nn[:, 1] == own, nn[:, 0], nn[:, 1])
        out[b] = np.hypot(p[b, own, 0] - p[b, other, 0], p[b, own, 1] - p[b, other, 1]).min()
    return _out(out, batch)


def collision_count(poses: np.ndarray, r: float) -> int | np.ndarray:
    """Count the pairs closer than 2 r (bodies overlapping).

    Args:
        poses: (N, 3) or (B, N, 3) poses (m).
        r: Robot radius, m.

    Returns:
        int, or (B,) int array.

    """
    r = _check_length('r', r)
    p, batch = _positions(poses)
    nb, n = p.shape[:2]
    if n <= DENSE_MAX_N:
        i, j = pair_indices(n)
        d = np.hypot(p[:, i, 0] - p[:, j, 0], p[:, i, 1] - p[:, j, 1])
        counts = (d < 2.0 * r).sum(axis=-1)
    else:
        counts = np.array([close_pairs(p[b], 2.0 * r)[0].size for b in range(nb)])
    counts = counts.astype(np.int64)
    return counts if batch else int(counts[0])


def compute_metrics(poses: np.ndarray, params: SwarmParams) -> Metrics:
    """Every metric of a state (or of each run of a batch).

    Args:
        poses: (N, 3) or (B, N, 3) poses (m).
        params: Parameters (r, d_bar).

    Returns:
        Metrics of floats, or of (B,) arrays (delta_star stays a float).

    """
    p, _ = _positions(poses)
    ds = delta_star(p.shape[1])
    dt = modified_dispersion(poses, params.d_bar)
    return Metrics(
        kappa=kappa(poses, params.r),
        delta=dispersion(poses, params.r),
        delta_tilde=dt,
        eta=eta(dt, ds),
        delta_star=ds,
        min_distance=min_pair_distance(poses),
        collisions=collision_count(poses, params.r),
    )
