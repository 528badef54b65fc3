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

"""PlantLatency: a kinematic plant's late poses brought forward are its poses of now.

The plant of these tests is the kinematic model itself, publishing at step k its pose of
step k - L (its initial pose before step L), as mujoco_plant's pose_latency does.
"""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest
from swarm_core.dynamics import step
from swarm_core.initial import random_poses
from swarm_core.latency import PlantLatency
from swarm_core.params import SwarmClfError, SwarmParams
from swarm_core.strategies import decide

N = 8
STEPS = 150


def late_loop(params: SwarmParams, latency: int, seed: int, compensate: bool):
    """Run clf_ca on a kinematic plant whose poses are `latency` steps late.

    Returns:
        (true, predicted, bits): the true poses (STEPS, N, 3), what the law decided on
        (STEPS, N, 3) and its bits (STEPS, N).

    """
    true = random_poses(N, seed=seed, width=0.9, height=0.9, params=params)
    late = deque([true] * latency, maxlen=latency or None)
    brought = PlantLatency(params, latency if compensate else 0, N)
    published = true
    out = ([], [], [])
    for _ in range(STEPS):
        seen = brought.predict(published)
        bits = decide('clf_ca', seen, params).sigma
        brought.record(bits)
        for record, value in zip(out, (true, seen, bits)):
            record.append(value)
        true = step(true, bits, params)
        if latency:
            published = late[0]
            late.append(true)
        else:
            published = true
    true_poses, seen_poses, all_bits = (np.stack(values) for values in out)
    return true_poses, seen_poses, all_bits


@pytest.mark.parametrize('integrator', ['exact', 'euler'])
@pytest.mark.parametrize('latency', [1, 2, 3])
def test_late_poses_brought_forward_are_the_true_poses(integrator, latency):
    params = SwarmParams(integrator=integrator)
    true, seen, bits = late_loop(params, latency, seed=latency, compensate=True)
    # Bit for bit: the same steps with the same bits, in the same order.
    np.testing.assert_array_equal(seen, true)
    # So the decisions are those on the true poses, and the run is the ideal one.
    ideal_true, _, ideal_bits = late_loop(params, 0, seed=latency, compensate=False)
    np.testing.assert_array_equal(bits, ideal_bits)
    np.testing.assert_array_equal(true, ideal_true)
    assert bits.any() and not bits.all()


def test_without_compensation_the_late_poses_decide_otherwise():
    params = SwarmParams()
    _, _, late_bits = late_loop(params, 2, seed=2, compensate=False)
    _, _, ideal_bits = late_loop(params, 0, seed=2, compensate=False)
    assert (late_bits != ideal_bits).any()


def test_a_subset_of_robots_is_brought_forward_with_its_own_bits():
    params = SwarmParams()
    poses = random_poses(N, seed=0, params=params)
    brought = PlantLatency(params, 2, N)
    assert brought.periods == 0
    np.testing.assert_array_equal(brought.predict(poses), poses)  # the robots stood still
    first = np.arange(N) % 2 == 0
    brought.record(first)
    brought.hold()  # a step without bits: the robots kept the previous ones
    brought.record(~first)  # the oldest (first) falls out: latency 2
    assert brought.periods == 2
    robots = np.array([1, 4, 6])
    expected = step(step(poses, first, params), ~first, params)[robots]
    np.testing.assert_array_equal(brought.predict(poses[robots], robots), expected)
    brought.reset()
    np.testing.assert_array_equal(brought.predict(poses), poses)


def test_zero_latency_passes_the_poses_and_bad_input_is_refused():
    params = SwarmParams()
    poses = random_poses(N, seed=1, params=params)
    none = PlantLatency(params, 0, N)
    none.record(np.ones(N, dtype=bool))
    np.testing.assert_array_equal(none.predict(poses), poses)
    with pytest.raises(SwarmClfError, match='plant_latency'):
        PlantLatency(params, -1, N)
    with pytest.raises(SwarmClfError, match='plant_latency'):
        PlantLatency(params, 1.5, N)
    brought = PlantLatency(params, 1, N)
    with pytest.raises(SwarmClfError):
        brought.predict(poses[:3], np.array([0, 1, N]))
    with pytest.raises(SwarmClfError):
        brought.predict(np.full((N, 3), np.nan))
    with pytest.raises(SwarmClfError):
        brought.record(np.ones(N - 1, dtype=bool))
