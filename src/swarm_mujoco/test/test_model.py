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

"""The MuJoCo model of the swarm: its MJCF, its motion against the kinematic model, contacts."""

from __future__ import annotations

from dataclasses import fields

import mujoco
import numpy as np
import pytest
from swarm_core.dynamics import step
from swarm_core.geometry import wrap_angle
from swarm_core.params import SwarmClfError, SwarmParams
from swarm_mujoco.mismatch import mismatch, period_errors
from swarm_mujoco.model import BODY, mjcf, MujocoSwarm, Physics, substeps
from swarm_mujoco.specs import PHYSICS

P = SwarmParams()


def test_the_mjcf_of_n_robots_loads():
    model = mujoco.MjModel.from_xml_string(mjcf(3, P, Physics()))
    # World, and per robot its body and two wheels; a free joint and two hinges each.
    assert model.nbody == 1 + 3 * 3 and model.njnt == 3 * 3 and model.nu == 2 * 3
    assert model.nv == 3 * (6 + 2)
    # A 33 ms period in 17 equal steps of at most 2 ms.
    assert substeps(P.T, 0.002) == 17 and model.opt.timestep == pytest.approx(P.T / 17)
    assert substeps(0.004, 0.002) == 2
    disc = model.geom(BODY.format(1))
    assert disc.size[0] == P.r
    right = model.body('wheel_right_0').pos
    left = model.body('wheel_left_0').pos
    assert left[1] - right[1] == pytest.approx(P.d_iw)
    np.testing.assert_allclose(model.actuator('servo_left_2').forcerange, [-0.05, 0.05])


def test_only_discs_touch_other_robots_and_only_wheels_and_casters_the_floor():
    model = mujoco.MjModel.from_xml_string(mjcf(2, P, Physics()))

    def can_touch(a: str, b: str) -> bool:
        ga, gb = model.geom(a), model.geom(b)
        return bool((ga.contype & gb.conaffinity) or (gb.contype & ga.conaffinity))

    assert can_touch(BODY.format(0), BODY.format(1))
    assert can_touch('floor', 'wheel_left_0') and can_touch('floor', 'caster_front_1')
    assert not can_touch('floor', BODY.format(0))
    for part in ('wheel_left_0', 'wheel_right_0', 'caster_front_0', 'caster_back_0'):
        assert not can_touch(part, BODY.format(1))
        assert not can_touch(part, 'wheel_left_1') and not can_touch(part, 'caster_back_1')


def test_the_physics_defaults_are_the_parameter_tables():
    assert {f.name: f.default for f in fields(Physics)} == {
        name: default for name, (default, *_) in PHYSICS.items()}


def test_impossible_constants_are_refused():
    with pytest.raises(SwarmClfError, match='wheel_radius'):
        Physics(wheel_radius=0.0)
    with pytest.raises(SwarmClfError, match='max_wheel_accel'):
        Physics(max_wheel_accel=-1.0)
    with pytest.raises(SwarmClfError, match='caster_offset'):
        mjcf(2, P, Physics(caster_offset=0.05))
    with pytest.raises(SwarmClfError, match='poses'):
        MujocoSwarm(np.zeros((2, 2)), P)


def test_the_robots_start_at_rest_exactly_at_their_poses():
    start = np.array([[0.0, 0.0, 0.3], [1.0, 0.5, -2.0]])
    swarm = MujocoSwarm(start, P)
    np.testing.assert_allclose(swarm.poses, start, rtol=0.0, atol=1e-15)
    assert not swarm.data.qvel.any()
    # Settled on the floor: the body frame within a fraction of a millimetre of it.
    assert abs(swarm.data.qpos[2]) < 1e-4


