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

"""Tests of the collision shield: its invariant, checked by sub-stepping, and its choices.

Every safety claim is checked independently of the shield's closed forms: the period is
cut into many sub-steps (sub-arcs of `step` for the exact integrator, points of the
straight segment for Euler) and every pair is measured at every sub-step.
"""

from __future__ import annotations

import numpy as np
import pytest
from shield_cases import (check_invariant, D_SAFE, dense_poses, heading_for, hexagon, make_params,
                          P, positions_at, R, SLACK, squeezed, STEP, substeps, swept_pairs, WHEELS,
                          worst_distance)
from swarm_core.dynamics import step, step_unchecked
from swarm_core.laws import collision_avoidance_law
from swarm_core.metrics import min_pair_distance
from swarm_core.rollout import rollout
import swarm_core.shield as shield_module
from swarm_core.shield import DENSE_MAX_N, shield, swept_min_distance
from swarm_core.strategies import decide


# -- 1. the invariant after one decision -------------------------------------------------


@pytest.mark.parametrize('integrator', ['exact', 'euler'])
@pytest.mark.parametrize('period', [P.T, 1.0])
def test_random_dense_states_stay_safe(integrator, period):
    params = make_params(integrator, period)
    rng = np.random.default_rng(11)
    moves = demoted = crossed = 0
    for trial in range(40):
        n = int(rng.integers(2, 30))
        poses = dense_poses(n, 1000 + trial, fill=rng.uniform(0.2, 0.4))
        for strategy in ('clf_ca', 'clf_track'):
            target = rng.uniform(-0.5, 0.5, 2) if strategy == 'clf_track' else None
            res = decide(strategy, poses, params, target)
            check_invariant(poses, res, params)
            law = decide(strategy, poses, params, target, shield=False)
            np.testing.assert_array_equal(res.demoted, law.sigma & ~res.sigma)
            moves += int(res.sigma.sum())
            demoted += int(res.demoted.sum())
            crossed += worst_distance(poses, law.sigma, params, 20) < D_SAFE - SLACK
    assert moves > 100 and demoted > 0  # the shield let moves through and stopped some
    if period == 1.0:
        assert crossed > 0  # the same check catches the paper's law


@pytest.mark.parametrize('integrator', ['exact', 'euler'])
def test_squeezed_robot_stays_safe(integrator):
    params = make_params(integrator)
    rng = np.random.default_rng(5)
    crossed = 0
    for _ in range(60):
        poses = squeezed(rng, params)
        res = decide('clf_ca', poses, params)
        check_invariant(poses, res, params)
        law = decide('clf_ca', poses, params, shield=False)
        crossed += worst_distance(poses, law.sigma, params, 20) < params.d_min
    assert crossed > 5


@pytest.mark.parametrize('integrator', ['exact', 'euler'])
@pytest.mark.parametrize('period', [P.T, 1.0])
def test_hexagonal_clusters_stay_safe(integrator, period):
    params = make_params(integrator, period)
    for seed, rings in enumerate((1, 2, 3, 4)):
        poses = hexagon(rings, D_SAFE * (1.0 + 1e-9), seed)
        for target in (None, np.array([0.4, -0.3])):
            res = decide('clf_ca', poses, params, target)
            check_invariant(poses, res, params)
            assert res.sigma.any()  # some robot still moves (outwards)


def test_pairs_exactly_at_d_safe():
    # At exactly d_min the law's g is +-inf: the robot leaves iff its move separates.
    for direction in np.linspace(-np.pi, np.pi, 37):
        poses = np.array([[0.0, 0.0, heading_for(direction)], [D_SAFE, 0.0, 1.3]])
        assert np.hypot(*poses[1, :2]) == D_SAFE
        res = decide('clf_ca', poses, P)
        check_invariant(poses, res, P)
        lowest, _ = swept_pairs(poses, np.array([True, False]), P)
        if lowest[0] >= D_SAFE:  # the move separates: nothing stops it
            assert not res.demoted.any()
        if np.cos(direction) < -0.5:  # straight away from the neighbour
            assert res.sigma[0]


