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

"""The one parameter file and the wiring agree with what every node declares."""

from __future__ import annotations

from pathlib import Path

from conftest import WORKSPACE
import pytest
import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter
from swarm_bringup import graph as wiring
from swarm_clf_controller.controller_node import ControllerNode
from swarm_clf_controller.markers_node import MarkersNode
from swarm_core.params import SwarmParams
from swarm_recorder.metrics_node import MetricsNode
from swarm_recorder.replay_node import ReplayNode
from swarm_robots.cmd_vel_adapter import CmdVelAdapter
from swarm_ros.plant_registry import plants
import yaml

SOURCE_FILE = WORKSPACE / 'src' / 'swarm_ros' / 'config' / 'swarm.yaml'
REFERENCE_BAG = WORKSPACE / 'bags' / 'reference' / 'clf_ca_n6_seed1'
# The plants are the installed ones (entry points swarm_clf.plants), whatever they are.
PLANTS = plants()
NODE_CLASSES = {**{name: plant.load_class() for name, plant in PLANTS.items()},
                'controller_node': ControllerNode, 'metrics_node': MetricsNode,
                'markers_node': MarkersNode, 'cmd_vel_adapter': CmdVelAdapter,
                'replay_node': ReplayNode}
# Parameters rclpy declares on every node by itself.
ROS_OWN = {'use_sim_time', 'start_type_description_service'}


@pytest.fixture(scope='module')
def declared():
    """Node name -> the parameter names the node declares when it starts."""
    context = Context()
    rclpy.init(context=context)
    overrides = {'metrics_node': [Parameter('record', value=False)],
                 'replay_node': [Parameter('bag', value=str(REFERENCE_BAG))]}
    out = {}
    try:
        for name, cls in NODE_CLASSES.items():
            node = cls(context=context, parameter_overrides=overrides.get(name, []))
            out[name] = {p for p in node._parameters if p not in ROS_OWN}
            close = getattr(node, 'close', None)
            if close is not None:
                close()
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    return out


@pytest.fixture(scope='module')
def parameter_file():
    return yaml.safe_load(SOURCE_FILE.read_text(encoding='utf-8'))


def file_parameters(document: dict, node: str) -> dict:
    """Return what the file gives `node`: the '/**' section (if it takes it), its own.

    A plant may have no section of its own (a plant package is added without editing
    this file); it then runs on its table's defaults.
    """
    shared = document['/**']['ros__parameters'] if node != 'replay_node' else {}
    if node == 'cmd_vel_adapter':  # it takes the wheel speeds, d_iw, N and the prefix
        shared = {k: v for k, v in shared.items() if k in wiring.ADAPTER_SHARED}
    own = document.get(f'/**/{node}', {'ros__parameters': {}} if node in PLANTS else None)
    return {**shared, **own['ros__parameters']}


def test_the_installed_file_is_the_source_file():
    assert wiring.parameter_file().read_bytes() == SOURCE_FILE.read_bytes()


def test_the_file_has_a_shared_section_and_one_section_per_node(parameter_file):
    sections = list(parameter_file)
    assert sections[-1] == '/**'
    nodes = [section.removeprefix('/**/') for section in sections[:-1]]
    assert all(section.startswith('/**/') for section in sections[:-1])
    assert len(set(nodes)) == len(nodes)
    # Every section is a node of the graph; every node but a plant has one.
    assert set(nodes) <= set(wiring.NODES)
    assert set(wiring.NODES) - set(PLANTS) <= set(nodes)
    # The two plants of this workspace document theirs (a new plant need not).
    assert {'simulator_node', 'robotarium_plant'} <= set(nodes) & set(PLANTS)
    assert set(parameter_file['/**']['ros__parameters']) == set(wiring.ROBOT_SPECS)


@pytest.mark.parametrize('node', list(NODE_CLASSES))
def test_every_declared_parameter_is_in_the_wiring(declared, node):
    assert declared[node] == set(wiring.node_specs(node))


@pytest.mark.parametrize('node', list(NODE_CLASSES))
def test_every_declared_parameter_is_in_the_file_with_its_default(declared, parameter_file,
                                                                  node):
    in_file = file_parameters(parameter_file, node)
    specs = wiring.node_specs(node)
    if node in PLANTS and f'/**/{node}' not in parameter_file:
        assert set(in_file) <= declared[node]
        return
    assert set(in_file) == declared[node]
    for name, value in in_file.items():
        default = specs[name].default
        if specs[name].array_type is not None:
            # An array default is a tuple in the wiring and a YAML list in the file.
            assert isinstance(value, list) and value == list(default), name
        else:
            assert value == default and type(value) is type(default), name


