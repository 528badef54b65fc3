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

"""Tests of the strategy registry and `decide`."""

from __future__ import annotations

import numpy as np
import pytest
from swarm_core.laws import collision_avoidance_law, finish, LawResult, plain_law
from swarm_core.params import SwarmClfError, SwarmParams
from swarm_core.predictive import predictive_law
from swarm_core.sa import sa_modes
from swarm_core.shield import shield
from swarm_core.strategies import (decide, get_strategy, markdown_table, needs_target, register,
                                   REGISTRY, shield_applies, STRATEGIES, Strategy, unregister,
                                   validate_strategy)

P = SwarmParams()
POSES = np.array([[0.0, 0.0, 0.1], [0.3, 0.1, 2.0], [-0.2, 0.4, -1.0], [0.5, -0.5, 3.0]])
TARGET = np.array([1.0, -0.5])


BUILT_IN = {  # name: (shielded, needs_target, has_v)
    'clf': (False, False, True), 'clf_ca': (True, False, True), 'clf_track': (True, True, True),
    'clf_predictive': (True, False, True), 'sa': (False, False, False)}


def test_registry():
    assert list(STRATEGIES) == list(REGISTRY) == list(BUILT_IN)
    for name, (shielded, target, has_v) in BUILT_IN.items():
        record = get_strategy(name)
        assert (record.name, record.shielded, record.needs_target, record.has_v) == \
            (name, shielded, target, has_v)
        assert record.description and '\n' not in record.description
        assert needs_target(name) is target
    assert validate_strategy('sa') == 'sa'
    with pytest.raises(SwarmClfError, match='strategy'):
        validate_strategy('pso')
    # Readers of recorded names: an unknown or missing strategy shows no target.
    assert not needs_target('pso') and not needs_target(None)
    with pytest.raises(TypeError):
        REGISTRY['pso'] = REGISTRY['sa']


def test_has_v_is_what_decide_returns():
    for name in STRATEGIES:
        res = decide(name, POSES, P, TARGET)
        assert bool(np.isfinite(res.v)) is get_strategy(name).has_v, name
        assert bool(np.isfinite(res.g).all()) is get_strategy(name).has_v, name
        assert bool(np.isnan(res.v_dot)) is not get_strategy(name).has_v, name


def test_the_core_owns_the_shield_rule():
    # True (as None) shields exactly the shielded strategies and is ignored by the others.
    rng = np.random.default_rng(0)
    crowded = np.column_stack([rng.uniform(-0.3, 0.3, (8, 2)), rng.uniform(-np.pi, np.pi, 8)])
    for name in STRATEGIES:
        record = get_strategy(name)
        on, default = decide(name, crowded, P, TARGET, shield=True), \
            decide(name, crowded, P, TARGET)
        off = decide(name, crowded, P, TARGET, shield=False)
        np.testing.assert_array_equal(on.sigma, default.sigma)
        assert shield_applies(name, True) is shield_applies(name, None) is record.shielded
        assert not shield_applies(name, False)
        if record.shielded:
            assert on.demoted.any() and not off.demoted.any(), name
        elif record.has_v:
            np.testing.assert_array_equal(on.sigma, off.sigma)
            assert not on.demoted.any()
    # The shield is ignored for 'clf' (before, shield=True shielded clf too: it would
    # demote some of these robots).
    law = decide('clf', crowded, P, shield=False)
    np.testing.assert_array_equal(decide('clf', crowded, P, shield=True).sigma, law.sigma)
    assert shield(crowded, law.sigma, P, priority=law.g).demoted.any()
    box = (-1.0, 1.0, -1.0, 1.0)
    decide('clf_ca', crowded, P, shield=True, bounds=box)
    with pytest.raises(SwarmClfError, match='only with the shield'):
        decide('clf', crowded, P, shield=True, bounds=box)


def _throwaway_law(poses, params, target, *, kernel, obstacles, margins):
    """Mode 1 for the even robots, g = -1 there; V = target x (to see the target)."""
    n = poses.shape[-2]
    g = np.where(np.arange(n) % 2 == 0, -1.0, 1.0)
    return finish(g, float(target[0]), g < 0)


