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

"""Tests of the switched unicycle dynamics (eq. 2-5): exact arcs, Euler, batches."""

from __future__ import annotations

import numpy as np
import pytest
from swarm_core.dynamics import step, velocity, wheel_speeds
from swarm_core.params import SwarmClfError, SwarmParams

EXACT = SwarmParams()
EULER = SwarmParams(integrator='euler')


def _random_state(rng, n=7):
    poses = np.column_stack((rng.uniform(-1, 1, (n, 2)), rng.uniform(-4, 4, n)))
    modes = rng.random(n) < 0.5
    return poses, modes


def test_wheel_speeds_follow_eq_3():
    v_r, v_l = wheel_speeds(np.array([False, True]), EXACT)
    np.testing.assert_array_equal(v_r, [-0.2, -0.2])
    np.testing.assert_array_equal(v_l, [0.2, -0.14])


def test_velocity_is_eq_2():
    poses = np.array([[0.0, 0.0, 0.3], [1.0, 2.0, -1.2]])
    f = velocity(poses, np.array([False, True]), EXACT)
    np.testing.assert_allclose(f[0], [0.0, 0.0, (-0.2 - 0.2) / 0.105])
    v = (-0.2 - 0.14) / 2
    np.testing.assert_allclose(f[1], [v * np.cos(-1.2), v * np.sin(-1.2), -0.06 / 0.105])


def test_mode_0_rotates_on_the_spot():
    poses = np.array([[0.3, -0.2, 1.0], [1.0, 1.0, 0.0]])
    out = step(poses, np.array([False, False]), EXACT)
    np.testing.assert_array_equal(out[:, :2], poses[:, :2])
    np.testing.assert_allclose(out[:, 2], poses[:, 2] + EXACT.omega0 * EXACT.T, rtol=1e-15)


def test_exact_mode_1_stays_on_its_icr_circle():
    # The ICR is at p + R1 (-sin th, cos th); the exact step keeps the distance R1.
    rng = np.random.default_rng(1)
    poses = np.column_stack((rng.uniform(-1, 1, (20, 2)), rng.uniform(-4, 4, 20)))
    p = EXACT
    icr = poses[:, :2] + p.R1 * np.column_stack((-np.sin(poses[:, 2]), np.cos(poses[:, 2])))
    out = poses
    for _ in range(50):
        out = step(out, np.ones(20, dtype=bool), p)
    np.testing.assert_allclose(np.hypot(*(out[:, :2] - icr).T), abs(p.R1), rtol=1e-12)
    icr_after = out[:, :2] + p.R1 * np.column_stack((-np.sin(out[:, 2]), np.cos(out[:, 2])))
    np.testing.assert_allclose(icr_after, icr, atol=1e-12)
    np.testing.assert_allclose(out[:, 2], poses[:, 2] + 50 * p.omega1 * p.T, rtol=1e-13)


def test_exact_matches_finely_substepped_euler():
    rng = np.random.default_rng(2)
    poses, modes = _random_state(rng, 9)
    modes[:2] = True
    exact = poses
    for _ in range(5):
        exact = step(exact, modes, EXACT)
    errors = []
    for m in (256, 512, 1024):
        fine = EULER.replace(T=EXACT.T / m)
        approx = poses
        for _ in range(5 * m):
            approx = step(approx, modes, fine)
        errors.append(np.abs(approx - exact).max())
    # Euler is first order: the error halves with the sub-step, towards zero, and stays
    # within the leading-order bound |v| |omega| t h / 2 of a circular arc (t = 5 T).
    bound = 0.5 * abs(EXACT.v_t1 * EXACT.omega1) * (5 * EXACT.T) * (EXACT.T / 1024)
    assert errors[-1] <= 1.01 * bound
    assert errors[-1] < 3e-7
    assert errors[0] / errors[1] == pytest.approx(2.0, rel=0.05)
    assert errors[1] / errors[2] == pytest.approx(2.0, rel=0.05)


def test_euler_is_one_forward_euler_step():
    rng = np.random.default_rng(3)
    poses, modes = _random_state(rng)
    out = step(poses, modes, EULER)
    np.testing.assert_allclose(out, poses + EULER.T * velocity(poses, modes, EULER),
                               rtol=1e-15, atol=1e-17)


def test_exact_straight_line_limit():
    # omega1 = 0 (equal wheel speeds): the exact step must be a straight segment.
    p = SwarmParams(v_r1=-0.2, v_l1=-0.2)
    poses = np.array([[0.0, 0.0, 0.7], [1.0, 0.0, -2.0]])
    out = step(poses, np.array([True, True]), p)
    expected = poses[:, :2] + (-0.2 * p.T) * np.column_stack((np.cos(poses[:, 2]),
                                                              np.sin(poses[:, 2])))
    np.testing.assert_allclose(out[:, :2], expected, rtol=1e-15)


@pytest.mark.parametrize('params', [EXACT, EULER])
def test_batch_equals_single_runs_bit_for_bit(params):
    rng = np.random.default_rng(4)
    batch = np.stack([_random_state(rng)[0] for _ in range(5)])
    modes = rng.random((5, 7)) < 0.5
    out = step(batch, modes, params)
    for b in range(5):
        np.testing.assert_array_equal(out[b], step(batch[b], modes[b], params))


def test_step_is_pure_and_reproducible():
    rng = np.random.default_rng(5)
    poses, modes = _random_state(rng)
    before = poses.copy()
    a = step(poses, modes, EXACT)
    b = step(poses, modes, EXACT)
    np.testing.assert_array_equal(poses, before)
    np.testing.assert_array_equal(a, b)
    assert a is not poses


def test_theta_is_not_wrapped():
    poses = np.array([[0.0, 0.0, 100.0], [1.0, 0.0, -100.0]])
    out = step(poses, np.array([False, True]), EXACT)
    assert out[0, 2] < 100.0 and abs(out[0, 2]) > np.pi


def test_step_validates_inputs():
    with pytest.raises(SwarmClfError, match='modes shape'):
        step(np.zeros((3, 3)), np.zeros(2, dtype=bool), EXACT)
    with pytest.raises(SwarmClfError, match='finite'):
        step(np.array([[0, 0, np.nan], [1, 1, 0]]), np.zeros(2, dtype=bool), EXACT)
