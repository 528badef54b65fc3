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
from swarm_core import kernels
from swarm_core.dynamics import step_unchecked
from swarm_core.initial import arena_for, random_poses
from swarm_core.laws import _setup, _tracking, collision_avoidance_law
from swarm_core.params import SwarmClfError, SwarmParams
from swarm_core.predictive import ORDERS, predictive_law, STARTS
from swarm_core.predictive_kernels import descend, neighbours, sign_start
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


def _sign_start(poses, target=None):
    """Return the compiled search's own sign-rule start (sigma, V), as predictive_law does."""
    p, e, tgt = _setup(poses, target)
    flat = np.asarray(poses, float).reshape(-1, p.shape[-2], 3)
    nb, n = flat.shape[:2]
    stay = np.ascontiguousarray(flat[..., :2])
    move = step_unchecked(flat, np.ones((nb, n), np.bool_), P)[..., :2]
    h, vo, h_tol = _tracking(p, e, tgt, P.v_t1)
    h = np.broadcast_to(h, p.shape[:-1]).reshape(nb, n)
    h_tol = np.broadcast_to(h_tol, p.shape[:-1]).reshape(nb, n)
    sigma, vpair = sign_start(stay, e.reshape(nb, n, 2), h, h_tol, neighbours(stay, move, P.d_bar),
                              d_bar=P.d_bar, d_min=P.d_min, v_t=P.v_t1)
    return sigma.reshape(p.shape[:-1]), vpair.reshape(p.shape[:-2]) + vo


@pytest.mark.parametrize('kind', ['iid', 'safe', 'bar', 'lattice'])
def test_the_search_starts_from_clf_cas_string(kind):
    # The start is summed once per unordered pair on the search's candidate pairs, not
    # by the law: its string must be the NumPy law's bit for bit, its V the law's to
    # rounding (pole pairs, targets, batches).
    rng = np.random.default_rng({'iid': 11, 'safe': 12, 'bar': 13, 'lattice': 14}[kind])
    for trial in range(8):
        n = int(rng.choice([2, 7, 64, 300]))
        poses = _state(rng, kind, n)
        if trial % 4 == 3:
            poses = np.stack([poses, _state(rng, kind, len(poses))])
        target = rng.uniform(-1.0, 1.0, 2) if trial % 2 else None
        ref = collision_avoidance_law(poses, P, target, kernel='numpy')
        sigma, v = _sign_start(poses, target)
        np.testing.assert_array_equal(sigma, ref.sigma)
        ref_v = np.atleast_1d(ref.v)
        v = np.atleast_1d(v)
        finite = np.isfinite(ref_v)
        np.testing.assert_array_equal(np.isfinite(v), finite)
        np.testing.assert_allclose(v[finite], ref_v[finite], rtol=1e-12, atol=0.0)


def test_uncertain_start_rows_are_summed_as_numpy_sums_them(monkeypatch):
    # The middle robot of a symmetric row has g = 0 (a tie, mode 0), and robots at
    # exactly d_min have infinite terms: the bounds cannot decide them, so they are summed
    # again exactly, and the strings stay NumPy's.
    calls = []
    exact_rows = kernels.exact_rows

    def spy(px, py, ex, ey, rows, *args):
        calls.append(np.array(rows))
        return exact_rows(px, py, ex, ey, rows, *args)

    monkeypatch.setattr(kernels, 'exact_rows', spy)
    row = np.array([[-0.3, 0.0, 0.0], [0.0, 0.0, 0.5 * np.pi], [0.3, 0.0, np.pi]])
    pole = np.array([[0.0, 0.0, 0.0], [P.d_min, 0.0, 0.0], [0.0, 1.0, 1.0],
                     [0.0, 1.0 + P.d_min, -2.0]])
    # The row inside a point-symmetric crowd: g = 0 in exact arithmetic, its rounding
    # within the bounds.
    far = random_poses(40, seed=16, width=4.0, height=4.0, min_spacing=P.d_bar)
    far[:, :2] += 10.0
    crowd = np.concatenate([row, far, far * [-1.0, -1.0, 1.0]])
    for poses in (row, pole, crowd):
        calls.clear()
        sigma, _ = _sign_start(poses)
        assert calls and calls[0].size
        np.testing.assert_array_equal(sigma, collision_avoidance_law(poses, P,
                                                                     kernel='numpy').sigma)
        _same(poses)


def test_the_tree_kernel_still_searches_from_its_own_law():
    # kernel 'tree' starts from the tree code's string (the law is called); from all
    # mode 0 the string does not depend on the start and is NumPy's.
    rng = np.random.default_rng(18)
    poses = _state(rng, 'safe', 200)
    ref = predictive_law(poses, P, kernel='numpy', start='zero')
    got = predictive_law(poses, P, kernel='tree', start='zero')
    np.testing.assert_array_equal(got.sigma, ref.sigma)
    tree = collision_avoidance_law(poses, P, kernel='tree')
    assert predictive_law(poses, P, kernel='tree').v == tree.v