@pytest.mark.parametrize('integrator', ['exact', 'euler'])
def test_hexagonal_lattice_with_rounding_below_d_safe(integrator):
    # The lattice at exactly d_safe puts some pairs a rounding error inside d_min, where
    # the paper's weight attracts: such pairs must not come any closer.
    params = make_params(integrator)
    for seed in range(4):
        poses = hexagon(3, D_SAFE, seed)
        with np.errstate(invalid='ignore'):  # opposite poles: g = NaN, mode 0
            res = decide('clf_ca', poses, params)
        lowest, start = swept_pairs(poses, res.sigma, params)
        assert (lowest >= np.minimum(start, D_SAFE) - SLACK).all()


@pytest.mark.parametrize('integrator', ['exact', 'euler'])
@pytest.mark.parametrize('period', [P.T, 1.0])
def test_large_swarms_use_the_kd_tree_and_stay_safe(integrator, period):
    params = make_params(integrator, period)
    moves = demoted = 0
    for seed, n in enumerate((DENSE_MAX_N + 1, 120, 200)):
        assert n > DENSE_MAX_N
        poses = dense_poses(n, 50 + seed, fill=0.35)
        res = decide('clf_ca', poses, params)
        assert worst_distance(poses, res.sigma, params) >= D_SAFE - SLACK
        moves += int(res.sigma.sum())
        demoted += int(res.demoted.sum())
    poses = hexagon(8, D_SAFE * (1.0 + 1e-9), 3)  # 217 robots
    res = decide('clf_track', poses, params, np.array([1.0, 0.0]))
    assert worst_distance(poses, res.sigma, params) >= D_SAFE - SLACK
    assert moves > 30 and demoted + int(res.demoted.sum()) > 0


@pytest.mark.parametrize('wheels', WHEELS)
def test_other_wheel_speeds_stay_safe(wheels):
    params = make_params('exact', 1.0, wheels)
    for seed in range(6):
        poses = dense_poses(20, 300 + seed, fill=0.3)
        sigma = np.random.default_rng(seed).random(20) < 0.7
        res = shield(poses, sigma, params)
        check_invariant(poses, res, params)


@pytest.mark.parametrize('n', [12, DENSE_MAX_N + 16])
def test_batches_give_the_strings_of_single_runs(n):
    batch = np.stack([dense_poses(n, 700 + b, fill=0.35) for b in range(4)])
    batch[1] = hexagon(2, D_SAFE * (1.0 + 1e-9), 1)[:n] if n <= 19 else batch[1]
    batch[2, :, :2] += 5.0  # runs far apart in space must not see each other
    target = np.array([[0.2, 0.1], [0.0, 0.0], [5.0, 5.0], [-1.0, 0.5]])
    for params in (P, make_params('euler', 1.0)):
        for strategy in ('clf_ca', 'clf_track'):
            res = decide(strategy, batch, params, target)
            assert res.demoted.any()
            for b in range(len(batch)):
                one = decide(strategy, batch[b], params, target[b])
                np.testing.assert_array_equal(res.sigma[b], one.sigma)
                np.testing.assert_array_equal(res.demoted[b], one.demoted)


def test_kd_tree_candidates_give_the_strings_of_all_pairs(monkeypatch):
    rng = np.random.default_rng(12)
    cases = [(dense_poses(n, 600 + n, fill=0.35), rng.random(n) < 0.8) for n in (70, 150)]
    batch = np.stack([dense_poses(90, 650 + b, fill=0.35) for b in range(3)])
    cases.append((batch, rng.random((3, 90)) < 0.8))
    for params in (P, make_params('exact', 1.0), make_params('euler', 0.3)):
        tree = [shield(poses, sigma, params) for poses, sigma in cases]
        with monkeypatch.context() as patch:
            patch.setattr(shield_module, 'DENSE_MAX_N', 10 ** 6)
            every = [shield(poses, sigma, params) for poses, sigma in cases]
        assert any(res.demoted.any() for res in tree)
        for one, other in zip(tree, every):
            np.testing.assert_array_equal(one.sigma, other.sigma)
            assert one.rounds == other.rounds