def one_mode(mode: int, periods: int = 40) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (poses (K + 1, 2, 3), position errors, heading errors (K, 2)) of one mode."""
    swarm = MujocoSwarm(np.array([[0.0, 0.0, 0.3], [1.0, 0.0, -1.0]]), P)
    modes = np.full(2, bool(mode))
    poses = [swarm.poses]
    pos, head = [], []
    for _ in range(periods):
        predicted = step(poses[-1], modes, P)
        poses.append(swarm.apply(modes))
        pos.append(np.hypot(*(poses[-1][:, :2] - predicted[:, :2]).T))
        head.append(np.abs(wrap_angle(poses[-1][:, 2] - predicted[:, 2])))
    return np.stack(poses), np.array(pos), np.array(head)


def test_mode_0_turns_on_the_spot_at_the_model_rate():
    poses, pos, head = one_mode(0)
    # On the spot: the centre stays within a millimetre; the heading turns as omega0,
    # once the wheels are up to speed (the first period starts from rest).
    assert np.hypot(*(poses[:, :, :2] - poses[0, :, :2]).transpose(2, 0, 1)).max() < 1e-3
    turned = poses[-1, :, 2] - poses[1, :, 2]
    np.testing.assert_allclose(turned, P.omega0 * P.T * (len(poses) - 2), rtol=0.02)
    # Per period from the same start (the mismatch), after the first period: the model
    # turns 0.126 rad per period.
    assert head[1:].mean() < 0.005 and head[1:].max() < 0.01


def test_mode_1_moves_on_the_model_arc():
    poses, pos, head = one_mode(1)
    # The model moves 5.6 mm and turns 19 mrad per period; the physics within a few
    # percent of that, after the first period.
    assert pos[1:].mean() < 2e-4 and pos[1:].max() < 5e-4
    assert head[1:].mean() < 0.002 and head[1:].max() < 0.004
    # An arc of the model's radius R1 (0.298 m): the centre's distance to the arc's
    # centre stays R1 within a millimetre.
    x, y, th = poses[1, 0]
    cx, cy = x - P.R1 * np.sin(th), y + P.R1 * np.cos(th)
    radii = np.hypot(poses[1:, 0, 0] - cx, poses[1:, 0, 1] - cy)
    np.testing.assert_allclose(radii, abs(P.R1), rtol=0.0, atol=1e-3)


def test_the_mismatch_is_largest_at_a_switch_and_bounded():
    stats = mismatch(period_errors(P, periods=150, robots=3, seed=1))
    for m in (0, 1):
        held, every = stats[f'mode{m}_held'], stats[f'mode{m}']
        assert held['position']['n'] > 0 and held['heading']['n'] > 0
        assert held['position']['mean'] < every['position']['mean']
        # Bounded well below one period's motion of the model.
        assert every['position']['max'] < 0.01 and every['heading']['max'] < 0.15


def test_the_same_inputs_give_the_same_poses_bit_for_bit():
    start = np.array([[0.0, 0.0, 0.3], [0.12, 0.0, 2.0], [0.5, 0.5, -1.0]])
    runs = []
    for _ in range(2):
        rng = np.random.default_rng(7)
        swarm = MujocoSwarm(start, P)
        runs.append(np.stack([swarm.apply(rng.random(3) < 0.5) for _ in range(60)]))
        runs[-1] = (runs[-1], swarm.contacts.as_dict())
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    assert runs[0][1] == runs[1][1]


def test_robots_driven_into_each_other_touch():
    # Mode 1 drives backwards: robot 0 (heading 0) towards -x, robot 1 (heading pi,
    # 0.13 m behind it) towards +x; 2 cm between the discs.
    swarm = MujocoSwarm(np.array([[0.0, 0.0, 0.0], [-0.13, 0.0, np.pi]]), P)
    for _ in range(30):
        poses = swarm.apply(np.ones(2, dtype=bool))
    contacts = swarm.contacts
    assert contacts.count >= 1 and set(contacts.pairs) == {(0, 1)}
    assert 0.0 < contacts.first_time <= 30 * P.T
    assert contacts.first_time == contacts.pairs[(0, 1)] and contacts.steps > 0
    # The discs do not pass through each other.
    assert np.hypot(*(poses[0, :2] - poses[1, :2])) > 2 * P.r - 2e-3
    info = contacts.as_dict()
    assert info['pairs'][0][:2] == [0, 1] and info['count'] == contacts.count


def test_robots_apart_do_not_touch():
    swarm = MujocoSwarm(np.array([[0.0, 0.0, 0.0], [-0.5, 0.0, np.pi]]), P)
    for _ in range(30):
        swarm.apply(np.ones(2, dtype=bool))
    assert swarm.contacts.count == 0 and swarm.contacts.first_time is None


def test_latency_and_noise_add_to_the_mismatch():
    exact = mismatch(period_errors(P, periods=60, robots=2, seed=2))['all']
    late = mismatch(period_errors(P, periods=60, robots=2, seed=2, latency=1))['all']
    noisy = mismatch(period_errors(P, periods=60, robots=2, seed=2, noise_xy=0.002))['all']
    # One period late: the prediction misses about one period's motion (5.6 mm, or
    # 0.126 rad turning on the spot).
    assert late['position']['mean'] > 2.0 * exact['position']['mean']
    assert late['heading']['max'] > 0.1 > exact['heading']['max']
    assert noisy['position']['mean'] > exact['position']['mean']
    assert noisy['position']['max'] < exact['position']['max'] + 2.0 ** 0.5 * 0.002 + 1e-9
