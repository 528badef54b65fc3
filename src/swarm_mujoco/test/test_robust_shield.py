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

"""The robust shield on the physics plant: the declared bound, and no contact with it.

The candidate string is the worst the shield can meet: every robot in mode 1 (circles of
radius v_t1 / omega1 = 0.3 m) at every period, so that only the shield keeps a dense
swarm apart. Poses reach the shield one period late and with 2 mm of uniform noise, as
mujoco_plant's pose_latency 1 and pose_noise_xy 0.002 give them. With the margin set to
mujoco_plant's declared_pose_error no disc touches another; the exact shield (margin 0)
lets them touch in the same runs, so the margin is needed, not only sufficient. (The
clf_ca law itself keeps robots near d_min and beyond, so its runs touch neither way.)
"""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest
from swarm_core.initial import random_poses
from swarm_core.metrics import min_pair_distance
from swarm_core.params import SwarmParams
from swarm_core.shield import shield
from swarm_mujoco.mismatch import declared_pose_error, MODEL_POSITION_ERROR, period_errors
from swarm_mujoco.model import MujocoSwarm
from test_plant_node import run_plant

P = SwarmParams()
LATENCY, NOISE = 1, 0.002


def dense_start(n: int, seed: int, spacing: float) -> np.ndarray:
    """Return poses `spacing` apart in a square of 0.3 of the hexagonal density."""
    side = np.sqrt(n * np.sqrt(3.0) / 2.0 / 0.3) * spacing
    return random_poses(n, seed=seed, width=side, height=side, min_spacing=spacing,
                        params=P)


def test_declared_pose_error_adds_latency_and_noise_to_the_model_error():
    v_max, w_max = abs(P.v_t1), abs(P.omega0)
    assert declared_pose_error(P) == MODEL_POSITION_ERROR
    late = declared_pose_error(P, latency=2) - MODEL_POSITION_ERROR
    assert late == pytest.approx(2 * P.T * (v_max + w_max * v_max * P.T))
    noisy = declared_pose_error(P, noise_xy=0.002, noise_theta=0.01) - MODEL_POSITION_ERROR
    assert noisy == pytest.approx(np.sqrt(2.0) * 0.002 + 0.01 * v_max * P.T)
    assert declared_pose_error(P, 1, NOISE) == pytest.approx(0.01374, abs=1e-5)


@pytest.mark.parametrize('latency, noise', [(0, 0.0), (LATENCY, NOISE)])
def test_the_declared_bound_covers_the_measured_mismatch(latency, noise):
    errors = period_errors(P, periods=150, seed=4, latency=latency, noise_xy=noise)
    worst = float(errors['position'].max())
    declared = declared_pose_error(P, latency, noise)
    assert worst <= declared
    assert worst > 0.5 * declared  # a bound, but not a loose one


def shielded_run(n: int, seed: int, margin: float, periods: int = 300) -> tuple[float, int]:
    """Drive every robot in mode 1 through the shield, on late and noisy poses.

    Returns:
        The least distance between robot centres at the ends of the periods [m], and
        the number of MuJoCo contact steps between robot discs.

    """
    swarm = MujocoSwarm(dense_start(n, seed, P.d_safe + 2.0 * margin), P)
    noise = np.random.default_rng([seed, 1])
    order = np.random.default_rng(seed)
    late = deque([swarm.poses] * LATENCY, maxlen=LATENCY)
    measured, closest = swarm.poses, np.inf
    for _ in range(periods):
        bits = shield(measured, np.ones(n, dtype=bool), P, priority=order.random(n),
                      margin=margin).sigma
        true = swarm.apply(bits)
        closest = min(closest, float(min_pair_distance(true[None])[0]))
        measured = late[0] + noise.uniform(-1.0, 1.0, true.shape) * [NOISE, NOISE, 0.0]
        late.append(true)
    return closest, swarm.contacts.count


@pytest.mark.parametrize('n, seed', [(8, 0), (12, 1)])
def test_the_robust_shield_keeps_the_physical_discs_apart(n, seed):
    margin = declared_pose_error(P, LATENCY, NOISE)
    closest, contacts = shielded_run(n, seed, margin)
    assert contacts == 0 and closest >= 2.0 * P.r
    exact_closest, exact_contacts = shielded_run(n, seed, 0.0)
    assert exact_contacts > 0 and exact_closest < 2.0 * P.r  # the margin is needed


def plant_run(n: int, start: np.ndarray, margin: float) -> dict:
    """Run mujoco_plant, late and noisy, under the shield of all mode 1; return its info."""
    order = np.random.default_rng(3)

    def choose(k: int, poses: np.ndarray) -> np.ndarray:
        return shield(poses, np.ones(n, dtype=bool), P, priority=order.random(n),
                      margin=margin).sigma

    seen = run_plant(choose, n=n, duration=5.0, seed=3, pose_latency=LATENCY,
                     pose_noise_xy=NOISE, initial_poses=start.ravel().tolist())[1]
    assert sum(b.sum() for b in seen.bits) > n * 10  # robots moved, not all stood still
    info: dict = seen.infos[-1]['mujoco']
    return info


def test_the_plant_declares_its_bound_and_the_shield_holds_on_it():
    n = 8
    margin = declared_pose_error(P, LATENCY, NOISE)
    start = dense_start(n, 3, P.d_safe + 2.0 * margin)
    info = plant_run(n, start, margin)
    assert info['declared_pose_error'] == margin
    assert info['declared_pose_error_compensated'] == declared_pose_error(
        P, LATENCY, NOISE, compensated=True) < margin
    assert info['contacts']['count'] == 0
    assert plant_run(n, start, 0.0)['contacts']['count'] > 0  # the exact shield touches
