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

"""Every node's parameters through its parameter services, as ``ros2 param`` reads them.

``ros2 param dump`` lists a node's parameters and then asks get_parameters for all of
them at once; rclpy answers that request with nothing when a single one has no value.
"""

from __future__ import annotations

from collections.abc import Iterator

from conftest import WORKSPACE
import numpy as np
import pytest
from rcl_interfaces.msg import ParameterType
from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_value_to_python
from swarm_bringup import graph as wiring
from swarm_clf_controller.controller_node import ControllerNode
from swarm_core.initial import random_poses
from swarm_kinematic_sim.simulator_node import SimulatorNode
from swarm_recorder.metrics_node import MetricsNode
from swarm_recorder.replay_node import ReplayNode

PARAMETER_FILE = WORKSPACE / 'src' / 'swarm_ros' / 'config' / 'swarm.yaml'
REFERENCE_BAG = WORKSPACE / 'bags' / 'reference' / 'clf_ca_n6_seed1'
NODE_CLASSES = {'simulator_node': SimulatorNode, 'controller_node': ControllerNode,
                'metrics_node': MetricsNode, 'replay_node': ReplayNode}
OVERRIDES = {'metrics_node': [Parameter('record', value=False)],
             'replay_node': [Parameter('bag', value=str(REFERENCE_BAG))]}
TIMEOUT = 10.0


class Graph:
    """Nodes and a client node in one context, spun by one executor."""

    def __init__(self, args: list[str]) -> None:
        self.context = Context()
        rclpy.init(context=self.context,
                   args=['test', '--ros-args', '--params-file', str(PARAMETER_FILE), *args])
        self.executor = SingleThreadedExecutor(context=self.context)
        self.client = Node('param_client', context=self.context)
        self.executor.add_node(self.client)
        self.nodes: list[Node] = []

    def add(self, node: Node) -> Node:
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def call(self, srv_type, service: str, request):
        client = self.client.create_client(srv_type, service)
        try:
            assert client.wait_for_service(timeout_sec=TIMEOUT), service
            future = client.call_async(request)
            self.executor.spin_until_future_complete(future, timeout_sec=TIMEOUT)
            assert future.done(), f'{service} did not answer'
            return future.result()
        finally:
            self.client.destroy_client(client)

    def dump(self, node: str) -> tuple[list[str], list]:
        """Return the names list_parameters gives and get_parameters' answer for them all."""
        names = list(self.call(ListParameters, f'/{node}/list_parameters',
                               ListParameters.Request()).result.names)
        values = self.call(GetParameters, f'/{node}/get_parameters',
                           GetParameters.Request(names=names)).values
        return names, list(values)

    def close(self) -> None:
        for node in self.nodes:
            close = getattr(node, 'close', None)
            if close is not None:
                close()
            node.destroy_node()
        self.client.destroy_node()
        self.executor.shutdown()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture
def graph() -> Iterator[Graph]:
    made = []

    def make(args=()):
        made.append(Graph(list(args)))
        return made[-1]

    yield make
    for g in made:
        g.close()


def start(graph: Graph, node: str, overrides=()) -> Node:
    cls = NODE_CLASSES[node]
    return graph.add(cls(context=graph.context,
                         parameter_overrides=[*OVERRIDES.get(node, []), *overrides]))


@pytest.mark.parametrize('node', list(NODE_CLASSES))
def test_get_parameters_answers_every_listed_parameter_with_a_value(graph, node):
    g = graph()
    start(g, node)
    names, values = g.dump(node)
    assert set(wiring.node_specs(node)) <= set(names)
    assert len(values) == len(names), 'get_parameters left some parameter out'
    unset = [n for n, v in zip(names, values) if v.type == ParameterType.PARAMETER_NOT_SET]
    assert unset == []


@pytest.mark.parametrize('node, name, kind', [
    ('simulator_node', 'initial_poses', ParameterType.PARAMETER_DOUBLE_ARRAY),
    ('replay_node', 'topics', ParameterType.PARAMETER_STRING_ARRAY),
])
def test_an_array_parameter_is_an_empty_array_of_its_type_and_read_only(
        graph, node, name, kind):
    g = graph()
    server = start(g, node)
    names, values = g.dump(node)
    value = values[names.index(name)]
    assert value.type == kind and parameter_value_to_python(value) == []
    described = g.call(DescribeParameters, f'/{node}/describe_parameters',
                       DescribeParameters.Request(names=[name])).descriptors[0]
    assert described.type == kind and described.read_only
    result = server.set_parameters([Parameter(name, Parameter(name, value=['x']).type_,
                                              ['x'])])[0]
    assert not result.successful


def test_describe_shows_the_rule_a_range_cannot_express(graph):
    g = graph()
    start(g, 'controller_node')
    described = g.call(DescribeParameters, '/controller_node/describe_parameters',
                       DescribeParameters.Request(names=['d_min', 'strategy'])).descriptors
    assert described[0].additional_constraints == '2 r <= d_min < d_bar'
    assert described[1].additional_constraints.startswith('one of: clf, ')


def test_the_check_catches_a_parameter_without_value(graph):
    g = graph()
    node = g.add(Node('unset_node', context=g.context))
    node.declare_parameter('set', 1.0)
    node.declare_parameter('unset', Parameter.Type.DOUBLE_ARRAY)
    names, values = g.dump('unset_node')
    assert 'unset' in names and len(values) != len(names)


def test_empty_initial_poses_give_the_random_poses_of_the_seed(graph):
    g = graph(['-p', 'seed:=4'])
    sim = start(g, 'simulator_node')
    assert np.array_equal(sim.poses, random_poses(6, seed=4, params=sim.params))
    assert sim.info()['explicit_initial_poses'] is False


def test_initial_poses_on_the_command_line_override_the_files_empty_list(graph):
    poses = [0.0, 0.0, 0.0, 0.5, 0.0, 1.0]
    g = graph(['-p', 'num_robots:=2', '-p', f'initial_poses:={poses}'])
    sim = start(g, 'simulator_node')
    assert sim.poses.ravel().tolist() == poses
    names, values = g.dump('simulator_node')
    assert parameter_value_to_python(values[names.index('initial_poses')]) == poses


def test_replay_topics_empty_replays_all_and_a_list_selects(graph):
    g = graph()
    every = start(g, 'replay_node')
    g2 = graph(['-p', 'topics:=[/robot_0/pose, /swarm/metrics]'])
    chosen = start(g2, 'replay_node')
    every_topics = {m.topic for m in every.schedule.messages}
    assert {m.topic for m in chosen.schedule.messages} == {'/robot_0/pose', '/swarm/metrics'}
    assert len(every_topics) > 2 and '/swarm/run_info' not in every_topics


def test_help_shows_the_empty_array_defaults():
    from swarm_ros.ros_params import help_text
    text = help_text('swarm_kinematic_sim', 'simulator_node', 'doc',
                     wiring.node_specs('simulator_node'))
    assert '\n  initial_poses = [] (read-only)\n' in text
    assert '(none)' not in text
