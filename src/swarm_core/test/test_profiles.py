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

"""The robot profiles: named parameter sets over Table 1's, and their model values."""

from __future__ import annotations

import pytest
from swarm_core.params import SwarmClfError, SwarmParams
from swarm_core.profiles import (GRITSBOT_COLLIDER, GRITSBOT_MODEL, MODEL_FIELDS,
                                 profile_collider, PROFILE_NAMES, profile_params,
                                 profile_values, PROFILES)


def test_table1_is_the_default_and_the_parameters_defaults():
    assert PROFILE_NAMES[0] == 'table1' and set(PROFILE_NAMES) == set(PROFILES)
    assert profile_params('table1') == SwarmParams()
    assert profile_collider('table1') is None


def test_the_gritsbot_profile_is_the_robots_geometry_and_its_clearance():
    grits = profile_params('gritsbot')
    assert grits.r == GRITSBOT_MODEL.radius and grits.d_iw == GRITSBOT_MODEL.wheel_base
    assert GRITSBOT_MODEL.max_wheel_velocity == pytest.approx(12.5)
    # Each wheel within the limit, with the shape of Table 1 (v_l1 / v_r1 = 0.7).
    assert max(abs(v) for v in (grits.v_r0, grits.v_l0, grits.v_r1, grits.v_l1)) <= (
        GRITSBOT_MODEL.max_rim_speed)
    assert grits.v_l1 / grits.v_r1 == pytest.approx(0.7) and grits.v_t0 == 0.0
    assert grits.d_safe == pytest.approx(0.15 + 2 * 0.025)
    assert profile_collider('gritsbot') == GRITSBOT_COLLIDER


def test_profile_values_are_the_model_fields_of_the_profile():
    for name in PROFILE_NAMES:
        values = profile_values(name)
        assert tuple(values) == MODEL_FIELDS
        params = profile_params(name)
        assert values == {f: getattr(params, f) for f in MODEL_FIELDS}
        # The model fields with the defaults' integrator rebuild the profile.
        assert SwarmParams.from_dict(values) == params
    assert profile_values('gritsbot')['d_iw'] != profile_values('table1')['d_iw']


def test_an_unknown_profile_is_refused_with_the_known_ones():
    for call in (profile_params, profile_values, profile_collider):
        with pytest.raises(SwarmClfError, match='robot profile.*table1, gritsbot'):
            call('khepera')
    assert profile_params('gritsbot', integrator='euler').integrator == 'euler'