def test_batch_runs_do_not_interact_even_when_they_overlap_in_space():
    # Run 1 is run 0 moved by a few mm: as one swarm they would collide, as runs not.
    base = dense_poses(40, 9, fill=0.35)
    batch = np.stack([base, base + [0.003, 0.0, 0.0]])
    sigma = np.ones((2, 40), dtype=bool)
    res = shield(batch, sigma, P)
    alone = shield(base, sigma[0], P)
    np.testing.assert_array_equal(res.sigma[0], alone.sigma)
    np.testing.assert_array_equal(res.sigma[1], alone.sigma)


# -- 2. many steps -----------------------------------------------------------------------


@pytest.mark.parametrize('integrator', ['exact', 'euler'])
@pytest.mark.parametrize('period', [P.T, 0.1])
def test_rollout_never_goes_below_d_safe(integrator, period):
    params = make_params(integrator, period)
    for seed in (21, 22):
        poses0 = dense_poses(50, seed, fill=0.3)
        traj = rollout(poses0, params, 'clf_ca', 250)
        assert min_pair_distance(traj.poses).min() >= D_SAFE - SLACK
        if period > P.T:  # pairs reach d_safe and the shield has to act
            assert traj.demoted.sum() > 50
        # Between the sampled states too, every period with the string it applied.
        fine = [substeps(traj.poses[k], traj.modes[k], params, 10)[1:]
                for k in range(0, 250, 5)]
        assert min_pair_distance(np.concatenate(fine)).min() >= D_SAFE - SLACK


def test_the_paper_law_crosses_d_min_in_one_step_and_the_shield_does_not():
    # Robot 0 between A (0.05 r outside d_min) and B (0.02 r outside, pushing harder):
    # the law backs it towards A, and one period covers 0.102 r.
    poses = np.array([[0.0, 0.0, heading_for(np.pi)],
                      [-(P.d_min + 0.05 * R), 0.0, np.pi / 2],
                      [P.d_min + 0.02 * R, 0.0, np.pi / 2]])
    law = decide('clf_ca', poses, P, shield=False)
    assert law.g[0] < 0.0 and law.sigma[0]
    assert min_pair_distance(step(poses, law.sigma, P)) < P.d_min
    res = decide('clf_ca', poses, P)
    assert res.demoted[0] and not res.sigma[0]
    check_invariant(poses, res, P)
    traj = rollout(poses, P, 'clf_ca', 30)
    assert min_pair_distance(traj.poses).min() >= D_SAFE - SLACK
    free = rollout(poses, P, 'clf_ca', 1, shield=False)
    assert min_pair_distance(free.poses[1]) < P.d_min


# -- 3. the closed form against brute force ----------------------------------------------


def _brute_min(start, moving, i, j, params, k1=801, k2=201):
    """Sample the minimum over [0, T], refined at each local minimum; add its error bound."""
    taus = np.linspace(0.0, params.T, k1)
    path = positions_at(start, moving, taus, params)
    d = np.hypot(path[:, i, 0] - path[:, j, 0], path[:, i, 1] - path[:, j, 1])
    out = d.min(axis=0)
    h1 = taus[1]
    for p in range(len(i)):
        s = d[:, p]
        local = np.flatnonzero((s[1:-1] < s[:-2]) & (s[1:-1] <= s[2:])) + 1
        for m in local:
            fine = np.linspace(taus[m - 1], taus[m + 1], k2)
            q = positions_at(start, moving, fine, params)
            out[p] = min(out[p], np.hypot(*(q[:, i[p]] - q[:, j[p]]).T).min())
    speed = 2.0 * abs(params.v_t1)
    return out, speed * 2.0 * h1 / (k2 - 1) + 1e-12


