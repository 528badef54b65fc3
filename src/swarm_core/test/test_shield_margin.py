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

"""Tests of the shield's robust margin (`shield(..., margin=e)`, `decide(shield_margin=e)`).

As for the exact shield, every claim is checked by sub-stepping the period
(`shield_cases`), independently of the closed forms.
"""

from __future__ import annotations

import numpy as np
import pytest
from shield_cases import (check_invariant, D_SAFE, dense_poses, heading_for, make_params, P, R,
                          SLACK, STEP, substeps)
from swarm_core.laws import collision_avoidance_law
from swarm_core.params import SwarmClfError
from swarm_core.shield import Bounds, shield
from swarm_core.strategies import decide

#: A margin of the size mujoco_plant declares with one period of latency and 2 mm noise.
MARGIN = 0.0135


def test_zero_margin_is_the_exact_shield_bit_for_bit():
    rng = np.random.default_rng(3)
    for trial in range(20):
        n = int(rng.integers(2, 25))
        poses = dense_poses(n, 500 + trial, fill=rng.uniform(0.2, 0.4))
        sigma = rng.random(n) < 0.7
        bounds = Bounds(-0.3, 0.3, -0.3, 0.3, R)
        prio = rng.random(n)
        plain = shield(poses, sigma, P, priority=prio, bounds=bounds)
        zero = shield(poses, sigma, P, priority=prio, bounds=bounds, margin=0.0)
        np.testing.assert_array_equal(zero.sigma, plain.sigma)
        assert zero.rounds == plain.rounds
        np.testing.assert_array_equal(decide('clf_ca', poses, P).sigma,
                                      decide('clf_ca', poses, P, shield_margin=0.0).sigma)


@pytest.mark.parametrize('integrator', ['exact', 'euler'])
@pytest.mark.parametrize('period', [P.T, 1.0])
def test_pairs_keep_d_safe_plus_two_margins_by_substeps(integrator, period):
    params = make_params(integrator, period)
    keep = D_SAFE + 2.0 * MARGIN
    rng = np.random.default_rng(21)
    demoted = 0
    for trial in range(30):
        n = int(rng.integers(2, 25))
        poses = dense_poses(n, 2000 + trial, spacing=keep, fill=rng.uniform(0.2, 0.4))
        if trial % 2:
            law = collision_avoidance_law(poses, params)
            sigma, prio = law.sigma, law.g
        else:
            sigma, prio = rng.random(n) < 0.8, rng.random(n)
        res = shield(poses, sigma, params, priority=prio, margin=MARGIN)
        check_invariant(poses, res, params, safety=keep)
        # The margin is the safety distance grown by two margins, nothing else.
        same = shield(poses, sigma, params, priority=prio, safety=keep)
        np.testing.assert_array_equal(res.sigma, same.sigma)
        exact = shield(poses, sigma, params, priority=prio)
        demoted += int((res.demoted & ~exact.demoted).sum())
    assert demoted > 0  # the margin demoted robots the exact shield let move


def test_true_paths_within_the_margin_keep_d_safe():
    """Pose errors up to the margin, per robot and per instant, cannot break d_safe."""
    rng = np.random.default_rng(8)
    keep = D_SAFE + 2.0 * MARGIN
    for trial in range(20):
        n = int(rng.integers(2, 20))
        measured = dense_poses(n, 3000 + trial, spacing=keep, fill=0.35)
        res = shield(measured, rng.random(n) < 0.8, P, margin=MARGIN)
        path = substeps(measured, res.sigma, P)[..., :2]
        angle = rng.uniform(-np.pi, np.pi, path.shape[:2])
        size = MARGIN * np.sqrt(rng.uniform(0.0, 1.0, path.shape[:2]))
        true = path + size[..., None] * np.stack([np.cos(angle), np.sin(angle)], -1)
        i, j = np.triu_indices(n, 1)
        d = np.hypot(*(true[:, i] - true[:, j]).transpose(2, 0, 1))
        assert d.min() >= D_SAFE - SLACK


def test_a_pair_just_outside_d_safe_is_stopped_only_with_the_margin():
    # Robot 0 heads straight at robot 1, which it would pass at d_safe + half a margin.
    poses = np.array([[0.0, 0.0, heading_for(np.pi)],
                      [-(D_SAFE + STEP + MARGIN), 0.0, 0.7]])
    sigma = np.array([True, False])
    assert not shield(poses, sigma, P).demoted.any()
    assert shield(poses, sigma, P, margin=MARGIN).demoted[0]
    assert decide('clf_ca', poses, P, shield_margin=MARGIN).demoted.sum() <= 1


@pytest.mark.parametrize('integrator', ['exact', 'euler'])
def test_bounds_keep_the_margin_by_substeps(integrator):
    params = make_params(integrator)
    bounds = Bounds(-0.4, 0.4, -0.4, 0.4, R)
    lo, hi = -0.4 + R + MARGIN, 0.4 - R - MARGIN
    rng = np.random.default_rng(5)
    stopped = 0
    for trial in range(200):
        # A robot near an edge, inside the rectangle less the margin, any heading.
        edge = rng.choice([lo, hi])
        xy = np.array([edge - np.sign(edge) * rng.uniform(0.0, 2.0 * STEP),
                       rng.uniform(lo, hi)])
        if rng.random() < 0.5:
            xy = xy[::-1]
        # and a second robot still at the centre.
        poses = np.array([[*xy, rng.uniform(-np.pi, np.pi)], [0.0, 0.0, 0.0]])
        sigma = np.array([True, False])
        res = shield(poses, sigma, params, bounds=bounds, margin=MARGIN)
        path = substeps(poses, res.sigma, params)[:, 0, :2]
        assert path.min() >= lo - SLACK and path.max() <= hi + SLACK
        exact = shield(poses, sigma, params, bounds=bounds)
        stopped += int(res.demoted[0] and not exact.demoted[0])
    assert stopped > 0  # some moves the exact rectangle allows, the margin forbids


@pytest.mark.parametrize('margin', [-1e-3, float('nan'), float('inf'), 'wide'])
def test_invalid_margin_raises(margin):
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    with pytest.raises(SwarmClfError):
        shield(poses, np.array([True, True]), P, margin=margin)
    with pytest.raises(SwarmClfError):
        decide('clf_ca', poses, P, shield_margin=margin)


def test_margin_without_the_shield_raises():
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    for strategy, flag in (('clf_ca', False), ('clf', None), ('sa', None)):
        with pytest.raises(SwarmClfError, match='shield_margin'):
            decide(strategy, poses, P, shield=flag, shield_margin=MARGIN)
        decide(strategy, poses, P, shield=flag, shield_margin=0.0)
