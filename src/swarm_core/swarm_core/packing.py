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

"""Optimal dispersion delta*(N): minimal second moment of N unit-diameter pennies.

delta*(N) = min sum_i |p_i - p_bar|^2 over N points at mutual distance >= 1 (Graham and
Sloane, 1990, "Penny-packing and two-dimensional codes"); the paper compares delta~ with
it (delta*(6) = 4.83). It is computed here over subsets of the unit hexagonal lattice,
the packings Graham and Sloane tabulate.

Search. If S is an optimal N-subset with centroid c, the N lattice points nearest c
have a second moment about c no larger than S's, and their moment about their own
centroid is smaller still, so S is (up to ties) the N points nearest its own centroid.
Hence delta* = min over centres c of the moment of the N points nearest c. The centre
runs over a grid of the lattice's fundamental triangle (vertices: a lattice point, an
edge midpoint, a triangle centre; by symmetry this covers the plane), and from each
grid point the iteration "take the N nearest points, move c to their centroid", which
never increases the moment, runs to a fixed point.

Moments are exact: in lattice coordinates p = a (1, 0) + b (1/2, sqrt(3)/2), |p|^2 =
a^2 + ab + b^2 is an integer, so N * moment = N sum |p|^2 - |sum p|^2 is an integer
(`delta_star_numerator`). A table of these integers for small N, verified by the tests
against a brute force and a finer search, is used when possible; larger N are searched
once and cached.
"""

from __future__ import annotations

from fractions import Fraction
import functools
import math

import numpy as np
from swarm_core.params import SwarmClfError

__all__ = [
    'DELTA_STAR_NUMERATORS',
    'delta_star',
    'delta_star_exact',
    'delta_star_numerator',
    'lattice_packing',
    'search_lattice_optimum',
]

_SQRT3 = math.sqrt(3.0)

#: n -> n * delta*(n) (an integer) for small n, from `search_lattice_optimum`; checked
#: by test/test_packing.py (brute force for n <= 7, a finer search for the rest).
DELTA_STAR_NUMERATORS: dict[int, int] = {
    2: 1, 3: 3, 4: 8, 5: 17, 6: 29, 7: 42, 8: 69, 9: 99, 10: 135, 11: 181, 12: 228, 13: 299,
    14: 371, 15: 464, 16: 560, 17: 668, 18: 788, 19: 912, 20: 1093, 21: 1275, 22: 1463,
    23: 1667, 24: 1895, 25: 2137, 26: 2403, 27: 2673, 28: 2997, 29: 3346, 30: 3705, 31: 4092,
    32: 4503, 33: 4923, 34: 5370, 35: 5853, 36: 6363, 37: 6882, 38: 7512, 39: 8154, 40: 8813,
    41: 9488, 42: 10164, 43: 10924, 44: 11693, 45: 12506, 46: 13361, 47: 14260, 48: 15168,
    49: 16168, 50: 17177, 51: 18260, 52: 19357, 53: 20515, 54: 21641, 55: 22770, 56: 24064,
    57: 25374, 58: 26732, 59: 28154, 60: 29624,
}


def _check_n(n: object) -> int:
    """Return n as an int >= 1 or raise SwarmClfError."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise SwarmClfError('number of pennies n', n, 'an integer n >= 1')
    return int(n)


def _patch(radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Lattice points within `radius` of the origin: integer coords (P, 2), xy (P, 2)."""
    m = int(math.ceil(2.0 * radius / _SQRT3)) + 2
    grid_a, grid_b = np.meshgrid(np.arange(-m, m + 1), np.arange(-m, m + 1), indexing='ij')
    a, b = grid_a.ravel(), grid_b.ravel()
    xy = np.column_stack((a + 0.5 * b, 0.5 * _SQRT3 * b))
    keep = (xy * xy).sum(axis=1) <= radius * radius
    return np.column_stack((a[keep], b[keep])).astype(np.int64), xy[keep]


def _numerator(ab: np.ndarray) -> int:
    """Return n * (second moment about the centroid) of lattice points ab (n, 2), exactly."""
    a, b = ab[:, 0], ab[:, 1]
    n = int(ab.shape[0])
    s = int((a * a + a * b + b * b).sum())
    sa, sb = int(a.sum()), int(b.sum())
    return n * s - (sa * sa + sa * sb + sb * sb)


