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

"""Tests of the shield with SA, and of its rectangle (Bounds), checked by sub-stepping."""

from __future__ import annotations

import numpy as np
import pytest
from shield_cases import (check_invariant, D_SAFE, dense_poses, make_params, P, positions_at, R,
                          SLACK, STEP, substeps, WHEELS, worst_distance)
from swarm_core.dynamics import step, step_unchecked
from swarm_core.initial import random_poses
from swarm_core.metrics import min_pair_distance
from swarm_core.params import SwarmClfError
from swarm_core.sa import sa_shielded
import swarm_core.shield as shield_module
from swarm_core.shield import shield
from swarm_core.strategies import decide


# -- 5. SA -------------------------------------------------------------------------------


@pytest.mark.parametrize('integrator', ['exact', 'euler'])
@pytest.mark.parametrize('period', [P.T, 1.0])
def test_sa_bodies_never_overlap(integrator, period):
    params = make_params(integrator, period)
    moves = demoted = 0
    for seed in range(25):
        n = 8 + seed
        poses = dense_poses(n, 1200 + seed, spacing=2.0 * R, fill=0.4)
        res = sa_shielded(poses, params)
        check_invariant(poses, res, params, safety=2.0 * R, k=30)
        np.testing.assert_array_equal(decide('sa', poses, params).sigma, res.sigma)
        moves += int(res.sigma.sum())
        demoted += int(res.demoted.sum())
    poses = dense_poses(150, 77, spacing=2.0 * R, fill=0.4)
    res = sa_shielded(poses, params)
    assert worst_distance(poses, res.sigma, params, 30) >= 2.0 * R - SLACK
    assert moves > 30 and demoted > 0


# -- 6. the rectangle ----------------------------------------------------------------------


def _inside(path, bounds, slack=SLACK):
    """Return whether every centre of `path` (..., 2) is inside `bounds`' inner rectangle."""
    xlo, xhi, ylo, yhi = bounds.inner
    x, y = path[..., 0], path[..., 1]
    return bool(((x >= xlo - slack) & (x <= xhi + slack)
                 & (y >= ylo - slack) & (y <= yhi + slack)).all())


@pytest.mark.parametrize('integrator', ['exact', 'euler'])
@pytest.mark.parametrize('period', [P.T, 1.0, 15.0])
def test_swept_extent_against_brute_force(integrator, period):
    rng = np.random.default_rng(int(period * 100) + len(integrator))
    k = 20001
    for wheels in WHEELS + ((-0.2, -0.2 + 1e-9),):
        params = make_params(integrator, period, wheels)
        start = np.column_stack([rng.uniform(-1.0, 1.0, (60, 2)),
                                 rng.uniform(-4.0 * np.pi, 4.0 * np.pi, 60)])
        # Headings where an arc starts or ends at an extreme, too.
        start[:8, 2] = np.arange(8) * np.pi / 4
        moving = rng.random(60) < 0.7
        end = step_unchecked(start, moving, params)
        ext = shield_module.swept_extent(start, end, moving, params)
        path = positions_at(start, moving, np.linspace(0.0, period, k), params)
        brute = np.column_stack([path[..., 0].min(0), path[..., 0].max(0),
                                 path[..., 1].min(0), path[..., 1].max(0)])
        sign = np.array([-1.0, 1.0, -1.0, 1.0])
        # The formula encloses every sampled point, and by no more than the sampling
        # step (plus, for a nearly straight arc taken as its chord, its sagitta).
        over = (ext - brute) * sign
        assert (over >= -1e-12).all(), (wheels, over.min())
        bound = abs(params.v_t1) * period / (k - 1) + 1e-12
        if integrator == 'exact' and abs(params.R1) > shield_module.STRAIGHT_RADIUS:
            bound += abs(params.v_t1 * period) * abs(params.omega1 * period) / 8.0
        assert (over <= bound).all(), (wheels, over.max())
        still = ~moving
        np.testing.assert_array_equal(ext[still][:, [0, 2]], start[still][:, :2])
        np.testing.assert_array_equal(ext[still][:, [1, 3]], start[still][:, :2])


