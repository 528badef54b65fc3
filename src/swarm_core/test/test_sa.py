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

"""Tests of the SA baseline: forward line-of-sight sensor and collision stop."""

from __future__ import annotations

import numpy as np
from swarm_core.dynamics import step
from swarm_core.initial import random_poses
from swarm_core.metrics import min_pair_distance
from swarm_core.params import SwarmParams
from swarm_core.sa import sa_modes, sa_shielded, sensor_readings

P = SwarmParams()
R = P.r


def _two(other, heading=0.0):
    return np.array([[0.0, 0.0, heading], [other[0], other[1], other[2] if len(other) > 2
                                           else 1.0]])


def reference_sensor(poses, r):
    """Ray-circle intersection by the quadratic |p_i + t e_i - p_k|^2 = r^2, t >= 0."""
    n = len(poses)
    out = np.zeros(n, dtype=bool)
    for i in range(n):
        e = np.array([np.cos(poses[i, 2]), np.sin(poses[i, 2])])
        for k in range(n):
            if k == i:
                continue
            q = poses[i, :2] - poses[k, :2]
            b = 2 * q @ e
            c = q @ q - r * r
            disc = b * b - 4 * c
            if disc < 0:
                continue
            t_far = (-b + np.sqrt(disc)) / 2
            if t_far >= 0:
                out[i] = True
    return out


def test_sensor_looks_forward_along_the_heading():
    # Robot 0 at the origin heading +x.
    assert sensor_readings(_two((1.0, 0.05)), P)[0]          # inside the ray's reach r
    assert not sensor_readings(_two((1.0, 0.06)), P)[0]      # misses by 5 mm
    assert sensor_readings(_two((25.0, 0.0)), P)[0]          # infinite range
    assert not sensor_readings(_two((-1.0, 0.0)), P)[0]      # behind: not seen
    assert not sensor_readings(_two((1.0, 0.0), heading=np.pi), P)[0]


def test_sensor_fires_mode_0_and_nothing_seen_gives_mode_1():
    seen = sa_modes(_two((1.0, 0.0, np.pi / 2)), P)
    assert not seen[0]          # robot 0 sees robot 1: rotate on the spot
    assert seen[1]              # robot 1 heads +y and sees nothing: roto-translate


def test_sensor_equals_ray_circle_reference():
    rng = np.random.default_rng(0)
    for _ in range(20):
        n = 8
        poses = np.column_stack((rng.uniform(-1, 1, (n, 2)), rng.uniform(-4, 4, n)))
        np.testing.assert_array_equal(sensor_readings(poses, P), reference_sensor(poses, R))


def test_robot_about_to_back_into_another_stops():
    # Mode 1 drives backwards: robot 1 behind robot 0 (not visible to robot 0's sensor).
    poses = np.array([[0.0, 0.0, 0.0], [-(2 * R + 0.003), 0.0, np.pi / 2]])
    assert not sensor_readings(poses, P)[0]
    moved = step(poses, np.array([True, False]), P)
    assert np.hypot(*(moved[0, :2] - poses[1, :2])) < 2 * R
    assert sa_shielded(poses, P).demoted[0]
    assert not sa_modes(poses, P)[0]


def test_moving_away_from_a_robot_in_contact_is_allowed():
    # Overlapping (d < 2 r), robot 1 off the ray, robot 0 backs away from it.
    poses = np.array([[0.0, 0.0, 0.0], [0.03, -0.105, np.pi / 2]])
    d0 = np.hypot(0.03, 0.105)
    assert d0 < 2 * R and not sensor_readings(poses, P)[0]
    moved = step(poses, np.array([True, False]), P)
    assert np.hypot(*(moved[0, :2] - poses[1, :2])) > d0
    assert not sa_shielded(poses, P).demoted[0]
    assert sa_modes(poses, P)[0]


def test_batch_and_blocks_equal_single_runs():
    rng = np.random.default_rng(1)
    batch = np.column_stack((rng.uniform(-0.5, 0.5, (60, 2)),
                             rng.uniform(-4, 4, 60))).reshape(5, 12, 3)
    modes = sa_modes(batch, P)
    assert modes.shape == (5, 12) and modes.dtype == np.bool_
    for b in range(5):
        np.testing.assert_array_equal(modes[b], sa_modes(batch[b], P))
        np.testing.assert_array_equal(modes[b], sa_modes(batch[b], P, block=1))


def test_robots_that_move_at_once_never_overlap():
    # Dense random swarms, every pair at least 2 r apart: after the SA step, and at every
    # sub-step of it, no two bodies overlap, with every robot moving as SA decided.
    rng = np.random.default_rng(7)
    fine = P.replace(T=P.T / 50)
    checked_moves = 0
    for trial in range(200):
        n = int(rng.integers(3, 16))
        poses = random_poses(n, seed=trial, width=0.6, height=0.6, min_spacing=2 * R,
                             params=P)
        sigma = sa_modes(poses, P)
        checked_moves += int(sigma.sum())
        now = poses
        for _ in range(50):
            now = step(now, sigma, fine)
            assert min_pair_distance(now) >= 2 * R - 1e-12
    assert checked_moves > 200  # the check covered real moves


def test_the_old_guard_would_have_let_two_movers_overlap():
    # Two robots side by side moving the same way, the rear one faster on its arc: each
    # step alone, against the other's current position, is fine; together they are not.
    rng = np.random.default_rng(3)
    found = 0
    for _ in range(20000):
        poses = np.array([[0.0, 0.0, rng.uniform(-np.pi, np.pi)],
                          [*rng.uniform(-0.125, 0.125, 2), rng.uniform(-np.pi, np.pi)]])
        if np.hypot(*poses[1, :2]) < 2 * R:
            continue
        both = step(poses, np.array([True, True]), P)
        alone0 = step(poses, np.array([True, False]), P)
        alone1 = step(poses, np.array([False, True]), P)
        joint_overlap = np.hypot(*(both[0, :2] - both[1, :2])) < 2 * R
        each_fine = (np.hypot(*(alone0[0, :2] - poses[1, :2])) >= 2 * R
                     and np.hypot(*(alone1[1, :2] - poses[0, :2])) >= 2 * R)
        if joint_overlap and each_fine:
            found += 1
            result = sa_shielded(poses, P)
            assert result.demoted.sum() == 1  # one of them waits, not both
            after = step(poses, result.sigma, P)
            assert np.hypot(*(after[0, :2] - after[1, :2])) >= 2 * R
    assert found > 0