def _random_pairs(rng, params, count):
    """Draw start poses (2 count, 3) of pairs (2p, 2p + 1) and their modes, all mixes."""
    scale = 0.3 + 2.0 * min(abs(params.v_t1) * params.T, 2.0 * abs(params.R1))
    start = np.column_stack([rng.uniform(-scale, scale, (2 * count, 2)),
                             rng.uniform(-np.pi, np.pi, 2 * count)])
    moving = rng.random(2 * count) < 0.6
    moving[:8] = [True, True, True, False, False, True, False, False]
    start[1, 2] = start[0, 2]  # same heading: constant distance on equal arcs
    start[3, :2] = start[2, :2]  # coincident start
    start[9, 2] = start[8, 2] + np.pi
    return start, moving


@pytest.mark.parametrize('integrator', ['exact', 'euler'])
@pytest.mark.parametrize('period', [P.T, 1.0, 15.0])
def test_swept_min_distance_against_brute_force(integrator, period):
    rng = np.random.default_rng(int(period * 1000) + len(integrator))
    for wheels in WHEELS:
        params = make_params(integrator, period, wheels)
        start, moving = _random_pairs(rng, params, 25)
        end = step_unchecked(start, moving, params)
        np.testing.assert_allclose(
            positions_at(start, moving, np.array([period]), params)[0], end[:, :2],
            rtol=0.0, atol=1e-14)
        i, j = np.arange(0, len(start), 2), np.arange(1, len(start), 2)
        formula = swept_min_distance(start, end, moving, i, j, params)
        brute, bound = _brute_min(start, moving, i, j, params)
        assert (formula <= brute + 1e-12).all(), (wheels, np.max(formula - brute))
        assert (formula >= brute - bound).all(), (wheels, np.max(brute - formula))
        np.testing.assert_allclose(swept_min_distance(start, end, moving, j, i, params),
                                   formula, rtol=0.0, atol=1e-12)
        still = ~moving[i] & ~moving[j]
        d0 = np.hypot(*(start[i, :2] - start[j, :2]).T)
        np.testing.assert_array_equal(formula[still], d0[still])


@pytest.mark.parametrize('dv, inside', [(1e-15, 1e-5), (1e-9, 1e-9)])
def test_nearly_straight_arcs_are_still_exact(dv, inside):
    # A robot passes a still one; at mid-period it is `inside` within d_safe of it.
    params = P.replace(v_l1=P.v_r1 + dv)
    step_length = abs(params.v_t1) * params.T
    passed = []
    for direction in np.linspace(-np.pi, np.pi, 40, endpoint=False):
        e = np.array([np.cos(direction), np.sin(direction)])
        middle = np.array([0.3, 0.7]) + 0.5 * step_length * e
        other = middle + (D_SAFE - inside) * np.array([-e[1], e[0]])
        poses = np.array([[0.3, 0.7, heading_for(direction, params)], [*other, 0.0]])
        lowest, start = swept_pairs(poses, np.array([True, False]), params, 100)
        assert start[0] >= D_SAFE and lowest[0] < D_SAFE - 0.5 * inside  # it cuts in
        passed.append(bool(shield(poses, np.array([True, False]), params).sigma[0]))
    assert not any(passed)


# -- 4. which robots are demoted ---------------------------------------------------------


def test_all_mode_0_is_returned_unchanged():
    for seed in range(10):
        poses = dense_poses(30, seed, fill=0.4)
        sigma = np.zeros(30, dtype=bool)
        res = shield(poses, sigma, P)
        np.testing.assert_array_equal(res.sigma, sigma)
        assert not res.demoted.any() and res.rounds == 0


def test_a_mover_heading_into_a_still_robot_is_demoted():
    for gap, expected in ((D_SAFE + 0.5 * STEP, True), (D_SAFE + 1.5 * STEP, False)):
        poses = np.array([[0.0, 0.0, heading_for(np.pi)], [-gap, 0.0, 0.7]])
        res = shield(poses, np.array([True, False]), P)
        assert res.demoted.tolist() == [expected, False]
        assert res.sigma.tolist() == [not expected, False]
        assert res.rounds == int(expected)


def _head_on(params=P):
    """Place two movers closing head-on: unsafe together, safe if either waits."""
    gap = D_SAFE + 1.5 * abs(params.v_t1) * params.T
    return np.array([[0.0, 0.0, heading_for(np.pi, params)],
                     [-gap, 0.0, heading_for(0.0, params)]])


