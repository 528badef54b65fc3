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

"""Tests of the random initial conditions."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.distance import pdist
from swarm_core.initial import random_poses, random_poses_batch
from swarm_core.params import SwarmClfError, SwarmParams


def test_shape_rectangle_headings_and_default_spacing():
    poses = random_poses(40, seed=3)
    assert poses.shape == (40, 3) and poses.dtype == np.float64
    assert np.all(np.abs(poses[:, 0]) <= 1.6) and np.all(np.abs(poses[:, 1]) <= 1.0)
    assert np.all(poses[:, 2] >= -np.pi) and np.all(poses[:, 2] < np.pi)
    assert pdist(poses[:, :2]).min() >= SwarmParams().d_bar


def test_custom_rectangle_centre_margin_and_spacing():
    poses = random_poses(15, seed=1, width=1.0, height=2.0, center=(5.0, -1.0),
                         margin=0.1, min_spacing=0.2)
    assert np.all(np.abs(poses[:, 0] - 5.0) <= 0.4)
    assert np.all(np.abs(poses[:, 1] + 1.0) <= 0.9)
    assert pdist(poses[:, :2]).min() >= 0.2


def test_deterministic_for_a_seed():
    np.testing.assert_array_equal(random_poses(6, seed=7), random_poses(6, seed=7))
    assert not np.array_equal(random_poses(6, seed=7), random_poses(6, seed=8))


def test_batch_run_j_uses_seed_plus_j():
    batch = random_poses_batch(4, 6, seed=10, min_spacing=0.3)
    assert batch.shape == (4, 6, 3)
    for j in range(4):
        np.testing.assert_array_equal(batch[j], random_poses(6, seed=10 + j, min_spacing=0.3))


def test_zero_spacing_is_iid():
    poses = random_poses(1000, seed=0, min_spacing=0.0)
    assert poses.shape == (1000, 3)
    # Uniform in x over [-1.6, 1.6]: mean near 0 and variance near 3.2^2 / 12.
    assert abs(poses[:, 0].mean()) < 0.1
    assert poses[:, 0].var() == pytest.approx(3.2 ** 2 / 12, rel=0.1)


def test_impossible_spacing_raises():
    with pytest.raises(SwarmClfError, match='min_spacing'):
        random_poses(1000, seed=0, min_spacing=0.5)
    # Below the packing bound but beyond what random addition reaches.
    with pytest.raises(SwarmClfError, match='not placed'):
        random_poses(60, seed=0, width=1.0, height=1.0, min_spacing=0.14, max_attempts=200)


@pytest.mark.parametrize(('kwargs', 'name'), [
    ({'n': 1}, 'n'),
    ({'n': 2.5}, 'n'),
    ({'width': 0.0}, 'width'),
    ({'height': -1.0}, 'height'),
    ({'min_spacing': -0.1}, 'min_spacing'),
    ({'margin': 5.0}, 'margin'),
    ({'center': (0.0, np.nan)}, 'center'),
    ({'seed': -1}, 'seed'),
])
def test_invalid_arguments(kwargs, name):
    args = {'n': 6, 'seed': 0}
    args.update(kwargs)
    n = args.pop('n')
    with pytest.raises(SwarmClfError, match=name):
        random_poses(n, **args)


@pytest.mark.parametrize('n', [2, 7, 1500])
def test_closest_pair_equals_brute_force_across_row_blocks(n):
    from swarm_core.initial import closest_pair
    rng = np.random.default_rng(n)
    poses = np.column_stack([rng.uniform(-5, 5, (n, 2)), np.zeros(n)])
    d = np.hypot(poses[:, None, 0] - poses[None, :, 0], poses[:, None, 1] - poses[None, :, 1])
    np.fill_diagonal(d, np.inf)
    i, j = np.unravel_index(np.argmin(d), d.shape)
    assert closest_pair(poses) == (min(i, j), max(i, j), d[i, j])
