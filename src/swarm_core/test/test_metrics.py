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

"""Tests of the metrics: kappa, delta, delta~, eta, min distance, collisions."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse.csgraph import connected_components
from scipy.spatial.distance import pdist, squareform
from swarm_core import metrics as mt
from swarm_core.packing import delta_star, lattice_packing
from swarm_core.params import SwarmClfError, SwarmParams

P = SwarmParams()
R = P.r


def _row(spacings):
    x = np.concatenate(([0.0], np.cumsum(spacings)))
    return np.column_stack((x, np.zeros_like(x), np.zeros_like(x)))


def test_kappa_of_chains_and_clusters():
    assert mt.kappa(_row([3.9 * R] * 5), R) == 1.0
    assert mt.kappa(_row([4.1 * R] * 5), R) == pytest.approx(1 / 6)
    # Clusters of 3 and 2 robots.
    assert mt.kappa(_row([3 * R, 3 * R, 10 * R, 3 * R]), R) == pytest.approx(0.6)


def test_kappa_kd_tree_path_equals_dense_reference():
    rng = np.random.default_rng(0)
    poses = np.column_stack((rng.uniform(0, 3.0, (150, 2)), np.zeros(150)))
    adjacency = squareform(pdist(poses[:, :2])) < 4 * R
    np.fill_diagonal(adjacency, False)
    _, labels = connected_components(adjacency, directed=False)
    expected = np.bincount(labels).max() / 150
    assert mt.kappa(poses, R) == pytest.approx(expected, rel=1e-15)
    assert 0.0 < expected < 1.0


def test_dispersion_by_hand():
    poses = np.array([[0.0, 0.0, 0.0], [2 * R, 0.0, 1.0]])
    # sum |p - p_bar|^2 = 2 r^2, so delta = 1/2 and delta~ = 2 r^2 / d_bar^2.
    assert mt.dispersion(poses, R) == pytest.approx(0.5)
    assert mt.modified_dispersion(poses, P.d_bar) == pytest.approx(2 * R * R / P.d_bar ** 2)


def test_optimal_lattice_at_d_bar_has_zero_eta():
    for n in (2, 6, 7, 19):
        pts = lattice_packing(n) * P.d_bar + np.array([0.3, -0.2])
        poses = np.column_stack((pts, np.zeros(n)))
        m = mt.compute_metrics(poses, P)
        assert m.delta_tilde == pytest.approx(delta_star(n), rel=1e-12)
        assert m.eta == pytest.approx(0.0, abs=1e-9)
        assert m.kappa == 1.0
        assert m.collisions == 0
        assert m.min_distance == pytest.approx(P.d_bar, rel=1e-12)
        assert m.delta == pytest.approx(delta_star(n) * P.d_bar ** 2 / (4 * R * R))


def test_eta_is_eq_29():
    assert mt.eta(5.8, 29 / 6) == pytest.approx(20.0, abs=0.01)   # the paper's 20.08 %
    assert mt.eta(29 / 6 * 0.9, 29 / 6) == pytest.approx(10.0)
    with pytest.raises(SwarmClfError, match='delta_star'):
        mt.eta(1.0, 0.0)


def test_min_distance_and_collisions_by_hand():
    poses = _row([1.9 * R, 2.5 * R, 1.0 * R])
    assert mt.min_pair_distance(poses) == pytest.approx(1.0 * R)
    # Closer than 2 r: (0,1) 1.9 r, (2,3) 1.0 r; (1,2) 2.5 r and (1,3) 3.5 r are not.
    assert mt.collision_count(poses, R) == 2


def test_kd_tree_paths_equal_brute_force_for_large_n():
    rng = np.random.default_rng(1)
    poses = np.column_stack((rng.uniform(0, 2.0, (500, 2)), np.zeros(500)))
    d = pdist(poses[:, :2])
    assert mt.min_pair_distance(poses) == pytest.approx(d.min(), rel=1e-15)
    assert mt.collision_count(poses, R) == int((d < 2 * R).sum())
    assert mt.collision_count(poses, R) > 0


def test_batch_equals_single():
    rng = np.random.default_rng(2)
    batch = np.column_stack((rng.uniform(0, 0.6, (40, 2)), np.zeros(40))).reshape(4, 10, 3)
    m = mt.compute_metrics(batch, P)
    for b in range(4):
        one = mt.compute_metrics(batch[b], P)
        for name in ('kappa', 'delta', 'delta_tilde', 'eta', 'min_distance', 'collisions'):
            assert getattr(m, name)[b] == getattr(one, name)
    assert m.delta_star == delta_star(10)


def test_invalid_inputs():
    with pytest.raises(SwarmClfError, match='shape'):
        mt.dispersion(np.zeros((1, 3)), R)
    with pytest.raises(SwarmClfError, match='r'):
        mt.kappa(np.zeros((3, 3)), 0.0)
    with pytest.raises(SwarmClfError, match='finite'):
        mt.min_pair_distance(np.array([[0.0, np.nan, 0.0], [1.0, 0.0, 0.0]]))


@pytest.mark.parametrize('n', [2, 6, 17, 64])
def test_kappa_closure_path_equals_sparse_graph_path(n, monkeypatch):
    rng = np.random.default_rng(n)
    # Spread chosen so that clusters of every size occur.
    half = (n + 4) * R
    poses = np.concatenate([rng.uniform(-half, half, (20, n, 2)),
                            rng.uniform(-np.pi, np.pi, (20, n, 1))], axis=-1)
    fast = mt.kappa(poses, R)
    monkeypatch.setattr(mt, 'CLOSURE_MAX_N', 0)
    sparse = mt.kappa(poses, R)
    assert np.array_equal(fast, sparse)
    assert len(np.unique(fast)) >= 2  # more than one cluster size occurs
