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

"""The robot profiles' parameter files: each is its swarm_core profile, applied last."""

from __future__ import annotations

from conftest import WORKSPACE
import pytest
import rclpy
from rclpy.context import Context
from swarm_bringup import graph as wiring
from swarm_clf_controller.controller_node import ControllerNode
from swarm_core.profiles import MODEL_FIELDS, PROFILE_NAMES, profile_params, profile_values
import yaml

CONFIG = WORKSPACE / 'src' / 'swarm_ros' / 'config'


def test_the_config_folder_is_the_parameter_file_and_one_file_per_profile():
    assert sorted(p.name for p in CONFIG.glob('*.yaml')) == sorted(
        ['swarm.yaml', *(f'{name}.yaml' for name in PROFILE_NAMES)])


@pytest.mark.parametrize('name', PROFILE_NAMES)
def test_a_profiles_file_holds_exactly_its_model_values(name):
    document = yaml.safe_load((CONFIG / f'{name}.yaml').read_text(encoding='utf-8'))
    assert list(document) == ['/**'] and list(document['/**']) == ['ros__parameters']
    values = document['/**']['ros__parameters']
    assert list(values) == list(MODEL_FIELDS)
    assert all(isinstance(v, float) for v in values.values())  # double parameters
    assert values == profile_values(name)


def test_the_default_profile_is_the_parameter_files_robot_model():
    document = yaml.safe_load((CONFIG / 'swarm.yaml').read_text(encoding='utf-8'))
    shared = document['/**']['ros__parameters']
    assert {f: shared[f] for f in MODEL_FIELDS} == profile_values(PROFILE_NAMES[0])


def started_model(*files: str) -> dict[str, float]:
    """Start controller_node in-process with `files` in order; return its robot model."""
    args = ['controller_node', '--ros-args']
    for path in files:
        args += ['--params-file', path]
    context = Context()
    rclpy.init(context=context, args=args)
    try:
        node = ControllerNode(context=context)
        try:
            return {f: node.get_parameter(f).value for f in MODEL_FIELDS} | {
                '(params.d_iw)': node.params.d_iw}
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


@pytest.mark.parametrize('name', PROFILE_NAMES)
def test_a_node_started_with_the_parameter_file_then_a_profile_gets_the_profile(name):
    got = started_model(str(CONFIG / 'swarm.yaml'), str(CONFIG / f'{name}.yaml'))
    expected = profile_values(name)
    assert got == expected | {'(params.d_iw)': expected['d_iw']}


def test_the_later_file_wins():
    # The order is what matters: swarm.yaml after the profile's file puts Table 1 back.
    gritsbot, table1 = profile_values('gritsbot'), profile_values('table1')
    assert gritsbot['d_iw'] != table1['d_iw'] and gritsbot['d_safe'] != table1['d_safe']
    got = started_model(str(CONFIG / 'gritsbot.yaml'), str(CONFIG / 'swarm.yaml'))
    assert {f: got[f] for f in MODEL_FIELDS} == table1


def test_a_multi_process_run_passes_the_profile_to_every_node():
    # run_demo and the multi-process runners: GraphConfig.params -> -p on each command.
    values = wiring.node_parameters(wiring.GraphConfig(params=profile_params('gritsbot')))
    expected = profile_values('gritsbot')
    for node, given in values.items():
        command = wiring.node_command(node, given)
        for field in MODEL_FIELDS:
            assert f'{field}:={expected[field]!r}' in command, (node, field)
