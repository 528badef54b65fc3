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

"""Tests of the validated parameter set, its error type and the pose validator."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from swarm_core.params import (PARAMETER_INFO, SwarmClfError, SwarmParams, validate_modes,
                               validate_poses, validate_target)


def test_defaults_are_table_1():
    p = SwarmParams()
    assert p == SwarmParams.paper()
    assert (p.r, p.d_iw, p.v_r0, p.v_l0, p.v_r1, p.v_l1, p.T) == (
        0.055, 0.105, -0.2, 0.2, -0.2, -0.14, 0.033)
    assert p.d_bar == pytest.approx(2.9 * 0.055, rel=1e-15)
    assert p.d_min == pytest.approx(2.1 * 0.055, rel=1e-15)
    assert p.integrator == 'exact'


def test_derived_quantities_match_the_paper():
    p = SwarmParams()
    assert p.v_t1 == pytest.approx(-0.17)
    assert p.v_t0 == 0.0
    assert p.omega0 == pytest.approx(-0.4 / 0.105)
    assert p.omega1 == pytest.approx(-0.06 / 0.105)
    # Table 1 lists R = 0.2975 m, the mode-1 turning radius v_t1 / omega1.
    assert p.R1 == pytest.approx(0.2975, rel=1e-12)
    assert p.d_bar_factor == pytest.approx(2.9)
    assert p.d_min_factor == pytest.approx(2.1)


def test_d_bar_and_d_min_default_scale_with_r():
    p = SwarmParams(r=0.1)
    assert p.d_bar == pytest.approx(0.29)
    assert p.d_min == pytest.approx(0.21)


def test_frozen():
    p = SwarmParams()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.r = 1.0  # type: ignore[misc]


@pytest.mark.parametrize(('kwargs', 'name'), [
    ({'r': 0.0}, 'r'),
    ({'r': -0.1}, 'r'),
    ({'r': math.nan}, 'r'),
    ({'r': math.inf}, 'r'),
    ({'r': 'big'}, 'r'),
    ({'d_iw': 0.0}, 'd_iw'),
    ({'d_min': 0.1}, 'd_min'),                  # < 2 r = 0.11
    ({'d_min': 0.16, 'd_bar': 0.16}, 'd_min'),  # d_min >= d_bar
    ({'d_min': 0.2}, 'd_min'),                  # above the default d_bar
    ({'d_bar': math.inf}, 'd_bar'),
    ({'T': 0.0}, 'T'),
    ({'T': -0.033}, 'T'),
    ({'v_r1': -0.2, 'v_l1': 0.2}, 'v_l1'),      # mode 1 without translation
    ({'v_l0': 0.1}, 'v_l0'),                    # mode 0 would translate
    ({'v_r0': 0.0, 'v_l0': 0.0}, 'v_r0'),       # mode 0 would not rotate
    ({'v_r1': math.nan}, 'v_r1'),
    ({'integrator': 'rk4'}, 'integrator'),
])
def test_invalid_parameters_name_parameter_value_and_range(kwargs, name):
    with pytest.raises(SwarmClfError, match=rf'^invalid {name}=') as err:
        SwarmParams(**kwargs)
    assert err.value.parameter == name
    assert 'allowed' in str(err.value)


def test_error_message_gives_value_and_range():
    with pytest.raises(SwarmClfError) as err:
        SwarmParams(d_min=0.1)
    text = str(err.value)
    assert '0.1' in text and '2*r=0.11' in text and 'd_bar=0.1595' in text


def test_error_is_a_value_error_and_accepts_a_plain_message():
    assert issubclass(SwarmClfError, ValueError)
    assert str(SwarmClfError('plain text')) == 'plain text'


def test_from_dict_and_to_dict_round_trip():
    p = SwarmParams(r=0.06, T=0.01, integrator='euler')
    q = SwarmParams.from_dict(p.to_dict())
    assert q == p
    assert set(p.to_dict()) == set(PARAMETER_INFO)


def test_from_dict_rejects_unknown_keys():
    with pytest.raises(SwarmClfError, match='radius'):
        SwarmParams.from_dict({'radius': 0.1})


def test_replace_validates():
    p = SwarmParams()
    assert p.replace(T=0.01).T == 0.01
    with pytest.raises(SwarmClfError, match='T'):
        p.replace(T=-1.0)


def test_parameter_info_describes_every_field():
    names = [f.name for f in dataclasses.fields(SwarmParams)]
    assert list(PARAMETER_INFO) == names
    for name, info in PARAMETER_INFO.items():
        assert info.name == name
        assert info.description and info.constraint
        assert isinstance(info.unit, str)
    assert PARAMETER_INFO['r'].unit == 'm'
    assert PARAMETER_INFO['T'].unit == 's'
    assert PARAMETER_INFO['integrator'].choices == ('exact', 'euler')


def test_validate_poses_accepts_single_and_batch():
    single = validate_poses([[0, 0, 0], [1, 1, 1]])
    assert single.dtype == np.float64 and single.shape == (2, 3)
    batch = validate_poses(np.zeros((4, 3, 3)), n=3)
    assert batch.shape == (4, 3, 3)


@pytest.mark.parametrize(('poses', 'kwargs', 'pattern'), [
    (np.zeros((3, 2)), {}, 'shape'),
    (np.zeros(3), {}, 'shape'),
    (np.zeros((1, 2, 2, 3)), {}, 'shape'),
    (np.zeros((1, 3)), {}, 'N >= 2'),
    (np.zeros((3, 3)), {'n': 4}, 'N = 4'),
    (np.zeros((2, 3, 3)), {'batch': False}, 'shape'),
    (np.zeros((3, 3)), {'batch': True}, 'shape'),
    (np.array([[0, 0, 0], [np.nan, 0, 0]]), {}, r'poses\[1, 0\]'),
    (np.array([[0, 0, 0], [0, 0, np.inf]]), {}, 'finite'),
    ('abc', {}, 'poses'),
])
def test_validate_poses_rejects(poses, kwargs, pattern):
    with pytest.raises(SwarmClfError, match=pattern):
        validate_poses(poses, **kwargs)


def test_validate_modes_and_target():
    assert validate_modes([1, 0, 1], (3,)).dtype == np.bool_
    with pytest.raises(SwarmClfError, match='shape'):
        validate_modes([True, False], (3,))
    with pytest.raises(SwarmClfError, match='modes'):
        validate_modes([2, 0, 1], (3,))
    assert validate_target([1.0, 2.0]).shape == (2,)
    assert validate_target(np.zeros((4, 2)), (4,)).shape == (4, 2)
    with pytest.raises(SwarmClfError, match='target'):
        validate_target([1.0, np.nan])
    with pytest.raises(SwarmClfError, match='shape'):
        validate_target([1.0, 2.0, 3.0])
