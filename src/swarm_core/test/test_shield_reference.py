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

"""The shield's demotions against the shield before issue 23, on many random states.

`reference_shield` is the shield as it was before its demotions were made incremental: it
demotes one robot per run and round and rescans every candidate pair each round. The
shield must give its strings, demotions and round counts exactly, on random, packed and
clustered states, with and without priorities (ties, NaN), batches, obstacles, the
rectangle, both integrators and other wheel speeds.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pytest
from scipy.spatial import cKDTree
from swarm_core.dynamics import step_unchecked
from swarm_core.initial import arena_for, random_poses
from swarm_core.laws import collision_avoidance_law
from swarm_core.params import SwarmParams
import swarm_core.shield as shield_module
from swarm_core.shield import Bounds, shield

P = SwarmParams()


def reference_shield(poses: np.ndarray, sigma: np.ndarray, params: SwarmParams, *,
                     priority: np.ndarray | None = None, safety: float | None = None,
                     obstacles: np.ndarray | None = None,
                     margins: np.ndarray | None = None,
                     bounds: Bounds | Sequence[float] | None = None
                     ) -> shield_module.ShieldResult:
    """Run the shield as it was before issue 23 (verbatim): the oracle of the rule."""
    safety = params.d_safe if safety is None else float(safety)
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
        leaving = shield_module._leaving(flat, moving, params,
                                         shield_module.validate_bounds(bounds))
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
    radius = safety + extra + 2.0 * reach + shield_module.TOLERANCE
    if obstacles is None:
        i, j = shield_module._candidates(flat, run, radius, n)
    else:
        tree = cKDTree(flat[:, :2])
        pairs = tree.query_pairs(radius, output_type='ndarray')
        pairs = pairs[pairs[:, 0] < n] if pairs.size else np.zeros((0, 2), np.int64)
        i, j = pairs[:, 0].astype(np.int64), pairs[:, 1].astype(np.int64)
    threshold = np.full(i.shape, safety)
    if obstacles is not None:
        obstacle_pair = j >= n
        threshold[obstacle_pair] += margins[j[obstacle_pair] - n]
    d0 = np.hypot(flat[i, 0] - flat[j, 0], flat[i, 1] - flat[j, 1])
    threshold = np.minimum(threshold, d0) - shield_module.TOLERANCE
    while True:
        move_all = np.zeros(total, dtype=np.bool_)
        move_all[:moving.size] = moving
        live = move_all[i] | move_all[j]
        if not live.any():
            break
        li, lj = i[live], j[live]
        end = step_unchecked(flat, move_all, params)
        dmin = shield_module.swept_min_distance(flat, end, move_all, li, lj, params)
        bad = dmin < threshold[live]
        if not bad.any():
            break
        rounds += 1
        bi, bj = li[bad], lj[bad]
        count = np.zeros(total)
        np.add.at(count, bi[move_all[bi]], 1.0)
        np.add.at(count, bj[move_all[bj]], 1.0)
        per_run = count[:moving.size].reshape(runs, n)
        worst = per_run.max(axis=1)
        key = np.where((per_run == worst[:, None]) & (per_run > 0),
                       prio[:moving.size].reshape(runs, n), -np.inf)
        # Runs without an unsafe pair demote nobody this round.
        pick = np.flatnonzero(worst > 0)
        choice = np.argmax(key[pick], axis=1)
        tie = np.isneginf(key[pick]).all(axis=1)
        if tie.any():  # every candidate has priority -inf (e.g. NaN g): lowest index
            choice[tie] = np.argmax(per_run[pick][tie] == worst[pick][tie, None], axis=1)
        moving[pick * n + choice] = False
    final = moving.reshape(shape)
    return shield_module.ShieldResult(final, wanted.reshape(shape) & ~final, rounds)


def _packed(n, spacing, rng):
    """Jittered hexagonal cluster of n robots at `spacing`, random headings."""
    side = int(np.ceil(np.sqrt(n))) + 2
    a, b = np.meshgrid(np.arange(side), np.arange(side))
    p = np.column_stack(((a + 0.5 * b).ravel(), (np.sqrt(3) / 2 * b).ravel())) * spacing
    p = p[np.argsort(((p - p.mean(axis=0)) ** 2).sum(axis=1))[:n]]
    p += rng.normal(scale=0.05 * spacing, size=p.shape)
    return np.column_stack((p, rng.uniform(-np.pi, np.pi, n)))


def _state(rng, n, kind):
    """Poses of one run: 'random' (i.i.d. in the arena of N), 'packed' or 'clustered'."""
    if kind == 'random':
        w, h = arena_for(n)
        scale = rng.uniform(0.2, 1.0)
        return random_poses(n, seed=int(rng.integers(1 << 30)), width=w * scale,
                            height=h * scale, min_spacing=0.0)
    if kind == 'packed':
        return _packed(n, rng.uniform(0.8, 1.3) * P.d_safe, rng)
    parts = [_packed(n // 4 + (k < n % 4), rng.uniform(0.8, 1.3) * P.d_safe, rng)
             for k in range(4)]
    for k, part in enumerate(parts):
        part[:, :2] += 1.2 * np.sqrt(n) * P.d_safe * np.array([k % 2, k // 2])
    return np.vstack(parts)


def _priority(rng, law_g, kind):
    """Priorities: None, the law's g, a few integer levels (many ties), or with NaN."""
    if kind == 'none':
        return None
    if kind == 'g':
        return law_g
    levels = rng.integers(0, 3, law_g.shape).astype(float)
    if kind == 'nan':
        levels[rng.random(law_g.shape) < 0.3] = np.nan
        levels[rng.random(law_g.shape) < 0.1] = np.inf
        levels[rng.random(law_g.shape) < 0.1] = -np.inf
    return levels


