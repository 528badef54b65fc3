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

"""Tests of delta*(N), the optimal dispersion of N unit-diameter pennies."""

from __future__ import annotations

from fractions import Fraction
import itertools

import numpy as np
import pytest
from scipy.spatial.distance import pdist
from swarm_core import packing
from swarm_core.params import SwarmClfError


def test_known_values_by_hand():
    # Two pennies: 2 (1/2)^2; triangle: 3 (1/sqrt 3)^2; rhombus: 2/4 + 2 (3/4);
    # hexagon minus one: 5 - 6 |1/6|^2; full hexagon 6; hexagons of 19 and 37 pennies.
    assert packing.delta_star(2) == 0.5
    assert packing.delta_star(3) == 1.0
    assert packing.delta_star(4) == 2.0
    assert packing.delta_star_exact(6) == Fraction(29, 6)
    assert packing.delta_star(6) == pytest.approx(4.8333, abs=1e-4)   # the paper's 4.83
    assert packing.delta_star(7) == 6.0
    assert packing.delta_star(19) == 6 * 1 + 6 * 3 + 6 * 4
    assert packing.delta_star(37) == 48 + 6 * 9 + 12 * 7


def _brute_force(n):
    """Minimum over all n-subsets of the 19-point hexagon, exactly (integers)."""
    ab = np.array([(a, b) for a in range(-2, 3) for b in range(-2, 3)
                   if abs(a) <= 2 and abs(b) <= 2 and abs(a + b) <= 2])
    assert len(ab) == 19
    combos = np.array(list(itertools.combinations(range(19), n)))
    a, b = ab[combos, 0], ab[combos, 1]
    s = (a * a + a * b + b * b).sum(axis=1)
    sa, sb = a.sum(axis=1), b.sum(axis=1)
    return int((n * s - (sa * sa + sa * sb + sb * sb)).min())


@pytest.mark.parametrize('n', range(2, 8))
def test_search_equals_brute_force_for_small_n(n):
    assert packing.search_lattice_optimum(n)[0] == _brute_force(n)
    assert packing.delta_star_numerator(n) == _brute_force(n)


def test_table_equals_a_finer_independent_search():
    assert set(packing.DELTA_STAR_NUMERATORS) == set(range(2, 61))
    for n, num in packing.DELTA_STAR_NUMERATORS.items():
        assert packing.search_lattice_optimum(n, grid=30)[0] == num, n


def test_packing_points_are_a_valid_packing_with_that_moment():
    for n in (5, 12, 61, 150):
        pts = packing.lattice_packing(n)
        assert pts.shape == (n, 2)
        assert pdist(pts).min() == pytest.approx(1.0, rel=1e-12)
        np.testing.assert_allclose(pts.mean(axis=0), 0.0, atol=1e-12)
        assert (pts ** 2).sum() == pytest.approx(packing.delta_star(n), rel=1e-12)


def test_delta_star_grows_like_a_uniform_disc():
    # A uniform disc of n pennies at density 2/sqrt(3) has moment n^2 sqrt(3) / (4 pi);
    # the lattice optimum approaches it up to boundary terms.
    for n in (100, 400):
        disc = n * n * np.sqrt(3) / (4 * np.pi)
        assert packing.delta_star(n) == pytest.approx(disc, rel=0.01)


def test_large_n_is_cached():
    before = packing._cached_search.cache_info().hits
    first = packing.delta_star(200)
    second = packing.delta_star(200)
    assert first == second
    assert packing._cached_search.cache_info().hits > before


@pytest.mark.parametrize('n', [0, -1, 2.0, True])
def test_invalid_n(n):
    with pytest.raises(SwarmClfError, match='n'):
        packing.delta_star(n)