@pytest.mark.parametrize('integrator', ['exact', 'euler'])
def test_of_two_conflicting_movers_the_larger_priority_waits(integrator):
    params = make_params(integrator)
    poses = _head_on(params)
    both = np.array([True, True])
    for alone in ([True, False], [False, True]):
        check_invariant(poses, shield(poses, np.array(alone), params), params)
        assert not shield(poses, np.array(alone), params).demoted.any()
    for priority, waits in (([-1.0, -2.0], 0), ([-2.0, -1.0], 1), ([-1.0, -1.0], 0),
                            (None, 0), ([np.nan, -5.0], 1), ([-np.inf, -5.0], 1)):
        res = shield(poses, both, params, priority=priority)
        assert res.demoted.tolist() == [waits == 0, waits == 1], priority
        assert res.rounds == 1
        check_invariant(poses, res, params)


@pytest.mark.parametrize('period', [P.T, 0.3])
def test_decide_passes_the_law_coefficients_as_priority(period):
    params = make_params(T=period)
    differs = 0
    for seed in range(30):
        poses = dense_poses(25, 500 + seed, fill=0.4)
        law = collision_avoidance_law(poses, params)
        res = decide('clf_ca', poses, params)
        safe = shield(poses, law.sigma, params, priority=law.g)
        np.testing.assert_array_equal(res.sigma, safe.sigma)
        np.testing.assert_array_equal(res.demoted, safe.demoted)
        np.testing.assert_array_equal(res.g, law.g)
        assert res.v_dot == pytest.approx(np.where(res.sigma, law.g, 0.0).sum())
        other = shield(poses, law.sigma, params, priority=-law.g)
        differs += not np.array_equal(other.sigma, safe.sigma)
    if period > P.T:
        assert differs > 0  # the priority does decide who waits


def test_a_robot_in_two_unsafe_pairs_waits_first():
    # Robots 1 and 2 close on robot 0 from +-60 degrees ahead of its move: each pair is
    # unsafe only with both moving, so demoting robot 0 alone suffices, whatever g says.
    gap = D_SAFE + 1.2 * STEP
    ahead = [np.pi + a for a in (np.pi / 3, -np.pi / 3)]
    poses = np.array([[0.0, 0.0, heading_for(np.pi)]]
                     + [[gap * np.cos(a), gap * np.sin(a), heading_for(a + np.pi)]
                        for a in ahead])
    res = shield(poses, np.ones(3, dtype=bool), P, priority=[-9.0, -1.0, -1.0])
    assert res.demoted.tolist() == [True, False, False]
    check_invariant(poses, res, P)


def test_pairs_already_closer_than_d_safe_may_only_separate():
    d0 = 2.05 * R
    assert 2 * R < d0 < D_SAFE
    toward = np.array([[0.0, 0.0, heading_for(0.0)], [d0, 0.0, 0.3]])
    away = np.array([[0.0, 0.0, heading_for(np.pi)], [d0, 0.0, 0.3]])
    assert shield(toward, np.array([True, False]), P).demoted[0]
    assert not shield(away, np.array([True, False]), P).demoted.any()
    # Both moving: apart is fine, together towards each other both wait.
    apart = np.array([[0.0, 0.0, heading_for(np.pi)], [d0, 0.0, heading_for(0.0)]])
    assert not shield(apart, np.ones(2, dtype=bool), P).demoted.any()
    closing = np.array([[0.0, 0.0, heading_for(0.0)], [d0, 0.0, heading_for(np.pi)]])
    assert shield(closing, np.ones(2, dtype=bool), P).demoted.all()
    # Random close pairs: whatever is allowed never brings the pair closer.
    rng = np.random.default_rng(4)
    for _ in range(200):
        d = rng.uniform(1.9 * R, D_SAFE)
        poses = np.array([[0.0, 0.0, rng.uniform(-4, 4)], [d, 0.0, rng.uniform(-4, 4)]])
        res = shield(poses, rng.random(2) < 0.8, P)
        lowest, start = swept_pairs(poses, res.sigma, P, 20)
        assert lowest[0] >= start[0] - SLACK