def _same(poses, sigma, params, **kwargs):
    """Assert the shield and the reference agree exactly; return the reference's result."""
    ref = reference_shield(poses, sigma, params, **kwargs)
    got = shield(poses, sigma, params, **kwargs)
    np.testing.assert_array_equal(got.sigma, ref.sigma)
    np.testing.assert_array_equal(got.demoted, ref.demoted)
    assert got.rounds == ref.rounds
    return ref


@pytest.mark.parametrize('kind', ['random', 'packed', 'clustered'])
@pytest.mark.parametrize('integrator', ['exact', 'euler'])
def test_many_states_demote_as_the_reference(kind, integrator):
    rng = np.random.default_rng({'random': 1, 'packed': 2, 'clustered': 3}[kind]
                                + 10 * (integrator == 'euler'))
    rounds = []
    for trial in range(30):
        wheels = (P.v_r1, P.v_l1) if trial % 3 else tuple(rng.uniform(-0.2, 0.2, 2))
        params = P.replace(integrator=integrator, v_r1=wheels[0], v_l1=wheels[1],
                           T=P.T if trial % 4 else float(rng.uniform(0.2, 1.5)))
        n = int(rng.choice([2, 7, 40, 64, 65, 150, 400]))
        poses = _state(rng, n, kind)
        law = collision_avoidance_law(poses, params)
        for prio in ('none', 'g', 'ties', 'nan'):
            sigma = law.sigma if trial % 2 else rng.random(n) < 0.8
            ref = _same(poses, sigma, params, priority=_priority(rng, law.g, prio))
            rounds.append(ref.rounds)
    assert max(rounds) >= 5 and min(rounds) == 0  # both many demotions and none occur


def test_batches_demote_as_the_reference():
    rng = np.random.default_rng(4)
    rounds = []
    for trial in range(12):
        n = int(rng.choice([5, 30, 80, 200]))
        b = int(rng.integers(2, 5))
        poses = np.stack([_state(rng, n, ('random', 'packed', 'clustered')[(trial + k) % 3])
                          for k in range(b)])
        sigma = rng.random((b, n)) < 0.8
        prio = rng.integers(0, 4, (b, n)).astype(float) if trial % 2 else None
        rounds.append(_same(poses, sigma, P, priority=prio).rounds)
    assert max(rounds) >= 5


def test_obstacles_bounds_and_safety_demote_as_the_reference():
    rng = np.random.default_rng(5)
    demoted = 0
    for trial in range(24):
        n = int(rng.choice([6, 50, 120]))
        poses = _state(rng, n, ('random', 'packed', 'clustered')[trial % 3])
        sigma = rng.random(n) < 0.9
        prio = rng.normal(size=n)
        lo, hi = poses[:, :2].min(axis=0), poses[:, :2].max(axis=0)
        kwargs = {}
        if trial % 2:
            m = int(rng.integers(1, 10))
            kwargs['obstacles'] = rng.uniform(lo, hi, (m, 2))
            kwargs['margins'] = rng.uniform(0.0, 0.05, m)
        if trial % 3:
            shrink = rng.uniform(0.0, 0.3) * (hi - lo)
            kwargs['bounds'] = Bounds(lo[0] + shrink[0], hi[0] - shrink[0],
                                      lo[1] + shrink[1], hi[1] - shrink[1], 0.01)
        if trial % 4 == 0:
            kwargs['safety'] = float(rng.uniform(0.5, 2.0) * P.d_safe)
        ref = _same(poses, sigma, P, priority=prio, **kwargs)
        demoted += int(ref.demoted.sum())
    assert demoted > 50


def test_the_issue_23_start_demotes_as_the_reference():
    # The uniformly random start of issue 23 (N = 1000, seed 909090): about 100 rounds.
    w, h = arena_for(1000)
    poses = random_poses(1000, seed=909090, width=w, height=h, min_spacing=0.0)
    law = collision_avoidance_law(poses, P)
    ref = _same(poses, law.sigma, P, priority=law.g)
    assert ref.rounds > 50