def _centres(m: int) -> np.ndarray:
    """Grid of m subdivisions over the fundamental triangle, (~m^2 / 2, 2)."""
    v0 = np.array([0.0, 0.0])
    v1 = np.array([0.5, 0.0])
    v2 = np.array([0.5, _SQRT3 / 6.0])
    pts = [v0 + (i / m) * (v1 - v0) + (j / m) * (v2 - v0)
           for i in range(m + 1) for j in range(m + 1 - i)]
    return np.array(pts)


def _search(n: int, m: int, max_iterations: int,
            radius: float) -> tuple[int, np.ndarray] | None:
    """Search within a patch of the given radius; None if the patch may be too small."""
    ab, xy = _patch(radius)
    if xy.shape[0] <= n:
        return None
    best_num = -1
    best_idx = np.arange(n)
    seen: set[bytes] = set()
    for c in _centres(m):
        for _ in range(max_iterations):
            d2 = ((xy - c) ** 2).sum(axis=1)
            idx = np.sort(np.argpartition(d2, n - 1)[:n])
            if math.sqrt(float(d2[idx].max())) + math.hypot(c[0], c[1]) > radius:
                return None  # a nearer point might lie outside the patch
            key = idx.tobytes()
            if key in seen:
                break
            seen.add(key)
            num = _numerator(ab[idx])
            if best_num < 0 or num < best_num:
                best_num, best_idx = num, idx
            c = xy[idx].mean(axis=0)
    pts = xy[best_idx]
    return best_num, pts - pts.mean(axis=0)


def search_lattice_optimum(n: int, *, grid: int | None = None,
                           max_iterations: int = 100) -> tuple[int, np.ndarray]:
    """Search the best n-subset of the unit hexagonal lattice (no table, no cache).

    Args:
        n: Number of pennies, n >= 1.
        grid: Subdivisions of the fundamental triangle for the starting centres
            (default min(40, 8 + isqrt(n))).
        max_iterations: Centroid iterations per starting centre (>= 1).

    Returns:
        (numerator, points): n * moment as an int, and the subset's centres (n, 2)
        (unit spacing, centred on their centroid).

    Raises:
        SwarmClfError: For n < 1, grid < 1 or max_iterations < 1.

    """
    n = _check_n(n)
    m = min(40, 8 + math.isqrt(n)) if grid is None else grid
    if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or m < 1:
        raise SwarmClfError('grid', grid, 'an integer >= 1')
    if isinstance(max_iterations, bool) or not isinstance(max_iterations, (int, np.integer)) \
            or max_iterations < 1:
        raise SwarmClfError('max_iterations', max_iterations, 'an integer >= 1')
    radius = math.sqrt(n * _SQRT3 / (2.0 * math.pi)) + 3.0
    while True:
        found = _search(n, int(m), int(max_iterations), radius)
        if found is not None:
            return found
        radius *= 1.5


def delta_star_numerator(n: int) -> int:
    """Return n * delta*(n), an integer (table for small n, else a cached search).

    Args:
        n: Number of pennies, n >= 1.

    Returns:
        The integer n * delta*(n).

    Raises:
        SwarmClfError: For n < 1.

    """
    n = _check_n(n)
    if n in DELTA_STAR_NUMERATORS:
        return DELTA_STAR_NUMERATORS[n]
    return _cached_search(n)[0]


@functools.lru_cache(maxsize=256)
def _cached_search(n: int) -> tuple[int, np.ndarray]:
    """Run `search_lattice_optimum` once per n (the returned array is read-only)."""
    num, pts = search_lattice_optimum(n)
    pts.setflags(write=False)
    return num, pts


def delta_star_exact(n: int) -> Fraction:
    """delta*(n) as an exact fraction.

    Args:
        n: Number of pennies, n >= 1.

    Returns:
        Fraction(n * delta*(n), n).

    """
    n = _check_n(n)
    return Fraction(delta_star_numerator(n), n)


def delta_star(n: int) -> float:
    """Optimal dispersion delta*(n) of n unit-diameter pennies, e.g. delta*(6) = 29/6.

    Args:
        n: Number of pennies (robots), n >= 1.

    Returns:
        min sum_i |p_i - p_bar|^2 over hexagonal-lattice n-subsets at unit spacing.

    Raises:
        SwarmClfError: For n < 1.

    """
    n = _check_n(n)
    return delta_star_numerator(n) / n


def lattice_packing(n: int) -> np.ndarray:
    """Centres of an optimal n-penny lattice packing (unit spacing), about the origin.

    Args:
        n: Number of pennies, n >= 1.

    Returns:
        New float64 array (n, 2); scale by a distance (e.g. d_bar) to place robots.

    """
    n = _check_n(n)
    return np.array(_cached_search(n)[1])
