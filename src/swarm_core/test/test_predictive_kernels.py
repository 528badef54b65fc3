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

"""The compiled predictive search against the NumPy one, on many states.

The string must be the NumPy law's exactly (every variant, batches, targets, pole pairs,
lattices with exact ties); g must agree to its rounding bounds, and be infinite exactly
where NumPy's is. Runs the compiled bounds cannot decide go to NumPy: both paths are
exercised and checked.
"""

from __future__ import annotations

import numpy as np
import pytest
from swarm_core.dynamics import step_unchecked
from swarm_core.initial import arena_for, random_poses
from swarm_core.laws import collision_avoidance_law
from swarm_core.params import SwarmClfError, SwarmParams
from swarm_core.predictive import ORDERS, predictive_law, STARTS
from swarm_core.predictive_kernels import descend
from swarm_core.strategies import decide

P = SwarmParams()
VARIANTS = [(s, o, m) for s in STARTS for o in ORDERS for m in (True, False)]


def _hexagon(rings, spacing, seed):
    """Hexagonal cluster of 1 + 3 rings (rings + 1) robots, random headings."""
    rng = np.random.default_rng(seed)
    pts = [(a, b) for a in range(-rings, rings + 1) for b in range(-rings, rings + 1)
           if abs(a + b) <= rings]
    xy = np.array([(a + 0.5 * b, np.sqrt(3.0) / 2.0 * b) for a, b in pts]) * spacing
    return np.column_stack([xy, rng.uniform(-np.pi, np.pi, len(xy))])


def _state(rng, kind, n):
    """Poses: i.i.d. (pole pairs), spaced at d_safe or d_bar, or a jittered lattice."""
    if kind == 'lattice':
        rings = max(1, int(np.sqrt(n / 3.0)))
        poses = _hexagon(rings, rng.uniform(0.9, 1.6) * P.d_bar, int(rng.integers(1 << 30)))
        poses[:, :2] += rng.normal(scale=1e-3, size=(len(poses), 2))
        return poses
    w, h = arena_for(n)
    spacing = {'iid': 0.0, 'safe': P.d_safe, 'bar': P.d_bar}[kind]
    scale = rng.uniform(0.15, 1.0) if spacing == 0.0 else 1.0
    return random_poses(n, seed=int(rng.integers(1 << 30)), width=w * scale,
                        height=h * scale, min_spacing=spacing)


def _same(poses, target=None, **kwargs):
    """Assert the compiled and the NumPy law agree; return the NumPy result."""
    ref = predictive_law(poses, P, target, kernel='numpy', **kwargs)
    got = predictive_law(poses, P, target, kernel='numba', **kwargs)
    np.testing.assert_array_equal(got.sigma, ref.sigma)
    finite = np.isfinite(ref.g)
    np.testing.assert_array_equal(np.isfinite(got.g), finite)
    np.testing.assert_array_equal(got.g[~finite], ref.g[~finite])
    scale = np.abs(ref.g[finite]).max(initial=0.0)
    assert np.abs(got.g[finite] - ref.g[finite]).max(initial=0.0) <= 1e-10 * scale
    return ref


def _unsure(poses, target=None, start='sign', order='best', monotone=True):
    """Whether the compiled search hands this single run to NumPy."""
    law = collision_avoidance_law(poses, P, target)
    stay = poses[None, :, :2].copy()
    move = step_unchecked(poses[None], np.ones((1, len(poses)), np.bool_), P)[..., :2]
    tgt = None if target is None else np.asarray(target, float).reshape(1, 2)
    return bool(descend(stay, move, law.sigma[None], tgt, start=start, order=order,
                        monotone=monotone, d_bar=P.d_bar, d_min=P.d_min,
                        period=P.T)[2][0])


@pytest.mark.parametrize('kind', ['iid', 'safe', 'bar', 'lattice'])
def test_many_states_give_the_numpy_strings(kind):
    rng = np.random.default_rng({'iid': 1, 'safe': 2, 'bar': 3, 'lattice': 4}[kind])
    moved = 0
    for trial in range(16):
        n = int(rng.choice([2, 3, 7, 30, 64, 150]))
        poses = _state(rng, kind, n)
        target = rng.uniform(-1.0, 1.0, 2) if trial % 3 == 0 else None
        for start, order, monotone in VARIANTS:
            ref = _same(poses, target, start=start, order=order, monotone=monotone)
            moved += int(ref.sigma.sum())
    assert moved > 100


def test_the_compiled_search_decides_generic_states_itself():
    # Not a fallback in disguise: on generic states no run goes to NumPy.
    rng = np.random.default_rng(5)
    for kind in ('iid', 'safe', 'bar'):
        for _ in range(4):
            poses = _state(rng, kind, 200)
            assert not _unsure(poses)
            assert not _unsure(poses, start='zero', order='index')


def test_exact_ties_go_to_numpy_and_still_agree():
    # Two mirror-image robots have exactly equal gains in NumPy: the compiled bounds
    # cannot order them, so the run is searched with NumPy.
    poses = np.array([[-0.2, 0.0, np.pi], [0.2, 0.0, 0.0]])
    assert _unsure(poses, start='zero')
    _same(poses, start='zero')


def test_batches_equal_single_runs():
    rng = np.random.default_rng(6)
    poses = np.stack([_state(rng, kind, 40) for kind in ('iid', 'safe', 'bar', 'iid')])
    # A run with an exact tie, searched with NumPy, inside a batch.
    poses[1, :2] = [[-0.2, 0.0, np.pi], [0.2, 0.0, 0.0]]
    poses[1, 2:, :2] += 50.0
    target = rng.uniform(-1.0, 1.0, (4, 2))
    batch = predictive_law(poses, P, target, kernel='numba')
    ref = _same(poses, target)
    np.testing.assert_array_equal(batch.sigma, ref.sigma)
    for b in range(4):
        one = predictive_law(poses[b], P, target[b], kernel='numba')
        np.testing.assert_array_equal(one.sigma, batch.sigma[b])
        np.testing.assert_array_equal(one.g, batch.g[b])


def test_the_issue_23_start_gives_the_numpy_string():
    w, h = arena_for(1000)
    poses = random_poses(1000, seed=909090, width=w, height=h, min_spacing=0.0)
    ref = _same(poses)
    assert 0 < ref.sigma.sum() < 1000
    assert not _unsure(poses)


def test_decide_picks_the_kernel():
    rng = np.random.default_rng(7)
    poses = _state(rng, 'safe', 100)
    ref = decide('clf_predictive', poses, P, kernel='numpy')
    got = decide('clf_predictive', poses, P)
    np.testing.assert_array_equal(got.sigma, ref.sigma)
    with pytest.raises(SwarmClfError):
        predictive_law(poses, P, kernel='fast')
