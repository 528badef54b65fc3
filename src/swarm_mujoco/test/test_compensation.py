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

"""Latency compensated on the physics: the compensated bound, and no contact with it.

The controller's plant_latency brings the late poses forward through the bits it sent
(`swarm_core.latency.PlantLatency`); the prediction is then latency + 1 periods of the
model from the measured pose, and `declared_pose_error(..., compensated=True)` bounds its
error. As in test_robust_shield, the candidate string is every robot in mode 1 at every
period, so that only the shield keeps a dense swarm apart; here the poses are 2 periods
late with 2 mm of noise.
"""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest
from swarm_core.initial import random_poses
from swarm_core.latency import PlantLatency
from swarm_core.metrics import min_pair_distance
from swarm_core.params import SwarmParams
from swarm_core.shield import shield
from swarm_mujoco.mismatch import declared_pose_error, period_errors
from swarm_mujoco.model import MujocoSwarm

P = SwarmParams()
NOISE = 0.002


def dense_start(n: int, seed: int, spacing: float) -> np.ndarray:
    """Return poses `spacing` apart in a square of 0.3 of the hexagonal density.

    As test_robust_shield's (not imported: that module needs the plant node).
    """
    side = np.sqrt(n * np.sqrt(3.0) / 2.0 / 0.3) * spacing
    return random_poses(n, seed=seed, width=side, height=side, min_spacing=spacing,
                        params=P)


@pytest.mark.parametrize('latency', [1, 2])
@pytest.mark.parametrize('noise', [0.0, NOISE])
def test_the_compensated_bound_covers_the_measured_compensated_mismatch(latency, noise):
    compensated = declared_pose_error(P, latency, noise, compensated=True)
    late = declared_pose_error(P, latency, noise)
    assert compensated < late  # latency v_max T of motion is predicted, not absorbed
    for seed in range(3):
        errors = period_errors(P, periods=150, seed=seed, latency=latency, noise_xy=noise,
                               compensate=True)
        worst = float(errors['position'].max())
        assert worst <= compensated
        assert worst > 0.35 * compensated  # a bound, if a worst case of L + 1 periods
        # The same periods (same modes and noise) without compensation err more.
        plain = period_errors(P, periods=150, seed=seed, latency=latency, noise_xy=noise)
        assert worst < 0.8 * float(plain['position'].max())


def test_without_latency_compensation_changes_nothing():
    plain = period_errors(P, periods=60, seed=1, noise_xy=NOISE)
    compensated = period_errors(P, periods=60, seed=1, noise_xy=NOISE, compensate=True)
    for name in ('position', 'heading'):
        np.testing.assert_array_equal(plain[name], compensated[name])
    assert declared_pose_error(P, 0, NOISE, compensated=True) == declared_pose_error(P, 0, NOISE)


def compensated_run(n: int, seed: int, margin: float, latency: int, compensate: bool,
                    periods: int = 300) -> tuple[float, int]:
    """Drive every robot in mode 1 through the shield, on late, noisy poses.

    With `compensate`, the shield decides on the poses brought forward through the bits
    sent, as controller_node's plant_latency does.

    Returns:
        The least distance between robot centres at the ends of the periods [m], and
        the number of MuJoCo contact steps between robot discs.

    """
    swarm = MujocoSwarm(dense_start(n, seed, P.d_safe + 2.0 * margin), P)
    noise = np.random.default_rng([seed, 1])
    order = np.random.default_rng(seed)
    late = deque([swarm.poses] * latency, maxlen=latency)
    brought = PlantLatency(P, latency if compensate else 0, n)
    measured, closest = swarm.poses, np.inf
    for _ in range(periods):
        bits = shield(brought.predict(measured), np.ones(n, dtype=bool), P,
                      priority=order.random(n), margin=margin).sigma
        brought.record(bits)
        true = swarm.apply(bits)
        closest = min(closest, float(min_pair_distance(true[None])[0]))
        measured = late[0] + noise.uniform(-1.0, 1.0, true.shape) * [NOISE, NOISE, 0.0]
        late.append(true)
    return closest, swarm.contacts.count


@pytest.mark.parametrize('seed', [0, 1])
def test_compensation_with_the_compensated_margin_keeps_the_discs_apart(seed):
    latency, n = 2, 8
    margin = declared_pose_error(P, latency, NOISE, compensated=True)
    closest, contacts = compensated_run(n, seed, margin, latency, compensate=True)
    assert contacts == 0 and closest >= 2.0 * P.r
    # The margin is needed: the exact shield on the poses brought forward lets discs
    # touch, if far less often than on the late poses themselves.
    _, touching = compensated_run(n, seed, 0.0, latency, compensate=True)
    _, late_touching = compensated_run(n, seed, 0.0, latency, compensate=False)
    assert 0 < touching < late_touching
