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


"""The robot profiles: the GRITSbot's within V2's limits, Table 1's not."""

from __future__ import annotations

import pytest
from swarm_core.params import SwarmClfError
from swarm_core.profiles import GRITSBOT_MODEL
from swarm_robotarium.profiles import (GRITSBOT_COLLIDER, MAX_WHEEL_VELOCITY,
                                       profile_collider, profile_params, PROFILES, V2,
                                       v2_wheel_speeds, wheel_limit_excess)


def test_swarm_cores_gritsbot_is_v2s():
    # The robot model lives in swarm_core; V2 is transcribed from V2's source here.
    assert GRITSBOT_MODEL.radius == V2['ROBOT_DIAMETER'] / 2
    assert GRITSBOT_MODEL.wheel_base == V2['BASE_LENGTH']
    assert GRITSBOT_MODEL.wheel_radius == V2['WHEEL_RADIUS']
    assert GRITSBOT_MODEL.max_rim_speed == V2['MAX_LINEAR_VELOCITY']
    assert GRITSBOT_MODEL.max_wheel_velocity == MAX_WHEEL_VELOCITY
    assert GRITSBOT_MODEL.collision_diameter == V2['COLLISION_DIAMETER']
    assert GRITSBOT_MODEL.collision_offset == V2['COLLISION_OFFSET']
    assert profile_params('gritsbot').T == V2['TIME_STEP']


def test_v2s_limit_and_conversion():
    assert MAX_WHEEL_VELOCITY == pytest.approx(12.5)
    # V2's _uni_to_diff: (v -+ BASE_LENGTH omega / 2) / WHEEL_RADIUS, left then right.
    left, right = v2_wheel_speeds(0.1, 1.0)
    assert left == pytest.approx((0.1 - 0.055) / 0.016)
    assert right == pytest.approx((0.1 + 0.055) / 0.016)


def test_the_gritsbot_profile_is_within_the_limit_and_table1_is_not():
    grits = profile_params('gritsbot')
    assert grits.d_iw == V2['BASE_LENGTH'] and grits.r == 0.055
    # With V2's wheel base a wheel's rim speed is the model's v_l / v_r.
    for v, omega, wheels in ((grits.v_t0, grits.omega0, (grits.v_l0, grits.v_r0)),
                             (grits.v_t1, grits.omega1, (grits.v_l1, grits.v_r1))):
        speeds = v2_wheel_speeds(v, omega)
        assert speeds == pytest.approx(tuple(w / V2['WHEEL_RADIUS'] for w in wheels))
    assert wheel_limit_excess(grits) == pytest.approx(0.19 / 0.016 - 12.5)
    assert wheel_limit_excess(grits) < 0.0
    # Table 1's mode 0 asks 0.2 * 0.11 / 0.105 / 0.016 = 13.1 rad/s of V2's wheels.
    assert wheel_limit_excess(profile_params('table1')) == pytest.approx(
        0.2 * 0.11 / 0.105 / 0.016 - 12.5)
    # Table 1's shape: mode 1's wheel ratio, and mode 0 turning on the spot.
    assert grits.v_l1 / grits.v_r1 == pytest.approx(0.7) and grits.v_t0 == 0.0


def test_the_profiles_shield_keeps_the_discs_the_guides_15_cm():
    grits = profile_params('gritsbot', integrator='euler')
    assert grits.integrator == 'euler'
    assert grits.d_safe == pytest.approx(0.15 + 2 * 0.025)
    assert profile_collider('gritsbot') == GRITSBOT_COLLIDER
    assert GRITSBOT_COLLIDER.diameter == 0.135 and GRITSBOT_COLLIDER.offset == 0.025
    assert profile_collider('table1') is None
    assert set(PROFILES) == {'table1', 'gritsbot'}
    with pytest.raises(SwarmClfError, match='robot profile'):
        profile_params('khepera')
