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

"""Wheel odometry: exact on ideal encoders, close on the physics, drifting with slip."""

from __future__ import annotations

import numpy as np
import pytest
from swarm_core.dynamics import step, wheel_speeds
from swarm_core.initial import random_poses
from swarm_core.params import SwarmClfError, SwarmParams
from swarm_mujoco.model import MujocoSwarm
from swarm_mujoco.odometry import WheelOdometry

P = SwarmParams()
N = 6
RHO = 0.016

#: Measured over 3 s of held modes on the physics (seed 3, no contact): 7.2 mm and
#: 0.037 rad; the bounds leave a margin, and a wheel mix-up exceeds them many times.
POSITION_BOUND = 0.02
HEADING_BOUND = 0.1


def errors(estimate: np.ndarray, true: np.ndarray) -> tuple[float, float]:
    """Return the largest position [m] and heading [rad] error over the robots."""
    return (float(np.hypot(*(estimate[:, :2] - true[:, :2]).T).max()),
            float(np.abs(estimate[:, 2] - true[:, 2]).max()))


def test_ideal_encoders_give_the_kinematic_model():
    poses = random_poses(N, seed=1, params=P)
    angles = np.zeros((N, 2))
    odometry = WheelOdometry(poses, angles, RHO, P.d_iw)
    rng = np.random.default_rng(0)
    for _ in range(50):
        modes = rng.random(N) < 0.5
        v_r, v_l = wheel_speeds(modes, P)
        angles = angles + np.column_stack([v_r, v_l]) * P.T / RHO
        poses = step(poses, modes, P)
        np.testing.assert_allclose(odometry.update(angles, P.T), poses, atol=1e-12)
        np.testing.assert_allclose(odometry.twist[:, 0], 0.5 * (v_r + v_l), atol=1e-12)
        np.testing.assert_allclose(odometry.twist[:, 1], (v_r - v_l) / P.d_iw, atol=1e-12)


def test_odometry_follows_the_physics_without_slip_and_not_with_the_wheels_swapped():
    swarm = MujocoSwarm(random_poses(N, seed=3, params=P), P)
    odometry = WheelOdometry(swarm.poses, swarm.wheel_angles(), RHO, P.d_iw)
    swapped = WheelOdometry(swarm.poses, swarm.wheel_angles()[:, ::-1], RHO, P.d_iw)
    modes = np.arange(N) % 2 == 1  # held: half spin on the spot, half back on an arc
    worst, worst_swapped = np.zeros(2), np.zeros(2)
    for _ in range(int(round(3.0 / P.T))):
        true = swarm.apply(modes)
        worst = np.maximum(worst, errors(odometry.update(swarm.wheel_angles(), P.T), true))
        worst_swapped = np.maximum(worst_swapped, errors(
            swapped.update(swarm.wheel_angles()[:, ::-1], P.T), true))
    assert swarm.contacts.count == 0
    assert worst[0] < POSITION_BOUND and worst[1] < HEADING_BOUND
    assert worst_swapped[0] > 10 * POSITION_BOUND and worst_swapped[1] > 10 * HEADING_BOUND


def test_odometry_drifts_when_the_wheels_slip():
    # Robots 0 and 1 back into each other (mode 1) and push on with their wheels slipping.
    start = np.array([[0.0, 0.0, 0.0], [-0.13, 0.0, np.pi], [1.0, 1.0, 0.0]])
    swarm = MujocoSwarm(start, P)
    odometry = WheelOdometry(swarm.poses, swarm.wheel_angles(), RHO, P.d_iw)
    for _ in range(int(round(2.0 / P.T))):
        true = swarm.apply(np.ones(3, dtype=bool))
        estimate = odometry.update(swarm.wheel_angles(), P.T)
    assert swarm.contacts.count >= 1
    drift = np.hypot(*(estimate[:, :2] - true[:, :2]).T)
    assert drift[:2].min() > 5 * POSITION_BOUND and drift[2] < POSITION_BOUND


def test_bad_inputs_are_refused():
    with pytest.raises(SwarmClfError, match='wheel angles'):
        WheelOdometry(np.zeros((2, 3)), np.zeros((3, 2)), RHO, P.d_iw)
    with pytest.raises(SwarmClfError, match='wheel_radius'):
        WheelOdometry(np.zeros((2, 3)), np.zeros((2, 2)), 0.0, P.d_iw)
    odometry = WheelOdometry(np.zeros((2, 3)), np.zeros((2, 2)), RHO, P.d_iw)
    with pytest.raises(SwarmClfError, match='wheel angles'):
        odometry.update(np.zeros(4), P.T)