def test_the_robot_defaults_are_table_1():
    assert {name: wiring.ROBOT_SPECS[name].default for name in SwarmParams().to_dict()} \
        == SwarmParams.paper().to_dict()


def test_the_check_would_catch_a_parameter_missing_from_the_file(parameter_file):
    trimmed = {k: {'ros__parameters': dict(v['ros__parameters'])}
               for k, v in parameter_file.items()}
    del trimmed['/**/controller_node']['ros__parameters']['max_stamp_jump']
    assert set(file_parameters(trimmed, 'controller_node')) != set(
        wiring.node_specs('controller_node'))


def test_node_parameters_gives_each_node_only_what_it_declares():
    config = wiring.GraphConfig(num_robots=9, strategy='clf_track', target=(1.0, -0.5),
                                seed=3, duration=2.0, initial_poses=None, run_name='x')
    values = wiring.node_parameters(config)
    assert set(values) == {'simulator_node', 'controller_node', 'metrics_node',
                           'markers_node'}
    for node, params in values.items():
        assert set(params) <= set(wiring.node_specs(node))
        assert params['num_robots'] == 9
    assert values['controller_node']['target_x'] == 1.0
    assert values['controller_node']['pose_timeout'] == wiring.LOCKSTEP_POSE_TIMEOUT
    assert values['simulator_node']['seed'] == 3
    # The recorder takes the run's extent from the plant, never a duration of its own.
    assert values['simulator_node']['duration'] == 2.0
    assert 'duration' not in values['metrics_node']
    assert 'strategy' not in values['metrics_node']


def test_ros_arguments_keep_the_types():
    args = wiring.ros_arguments({'run_name': '', 'duration': 40.0, 'record': True,
                                 'initial_poses': [0.0, 1.5]})
    assert args == ['-p', 'run_name:=""', '-p', 'duration:=40.0', '-p', 'record:=true',
                    '-p', 'initial_poses:=[0.0, 1.5]']


@pytest.mark.parametrize('override', ['strategy:=sa', 'controller_node:strategy:=sa'])
def test_a_command_line_value_overrides_the_file(override):
    # A plain -p belongs to the '/**' section: it wins only because that section is last.
    context = Context()
    rclpy.init(context=context, args=['controller_node', '--ros-args', '--params-file',
                                      str(SOURCE_FILE), '-p', override, '-p', 'r:=0.05'])
    try:
        node = ControllerNode(context=context)
        assert node.strategy == 'sa' and node.params.r == 0.05
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


def test_node_command_starts_the_installed_executable():
    cmd = wiring.node_command('controller_node', {'strategy': 'sa'})
    exe = Path(cmd[0])
    assert exe.name == 'controller_node' and exe.parent.name == 'swarm_clf_controller'
    assert cmd[1:4] == ['--ros-args', '--params-file', str(wiring.parameter_file())]
    assert cmd[4:] == ['-p', 'strategy:="sa"']
    cmd = wiring.node_command('controller_node', {'strategy': 'sa'}, namespace='/lab1')
    assert cmd[1:6] == ['--ros-args', '-r', '__ns:=/lab1', '--params-file',
                        str(wiring.parameter_file())]
    with pytest.raises(ValueError, match='namespace'):
        wiring.node_command('controller_node', namespace='lab1')


@pytest.mark.parametrize('namespace', ['/', '/lab1'])
def test_the_file_and_a_plain_override_reach_a_node_in_any_namespace(namespace, tmp_path):
    # A copy of the file whose controller section differs from the defaults.
    text = SOURCE_FILE.read_text(encoding='utf-8')
    assert 'stale_obstacle_timeout: 5.0' in text
    path = tmp_path / 'swarm.yaml'
    path.write_text(text.replace('stale_obstacle_timeout: 5.0', 'stale_obstacle_timeout: 7.5'),
                    encoding='utf-8')
    context = Context()
    rclpy.init(context=context, args=[
        'controller_node', '--ros-args', '-r', f'__ns:={namespace}', '--params-file',
        str(path), '-p', 'strategy:=sa', '-p', 'r:=0.05'])
    try:
        node = ControllerNode(context=context)
        assert node.get_namespace() == namespace
        assert node.strategy == 'sa' and node.params.r == 0.05
        assert node.get_parameter('stale_obstacle_timeout').value == 7.5
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