@pytest.mark.parametrize('integrator', ['exact', 'euler'])
@pytest.mark.parametrize('period', [P.T, 0.5])
def test_the_rectangle_never_lets_a_robot_leave(integrator, period):
    params = make_params(integrator, period)
    bounds = shield_module.Bounds(-0.5, 0.5, -0.35, 0.35, margin=R)
    demoted = left = 0
    for seed in range(6):
        poses = random_poses(6, seed=300 + seed, width=1.0, height=0.7, margin=R,
                             params=params)
        free = poses.copy()
        for _ in range(150):
            res = decide('clf_ca', poses, params, bounds=bounds)
            path = substeps(poses, res.sigma, params, 10)
            assert _inside(path[..., :2], bounds), (seed, poses.tolist())
            assert min_pair_distance(path).min() >= D_SAFE - SLACK
            demoted += int(res.demoted.sum())
            poses = path[-1]
            law = decide('clf_ca', free, params)
            free = step(free, law.sigma, params)
            left += not _inside(free[:, :2], bounds, 0.0)
    assert demoted > 0  # the rectangle acted ...
    assert left > 0  # ... where the law alone leaves it


def test_a_robot_outside_may_only_come_back():
    bounds = shield_module.Bounds(-1.0, 1.0, -1.0, 1.0, margin=0.1)
    rng = np.random.default_rng(12)
    outward = inward = 0
    for _ in range(300):
        # Beyond the right edge of the inner rectangle, by up to two steps.
        x = 0.9 + rng.uniform(0.0, 2.0 * STEP)
        poses = np.array([[x, rng.uniform(-0.5, 0.5), rng.uniform(-np.pi, np.pi)],
                          [-0.5, 0.0, 0.0]])
        res = shield(poses, np.array([True, False]), P, bounds=bounds)
        path = substeps(poses, res.sigma, P, 30)
        assert path[:, 0, 0].max() <= x + SLACK
        moved = bool(res.sigma[0])
        outward += not moved
        inward += moved
        if moved:
            assert res.rounds == 0
    assert outward > 50 and inward > 50


def test_a_far_rectangle_changes_nothing():
    far = shield_module.Bounds(-50.0, 50.0, -50.0, 50.0, margin=R)
    for integrator in ('exact', 'euler'):
        params = make_params(integrator, 0.3)
        for seed in range(15):
            poses = dense_poses(20, 700 + seed, fill=0.35)
            for strategy in ('clf_ca', 'clf_track'):
                target = np.array([0.2, -0.1]) if strategy == 'clf_track' else None
                plain = decide(strategy, poses, params, target)
                boxed = decide(strategy, poses, params, target, bounds=far)
                for a, b in zip(plain, boxed):
                    np.testing.assert_array_equal(a, b)
            sigma = np.ones(20, dtype=bool)
            plain = shield(poses, sigma, params)
            boxed = shield(poses, sigma, params, bounds=tuple(far))
            assert plain.rounds == boxed.rounds and plain.rounds > 0
            np.testing.assert_array_equal(plain.sigma, boxed.sigma)
            np.testing.assert_array_equal(plain.demoted, boxed.demoted)
    batch = np.stack([dense_poses(12, s, fill=0.35) for s in range(5)])
    plain = decide('clf_ca', batch, P)
    boxed = decide('clf_ca', batch, P, bounds=far)
    np.testing.assert_array_equal(plain.sigma, boxed.sigma)
    np.testing.assert_array_equal(plain.demoted, boxed.demoted)


def test_the_rectangle_on_batches_gives_the_strings_of_single_runs():
    bounds = shield_module.Bounds(-0.4, 0.4, -0.3, 0.3, margin=R)
    batch = np.stack([random_poses(8, seed=s, width=0.8, height=0.6, margin=R)
                      for s in range(6)])
    params = make_params(T=0.5)
    sigma = np.ones(batch.shape[:2], dtype=bool)
    res = shield(batch, sigma, params, bounds=bounds)
    assert res.demoted.any()
    for b in range(len(batch)):
        alone = shield(batch[b], sigma[b], params, bounds=bounds)
        np.testing.assert_array_equal(res.sigma[b], alone.sigma)


def test_bad_rectangles_are_refused():
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    sigma = np.ones(2, dtype=bool)
    for bad in ((0.0, 1.0, 0.0), (0.0, 1.0, 0.0, np.nan), (1.0, 0.0, 0.0, 1.0),
                (0.0, 1.0, 0.0, 1.0, -0.1), (0.0, 1.0, 0.0, 1.0, 0.6), 'abcd', 3.0):
        with pytest.raises(SwarmClfError, match='bounds'):
            shield(poses, sigma, P, bounds=bad)
    box = (-1.0, 2.0, -1.0, 1.0)
    assert shield_module.validate_bounds(box) == shield_module.Bounds(*box, margin=0.0)
    with pytest.raises(SwarmClfError, match='only with the shield'):
        decide('sa', poses, P, bounds=box)
    with pytest.raises(SwarmClfError, match='only with the shield'):
        decide('clf_ca', poses, P, shield=False, bounds=box)
    with pytest.raises(SwarmClfError, match='only with the shield'):
        decide('clf', poses, P, bounds=box)
