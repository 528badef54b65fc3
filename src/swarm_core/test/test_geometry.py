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

"""Tests of the yaw/quaternion conversions and of transmit_poses."""

from __future__ import annotations

import numpy as np
from swarm_core.geometry import quaternion_to_yaw, transmit_poses, wrap_angle, yaw_to_quaternion


def test_quaternion_is_unit_and_about_z():
    theta = np.linspace(-10, 10, 101)
    qx, qy, qz, qw = yaw_to_quaternion(theta)
    np.testing.assert_array_equal(qx, 0.0)
    np.testing.assert_array_equal(qy, 0.0)
    np.testing.assert_allclose(qx ** 2 + qy ** 2 + qz ** 2 + qw ** 2, 1.0, rtol=1e-15)


def test_round_trip_gives_the_wrapped_yaw():
    theta = np.linspace(-10, 10, 1001)
    back = quaternion_to_yaw(*yaw_to_quaternion(theta))
    assert np.all(back >= -np.pi) and np.all(back <= np.pi)
    diff = wrap_angle(back - theta)
    np.testing.assert_allclose(diff, 0.0, atol=1e-14)


def test_quaternion_to_yaw_of_known_rotations():
    assert quaternion_to_yaw(0.0, 0.0, 0.0, 1.0) == 0.0
    np.testing.assert_allclose(
        quaternion_to_yaw(0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)), np.pi / 2)


def test_transmit_poses_keeps_positions_and_copies():
    rng = np.random.default_rng(0)
    poses = np.column_stack((rng.normal(size=(5, 2)), rng.uniform(-20, 20, 5)))
    before = poses.copy()
    seen = transmit_poses(poses)
    np.testing.assert_array_equal(seen[:, :2], poses[:, :2])
    np.testing.assert_allclose(wrap_angle(seen[:, 2] - poses[:, 2]), 0.0, atol=1e-13)
    np.testing.assert_array_equal(poses, before)
    batch = np.stack([poses, poses])
    np.testing.assert_array_equal(transmit_poses(batch)[1], seen)


def test_wrap_angle_range():
    w = wrap_angle(np.array([-np.pi, np.pi, 3 * np.pi + 0.1, -7.0]))
    assert np.all(w >= -np.pi) and np.all(w < np.pi)
    np.testing.assert_allclose(w[2], -np.pi + 0.1)