def test_obstacles_with_margins_keep_robots_away():
    poses = np.array([[0.0, 0.0, heading_for(np.pi)], [1.0, 1.0, 0.0]])
    sigma = np.array([True, False])
    obstacle = np.array([[-(D_SAFE + 1.5 * STEP), 0.0]])
    assert not shield(poses, sigma, P, obstacles=obstacle).demoted.any()
    assert shield(poses, sigma, P, obstacles=obstacle, margins=[STEP]).demoted[0]
    assert shield(poses, sigma, P, obstacles=obstacle - [STEP, 0.0],
                  margins=[1.6 * STEP]).demoted[0]
    assert not shield(poses, sigma, P, obstacles=obstacle - [STEP, 0.0],
                      margins=[1.4 * STEP]).demoted.any()
    with pytest.raises(ValueError, match='single run'):
        shield(np.stack([poses, poses]), np.stack([sigma, sigma]), P, obstacles=obstacle)
    # Random swarms among random obstacles: no robot comes within d_safe + margin.
    rng = np.random.default_rng(8)
    for seed in range(20):
        everything = dense_poses(25, 900 + seed, fill=0.3)
        poses, points = everything[:18], everything[18:, :2]
        margins = rng.uniform(0.0, 2.0 * STEP, len(points))
        # Start outside each obstacle's own zone: drop robots that are too close.
        near = np.hypot(*(poses[:, None, :2] - points[None]).transpose(2, 0, 1))
        poses = poses[(near >= D_SAFE + margins).all(axis=1)]
        res = shield(poses, np.ones(len(poses), dtype=bool), make_params(T=0.3),
                     obstacles=points, margins=margins)
        path = substeps(poses, res.sigma, make_params(T=0.3), 30)[..., :2]
        gap = np.hypot(*(path[:, :, None] - points[None, None]).transpose(3, 0, 1, 2))
        assert (gap >= D_SAFE + margins - SLACK).all()


def test_demoted_is_what_was_wanted_and_refused():
    rng = np.random.default_rng(2)
    for seed in range(30):
        n = int(rng.integers(2, 90))
        poses = dense_poses(n, 400 + seed, fill=0.4)
        sigma = rng.random(n) < rng.random()
        priority = rng.normal(size=n)
        res = shield(poses, sigma, make_params(T=0.3), priority=priority)
        assert not (res.sigma & ~sigma).any()  # never turns a mode-0 robot into mode 1
        np.testing.assert_array_equal(res.demoted, sigma & ~res.sigma)
        assert res.rounds == res.demoted.sum()  # one robot per round in a single run


def test_robots_far_from_everyone_are_never_demoted():
    params = make_params(T=1.0)
    reach = abs(params.v_t1) * params.T
    rng = np.random.default_rng(6)
    for seed in range(10):
        cluster = hexagon(2, D_SAFE * (1.0 + 1e-9), seed)
        loners = np.column_stack([
            10.0 + (D_SAFE + 2.0 * reach + 0.01) * np.arange(5), np.full(5, 3.0),
            rng.uniform(-np.pi, np.pi, 5)])
        poses = np.vstack([cluster, loners])
        res = shield(poses, np.ones(len(poses), dtype=bool), params)
        assert res.demoted[:len(cluster)].any()
        assert not res.demoted[len(cluster):].any()


def test_safety_argument_overrides_d_safe():
    poses = np.array([[0.0, 0.0, heading_for(np.pi)], [-(3.0 * R + 0.5 * STEP), 0.0, 0.7]])
    sigma = np.array([True, False])
    assert not shield(poses, sigma, P).demoted.any()
    assert shield(poses, sigma, P, safety=3.0 * R).demoted[0]
    assert shield(poses, sigma, P.replace(d_safe=3.0 * R)).demoted[0]
    assert decide('clf_ca', poses, P.replace(d_safe=3.0 * R)).demoted.sum() <= 1