def test_a_strategy_registered_at_run_time_is_decided_and_listed():
    record = Strategy('h1_throwaway', _throwaway_law, shielded=False, needs_target=True,
                      has_v=True, description='a throwaway of the registry test')
    try:
        assert register(record) is record
        assert 'h1_throwaway' in STRATEGIES and STRATEGIES[-1] == 'h1_throwaway'
        assert validate_strategy('h1_throwaway') == 'h1_throwaway'
        res = decide('h1_throwaway', POSES, P, TARGET)
        assert isinstance(res, LawResult)
        assert res.sigma.tolist() == [True, False, True, False] and res.v == 1.0
        assert res.v_dot == -2.0
        with pytest.raises(SwarmClfError, match="target.*'h1_throwaway'"):
            decide('h1_throwaway', POSES, P)
        assert '| `h1_throwaway` | no | yes | yes | a throwaway of the registry test |' in \
            markdown_table().splitlines()
        with pytest.raises(SwarmClfError, match='not registered yet'):
            register(record)
    finally:
        unregister('h1_throwaway')
    assert 'h1_throwaway' not in STRATEGIES and list(STRATEGIES) == list(BUILT_IN)
    with pytest.raises(SwarmClfError, match='strategy'):
        decide('h1_throwaway', POSES, P, TARGET)


@pytest.mark.parametrize('name', ['', 'Clf', 'clf+comp', '1clf', 'clf ca', None])
def test_bad_names_are_refused(name):
    with pytest.raises(SwarmClfError, match='strategy name'):
        register(Strategy(name, _throwaway_law, shielded=False,
                          needs_target=False, has_v=True, description='bad'))
    assert list(STRATEGIES) == list(BUILT_IN)


def test_a_law_must_be_callable_and_a_record_a_strategy():
    with pytest.raises(SwarmClfError, match='law'):
        register(Strategy('h1_bad', None, shielded=False,
                          needs_target=False, has_v=True, description='bad'))
    with pytest.raises(SwarmClfError, match='Strategy'):
        register('h1_bad')
    assert 'h1_bad' not in STRATEGIES


def test_each_strategy_dispatches_to_its_law():
    np.testing.assert_array_equal(decide('clf', POSES, P).g, plain_law(POSES, P).g)
    np.testing.assert_array_equal(decide('clf', POSES, P, TARGET).g,
                                  plain_law(POSES, P, TARGET).g)
    np.testing.assert_array_equal(decide('clf_ca', POSES, P).g,
                                  collision_avoidance_law(POSES, P).g)
    np.testing.assert_array_equal(decide('clf_track', POSES, P, TARGET).g,
                                  collision_avoidance_law(POSES, P, TARGET).g)
    assert not np.array_equal(decide('clf_track', POSES, P, TARGET).g,
                              decide('clf_ca', POSES, P).g)
    law = predictive_law(POSES, P)
    shielded = decide('clf_predictive', POSES, P)
    np.testing.assert_array_equal(shielded.g, law.g)
    np.testing.assert_array_equal(decide('clf_predictive', POSES, P, shield=False).sigma,
                                  law.sigma)
    assert get_strategy('clf_predictive').shielded


def test_sa_has_no_lyapunov_function():
    res = decide('sa', POSES, P)
    np.testing.assert_array_equal(res.sigma, sa_modes(POSES, P))
    assert np.isnan(res.g).all() and np.isnan(res.v) and np.isnan(res.v_dot)
    batch = decide('sa', np.stack([POSES, POSES]), P)
    assert batch.sigma.shape == (2, 4) and batch.v.shape == (2,)


def test_clf_track_needs_a_target():
    with pytest.raises(SwarmClfError, match='target'):
        decide('clf_track', POSES, P)


def test_the_kernel_is_passed_to_the_law_and_checked():
    poses = np.random.default_rng(3).uniform(-1, 1, (80, 3))
    for kernel in ('numpy', 'numba', 'tree'):
        np.testing.assert_array_equal(
            decide('clf_ca', poses, P, shield=False, kernel=kernel).g,
            collision_avoidance_law(poses, P, kernel=kernel).g)
    for strategy in STRATEGIES:
        with pytest.raises(SwarmClfError, match='kernel'):
            decide(strategy, POSES, P, TARGET, kernel='gpu')
