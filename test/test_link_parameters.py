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

"""LinkConfig's eight fields are written once: the parameters, the file and the sweep agree."""

from __future__ import annotations

import dataclasses
import re

from conftest import WORKSPACE
import pytest
from swarm_bringup.graph import GraphConfig, node_parameters
from swarm_bringup.sweep_grid import Cell
from swarm_clf_controller.control import link_config
from swarm_clf_controller.specs import node_specs
from swarm_core.links import LINK_FIELDS, LINK_INFO, LinkConfig
import yaml

SOURCE_FILE = WORKSPACE / 'src' / 'swarm_ros' / 'config' / 'swarm.yaml'

_LINE = re.compile(r'^    (\w+): (\S+)\s*(?:#\s*(.*))?$')


def controller_lines(text: str) -> dict[str, tuple[object, str]]:
    """Return the controller section's parameters: name -> (value, comment)."""
    out = {}
    section = None
    for line in text.splitlines():
        if line and not line.startswith(' '):
            section = line.rstrip(':')
        elif section == '/**/controller_node':
            match = _LINE.match(line)
            if match:
                out[match[1]] = (yaml.safe_load(match[2]), match[3] or '')
    return out


def link_line_problems(text: str) -> list[str]:
    """Return what the file says otherwise than `LINK_INFO` of each link parameter.

    Each parameter must be there with the field's default, and its comment must give
    the field's unit in brackets (``[samples]``, ``[m]``, ``[rad]``).
    """
    lines = controller_lines(text)
    defaults = LinkConfig()
    problems = []
    for name, info in LINK_INFO.items():
        if info.parameter not in lines:
            problems.append(f'{info.parameter} missing')
            continue
        value, comment = lines[info.parameter]
        default = getattr(defaults, name)
        if value != default or type(value) is not type(default):
            problems.append(f'{info.parameter}: {value!r}, not the default {default!r}')
        if info.unit and f'[{info.unit}]' not in comment:
            problems.append(f'{info.parameter}: the comment {comment!r} has no [{info.unit}]')
    return problems


def test_the_file_gives_every_link_parameter_its_default_and_unit():
    assert link_line_problems(SOURCE_FILE.read_text(encoding='utf-8')) == []


@pytest.mark.parametrize('line, replacement', [
    ('pose_noise: 0.0     # [m]', 'pose_noise: 0.0     # [mm]'),
    ('bit_delay: 0        # [samples]', 'bit_delay: 1        # [samples]'),
    ('link_seed: 0', 'seed: 0'),
])
def test_the_check_would_catch_a_wrong_unit_value_or_name(line, replacement):
    text = SOURCE_FILE.read_text(encoding='utf-8')
    assert line in text
    assert link_line_problems(text.replace(line, replacement)) != []


def test_the_controller_declares_each_field_read_only_with_its_range_and_description():
    specs = node_specs('controller_node')
    defaults = LinkConfig()
    for name, info in LINK_INFO.items():
        spec = specs[info.parameter]
        assert spec.default == getattr(defaults, name)
        assert type(spec.default) is type(getattr(defaults, name))
        assert (spec.low, spec.high) == (info.low, info.high)
        assert spec.description == info.description and spec.read_only
        if info.unit:
            assert info.unit in spec.description


def test_every_parameter_range_is_inside_what_linkconfig_accepts():
    for name, info in LINK_INFO.items():
        if info.low is not None:
            LinkConfig(**{name: type(getattr(LinkConfig(), name))(info.low)})
        if info.high is not None:
            LinkConfig(**{name: type(getattr(LinkConfig(), name))(info.high)})


def test_parameters_and_config_go_both_ways():
    config = LinkConfig(pose_delay=2, bit_delay=1, pose_loss=0.1, bit_loss=0.2,
                        pose_noise=0.01, heading_noise=0.02, compensate=True, seed=7)
    params = config.to_parameters()
    assert set(params) == {info.parameter for info in LINK_INFO.values()}
    assert params['link_seed'] == 7 and 'seed' not in params
    values = dict(node_specs('controller_node'), decide_on='stamps', **params)
    assert link_config(values) == config


def test_the_graph_gives_the_controller_the_links_as_its_parameters():
    config = LinkConfig(pose_delay=1, bit_loss=0.25, compensate=True, seed=3)
    controller = node_parameters(GraphConfig(links=config))['controller_node']
    for name, info in LINK_INFO.items():
        assert controller[info.parameter] == getattr(config, name)


def test_a_cell_has_every_link_field_with_its_type_and_default():
    cell_fields = {f.name: f for f in dataclasses.fields(Cell)}
    for field in dataclasses.fields(LinkConfig):
        assert field.name in cell_fields, field.name
        assert cell_fields[field.name].type == field.type
        assert cell_fields[field.name].default == field.default
    cell = Cell(strategy='clf_ca', pose_delay=1, bit_delay=2, pose_loss=0.1, bit_loss=0.2,
                pose_noise=0.01, heading_noise=0.02, compensate=True, seed=9)
    assert cell.links().to_dict() == {name: getattr(cell, name) for name in LINK_FIELDS}
