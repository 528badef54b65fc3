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

"""The XML launch files of swarm_bringup, checked against the workspace they start.

The launch system is not installable here, so each file is parsed (xml.etree) and every
package, executable, parameter file, parameter name, ``$(var ...)`` and argument default
is checked against the ament index, the installed executables and the node tables
(`swarm_bringup.graph`; a plant's pkg and exec may be the plant and plant_package args).
The conventions checked beyond that: every ``<param name= value=>`` names its ``type``
(so that "40" stays a float), and comes after its node's ``<param from=>``.

What launch_ros (Jazzy) makes of a node is reproduced for one check only: it passes a
``--params-file`` for each ``<param from=>`` and, in document order after it, one more
for each name/value pair, written in a ``/**`` section of a file of its own; starting
the node in-process with such arguments shows that the launch value wins over the file.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
import re
import xml.etree.ElementTree as ET

from ament_index_python.packages import (get_package_prefix, get_package_share_directory,
                                         PackageNotFoundError)
from conftest import WORKSPACE
import pytest
from rcl_interfaces.msg import ParameterType
import rclpy
from rclpy.context import Context
from swarm_bringup import graph as wiring
from swarm_clf_controller.controller_node import ControllerNode
from swarm_clf_controller.markers_node import MarkersNode
from swarm_core.params import SwarmClfError
from swarm_core.profiles import MODEL_FIELDS, PROFILE_NAMES, profile_values
from swarm_core.strategies import STRATEGIES
from swarm_kinematic_sim.simulator_node import SimulatorNode
from swarm_recorder.metrics_node import MetricsNode
from swarm_recorder.replay_node import ReplayNode
from swarm_ros import topics
import yaml

SOURCE_DIR = WORKSPACE / 'src' / 'swarm_bringup' / 'launch'
LAUNCH_FILES = sorted(SOURCE_DIR.glob('*.launch.xml'))
NODE_CLASSES = {'simulator_node': SimulatorNode, 'controller_node': ControllerNode,
                'metrics_node': MetricsNode, 'markers_node': MarkersNode,
                'replay_node': ReplayNode}

# The elements and attributes these files use (launch_xml refuses unknown attributes).
ATTRIBUTES = {
    'launch': set(),
    'arg': {'name', 'default', 'description'},
    'choice': {'value'},
    'node': {'pkg', 'exec', 'name', 'namespace', 'output', 'on_exit', 'if'},
    'param': {'name', 'value', 'type', 'from'},
}
CHILDREN = {'launch': {'arg', 'node'}, 'arg': {'choice'}, 'node': {'param'},
            'choice': set(), 'param': set()}
SUBSTITUTION = re.compile(r'\$\(([a-z-]+)(?:\s+([^)]*?))?\s*\)')
SUBSTITUTIONS = {'var', 'find-pkg-share'}
PARAM_TYPES = {'str': str, 'int': int, 'float': float, 'bool': bool}


@dataclass
class Arg:
    """One ``<arg>``: its default (None: required) and its ``<choice>`` values."""

    default: str | None
    choices: list[str]


@dataclass
class Param:
    """One ``<param>`` of a node: a file (`source`) or a name, `kind` (type) and value."""

    source: str | None = None
    name: str | None = None
    kind: str | None = None
    value: str | None = None


@dataclass
class LaunchNode:
    """One ``<node>``."""

    pkg: str
    executable: str
    name: str | None
    namespace: str | None = None
    params: list[Param] = field(default_factory=list)
    #: Its ``if`` condition (e.g. ``$(var markers)``), None: always started.
    condition: str | None = None


@dataclass
class LaunchFile:
    """What a launch file declares, and what is wrong with its structure."""

    args: dict[str, Arg]
    nodes: list[LaunchNode]
    problems: list[str]


def parse(path: Path) -> LaunchFile:
    """Read `path`; structural problems (unknown elements, attributes) go in problems."""
    root = ET.parse(path).getroot()
    problems: list[str] = []

    def check(element: ET.Element) -> None:
        tag = element.tag
        if tag not in ATTRIBUTES:
            problems.append(f'unknown element <{tag}>')
            return
        for attr in sorted(set(element.attrib) - ATTRIBUTES[tag]):
            problems.append(f'<{tag}> has an unknown attribute {attr}')
        for child in element:
            if child.tag not in CHILDREN[tag]:
                problems.append(f'<{child.tag}> is not allowed in <{tag}>')
            check(child)

    check(root)
    args: dict[str, Arg] = {}
    nodes: list[LaunchNode] = []
    for element in root:
        if element.tag == 'arg':
            if element.get('name') in args:
                problems.append(f'arg {element.get("name")} is declared twice')
            args[element.get('name')] = Arg(element.get('default'),
                                            [c.get('value') for c in element])
        elif element.tag == 'node':
            if element.get('on_exit') not in (None, 'shutdown'):
                problems.append(f'node {element.get("exec")}: on_exit must be shutdown')
            node = LaunchNode(element.get('pkg'), element.get('exec'), element.get('name'),
                              element.get('namespace'), condition=element.get('if'))
            for p in element:
                node.params.append(Param(p.get('from'), p.get('name'), p.get('type'),
                                         p.get('value')))
            nodes.append(node)
    return LaunchFile(args, nodes, problems)


def parse_resolved(path: Path) -> LaunchFile:
    """Return `parse` of `path` with each node's pkg, exec and name at the args' defaults."""
    launch = parse(path)
    defaults = {name: arg.default for name, arg in launch.args.items()}
    launch.nodes = [dataclasses.replace(
        node, pkg=resolve(node.pkg or '', defaults), name=resolve(node.name or '', defaults),
        executable=resolve(node.executable or '', defaults)) for node in launch.nodes]
    return launch


def substitutions(text: str) -> list[tuple[str, str]]:
    return [(m.group(1), (m.group(2) or '').strip()) for m in SUBSTITUTION.finditer(text)]


def resolve(text: str, values: dict[str, str | None]) -> str | None:
    """Return `text` with its substitutions performed; None if an arg has no value."""
    out = text
    for m in list(SUBSTITUTION.finditer(text)):
        kind, arg = m.group(1), (m.group(2) or '').strip()
        if kind == 'var':
            value = values.get(arg)
        else:
            value = get_package_share_directory(arg)
        if value is None:
            return None
        out = out.replace(m.group(0), value, 1)
    return out


def coerce(text: str, type_name: str):
    """Convert a resolved value as launch does for a ``<param>`` with ``type``."""
    kind = PARAM_TYPES[type_name]
    if kind is str:
        return text
    if kind is bool:
        value = yaml.safe_load({'1': 'true', '0': 'false'}.get(text, text))
        if not isinstance(value, bool):
            raise ValueError(f'{text!r} is not a bool')
        return value
    return kind(text)


def spec_type(spec) -> str:
    """Return the launch ``type`` of a parameter spec (list_of_... for an array)."""
    if spec.array_type is not None:
        return 'list_of_float' if spec.array_type == ParameterType.PARAMETER_DOUBLE_ARRAY \
            else 'list_of_str'
    return {bool: 'bool', int: 'int', float: 'float', str: 'str'}[type(spec.default)]


def invalid_choice(node: str, name: str, text: str, type_name: str) -> bool:
    try:
        return check_spec(node, name, coerce(text, type_name)) is not None
    except ValueError:
        return True


def check_spec(node: str, name: str, value) -> str | None:
    """Return why `value` is not valid for parameter `name` of `node`, or None."""
    spec = wiring.node_specs(node)[name]
    expected = PARAM_TYPES[spec_type(spec)]
    if type(value) is not expected:
        return f'{value!r} is not a {expected.__name__}'
    if spec.choices and value not in spec.choices:
        return f'{value!r} is not one of {", ".join(spec.choices)}'
    if spec.low is not None and value < spec.low or spec.high is not None and value > spec.high:
        return f'{value!r} is outside [{spec.low}, {spec.high}]'
    return None


def problems_of(path: Path) -> list[str]:
    """Return everything wrong with the launch file at `path` (empty: nothing)."""
    launch = parse(path)
    problems = list(launch.problems)
    defaults = {name: arg.default for name, arg in launch.args.items()}
    for name, arg in launch.args.items():
        if arg.choices and arg.default is not None and arg.default not in arg.choices:
            problems.append(f'arg {name}: default {arg.default!r} is not one of its choices')
    used: set[str] = set()
    for node in launch.nodes:
        # A plant's package, executable and name may be arguments (plant, plant_package):
        # the check is of their defaults.
        for text in (node.pkg, node.executable, node.name):
            for kind, arg in substitutions(text or ''):
                used.add(arg)
                if kind != 'var' or arg not in launch.args:
                    problems.append(f'node {node.executable}: {text}: no such <arg>')
        node = dataclasses.replace(
            node, pkg=resolve(node.pkg or '', defaults), name=resolve(node.name or '', defaults),
            executable=resolve(node.executable or '', defaults))
        where = f'node {node.executable}'
        if not node.pkg or not node.executable:
            problems.append(f'{where}: a node needs pkg and exec')
            continue
        try:
            prefix = Path(get_package_prefix(node.pkg))
        except (PackageNotFoundError, ValueError):
            problems.append(f'{where}: package {node.pkg} is not in the ament index')
            continue
        if prefix != WORKSPACE / 'install' / node.pkg:
            problems.append(f'{where}: package {node.pkg} is not one of this workspace')
        exe = prefix / 'lib' / node.pkg / node.executable
        if not (exe.is_file() and exe.stat().st_mode & 0o111):
            problems.append(f'{where}: {node.pkg} has no executable {node.executable}')
        if node.executable not in wiring.NODES or wiring.PACKAGES[node.executable] != node.pkg:
            problems.append(f'{where}: not a node of the wiring in package {node.pkg}')
            continue
        if node.name != node.executable:
            problems.append(f'{where}: name {node.name!r} would miss its section of the file')
        if node.condition is not None:
            found = substitutions(node.condition)
            if len(found) != 1 or found[0][0] != 'var' or found[0][1] not in launch.args:
                problems.append(f'{where}: if={node.condition!r}: not one $(var <arg>)')
            else:
                used.add(found[0][1])
                if (defaults[found[0][1]] or '').lower() not in ('true', 'false', '1', '0'):
                    problems.append(f'{where}: if={node.condition!r}: its default is not a '
                                    'boolean')
        if node.namespace is not None:
            for kind, arg in substitutions(node.namespace):
                used.add(arg)
                if kind != 'var' or arg not in launch.args:
                    problems.append(f'{where}: namespace {node.namespace}: no such <arg>')
            try:
                topics.check_namespace(resolve(node.namespace, defaults) or '/')
            except ValueError as exc:
                problems.append(f'{where}: {exc}')
        specs = wiring.node_specs(node.executable)
        seen_value = False
        files = 0
        values = {}
        for param in node.params:
            for text in (param.source, param.value):
                for kind, arg in substitutions(text or ''):
                    if kind not in SUBSTITUTIONS:
                        problems.append(f'{where}: unknown substitution $({kind})')
                    elif kind == 'var':
                        used.add(arg)
                        if arg not in launch.args:
                            problems.append(f'{where}: $(var {arg}) has no <arg>')
            if param.source is not None:
                files += 1
                if seen_value:
                    problems.append(f'{where}: <param from=> after a name/value param would '
                                    'override it')
                try:
                    source = resolve(param.source, defaults)
                except (PackageNotFoundError, ValueError) as exc:
                    problems.append(f'{where}: {param.source}: {exc}')
                    continue
                if source is None or not Path(source).is_file():
                    problems.append(f'{where}: no parameter file {source or param.source}')
                continue
            seen_value = True
            if param.name not in specs:
                problems.append(f'{where}: {node.executable} declares no parameter {param.name}')
                continue
            if param.kind != spec_type(specs[param.name]):
                problems.append(f'{where}: {param.name} needs type="'
                                f'{spec_type(specs[param.name])}", not {param.kind!r}')
                continue
            if param.kind not in PARAM_TYPES:
                problems.append(f'{where}: {param.name}: this check knows no {param.kind}')
                continue
            text = resolve(param.value or '', defaults)
            if text is None:
                continue  # an argument without default: the user must give it
            try:
                value = coerce(text, param.kind)
            except ValueError as exc:
                problems.append(f'{where}: {param.name}: {exc}')
                continue
            reason = check_spec(node.executable, param.name, value)
            if reason:
                problems.append(f'{where}: {param.name} = {reason}')
            values[param.name] = value
            for kind, arg in substitutions(param.value or ''):
                choices = launch.args[arg].choices if arg in launch.args else []
                bad = [c for c in choices
                       if kind == 'var'
                       and invalid_choice(node.executable, param.name, c, param.kind)]
                if bad:
                    problems.append(f'arg {arg}: choices {bad} are not valid {param.name}')
        if files == 0:
            problems.append(f'{where}: no <param from=> parameter file')
        if node.executable != 'replay_node':
            try:
                wiring.robot_params({n: s.default for n, s in specs.items()} | values)
            except SwarmClfError as exc:
                problems.append(f'{where}: {exc}')
    for name in sorted(set(launch.args) - used):
        problems.append(f'arg {name} is never used')
    return problems


def rewrite(tmp_path: Path, old: str, new: str, name: str = 'swarm.launch.xml') -> Path:
    text = (SOURCE_DIR / name).read_text(encoding='utf-8')
    assert old in text
    path = tmp_path / name
    path.write_text(text.replace(old, new, 1), encoding='utf-8')
    return path


def test_the_launch_files_are_installed_as_they_are():
    installed = Path(get_package_share_directory('swarm_bringup')) / 'launch'
    names = sorted(p.name for p in LAUNCH_FILES)
    assert 'swarm.launch.xml' in names
    assert sorted(p.name for p in installed.glob('*.launch.xml')) == names
    for path in LAUNCH_FILES:
        assert (installed / path.name).read_bytes() == path.read_bytes()


@pytest.mark.parametrize('path', LAUNCH_FILES, ids=lambda p: p.name)
def test_a_launch_file_has_no_problem(path):
    assert problems_of(path) == []


def test_swarm_launch_starts_the_graph_with_the_run_arguments():
    launch = parse(SOURCE_DIR / 'swarm.launch.xml')
    assert [n.executable for n in launch.nodes] == ['metrics_node', 'controller_node',
                                                    'markers_node', '$(var plant)']
    # markers_node only with markers:=true.
    assert [n.condition for n in launch.nodes] == [None, None, '$(var markers)', None]
    # The plant is an argument; by default the simulator, in its package.
    assert launch.args['plant'].default == 'simulator_node'
    assert wiring.PACKAGES['simulator_node'] == launch.args['plant_package'].default
    launch = parse_resolved(SOURCE_DIR / 'swarm.launch.xml')
    assert {'num_robots', 'strategy', 'timing_mode', 'seed', 'run_name', 'bag_dir'} <= set(
        launch.args)
    assert not launch.args['strategy'].choices  # any registered strategy (the controller checks)
    assert launch.args['timing_mode'].choices == list(wiring.TIMING_MODES)
    fed = {n.executable: {p.name: p.value for p in n.params if p.name} for n in launch.nodes}
    for node in fed.values():
        assert node['num_robots'] == '$(var num_robots)'
        # Every node on the same transport, or transport:=batched would be half ignored.
        assert node['transport'] == '$(var transport)'
    assert launch.args['transport'].choices == list(topics.TRANSPORTS)
    assert fed['simulator_node']['arena_width'] == '$(var arena_width)'
    # The recorder takes the run's extent from the plant, never a duration of its own.
    assert 'duration' in fed['simulator_node'] and 'duration' not in fed['metrics_node']
    # The default timing is lockstep, so the pose timeout is the lockstep one.
    assert launch.args['timing_mode'].default == 'lockstep'
    assert float(launch.args['pose_timeout'].default) == wiring.LOCKSTEP_POSE_TIMEOUT


def test_every_strategy_argument_takes_any_registered_strategy():
    """No hand-written list: a strategy registered in swarm_core needs no launch edit."""
    found = []
    for path in LAUNCH_FILES:
        arg = ET.parse(path).getroot().find("arg[@name='strategy']")
        if arg is None:
            continue
        found.append(path.name)
        assert list(arg) == [], f'{path.name}: a <choice> list lags the registry'
        assert arg.get('default') in STRATEGIES, path.name
        assert 'swarm_core.strategies' in arg.get('description', ''), path.name
    assert {'live.launch.xml', 'swarm.launch.xml'} <= set(found)


@pytest.mark.parametrize('old, new, problem', [
    ('<param name="strategy"', '<param name="stratgy"',
     'controller_node declares no parameter stratgy'),
    ('pkg="swarm_clf_controller"', 'pkg="swarm_clf_controllers"',
     'package swarm_clf_controllers is not in the ament index'),
    ('default="swarm_kinematic_sim"', 'default="swarm_robotarium"',
     'node simulator_node: not a node of the wiring in package swarm_robotarium'),
    ('name="plant" default="simulator_node"', 'name="plant" default="gazebo_plant"',
     'swarm_kinematic_sim has no executable gazebo_plant'),
    ('exec="controller_node"', 'exec="control_node"',
     'swarm_clf_controller has no executable control_node'),
    ('swarm_ros)/config/swarm.yaml"/>', 'swarm_ros)/config/swarm.yml"/>',
     'no parameter file'),
    ('name="profile" default="table1"', 'name="profile" default="khepera"',
     'no parameter file'),
    ('value="$(var seed)"', 'value="$(var sed)"', '$(var sed) has no <arg>'),
    ('default="clf_ca"', 'default="clf_cb"', "strategy = 'clf_cb' is not one of clf, clf_ca"),
    ('name="timing_mode" default="lockstep"', 'name="timing_mode" default="stepwise"',
     "default 'stepwise' is not one of its choices"),
    ('<choice value="realtime"/>', '<choice value="realtime"/><choice value="fast"/>',
     "choices ['fast'] are not valid timing_mode"),
    ('name="markers" default="false"', 'name="markers" default="maybe"',
     "if='$(var markers)': its default is not a boolean"),
    ('name="num_robots" default="6"', 'name="num_robots" default="1"',
     'num_robots = 1 is outside [2'),
    ('name="duration" default="40.0"', 'name="duration" default="forever"',
     "duration: could not convert string to float: 'forever'"),
    ('name="seed" type="int"', 'name="seed" type="float"', 'seed needs type="int"'),
    ('name="namespace" default="/"', 'name="namespace" default="lab1"',
     "namespace='lab1' is not a ROS namespace"),
    ('namespace="$(var namespace)" output', 'namespace="$(var ns)" output',
     'namespace $(var ns): no such <arg>'),
    ('name="seed" type="int"', 'name="seed"', 'seed needs type="int", not None'),
    ('exec="metrics_node" name="metrics_node"', 'exe="metrics_node" name="metrics_node"',
     '<node> has an unknown attribute exe'),
    ('name="$(var plant)"', 'name="sim"', "name 'sim' would miss its section"),
    ('exec="$(var plant)"', 'exec="$(var plnt)"', '$(var plnt): no such <arg>'),
    ('on_exit="shutdown"', 'on_exit="restart"', 'on_exit must be shutdown'),
    ('$(find-pkg-share swarm_ros)', '$(find-package-share swarm_ros)',
     'unknown substitution $(find-package-share)'),
])
def test_the_check_catches_a_broken_launch_file(tmp_path, old, new, problem):
    problems = problems_of(rewrite(tmp_path, old, new))
    assert any(problem in p for p in problems), problems


def test_the_check_catches_a_file_after_a_name_value_param(tmp_path):
    file_param = '    <param from="$(find-pkg-share swarm_ros)/config/swarm.yaml"/>\n'
    text = (SOURCE_DIR / 'swarm.launch.xml').read_text(encoding='utf-8')
    head, tail = text.split(file_param, 1)
    moved = tail.replace('  </node>', file_param + '  </node>', 1)
    path = tmp_path / 'swarm.launch.xml'
    path.write_text(head + moved, encoding='utf-8')
    assert any('<param from=> after a name/value param' in p for p in problems_of(path))


def test_the_check_catches_an_unused_argument(tmp_path):
    path = rewrite(tmp_path, '<arg name="bag_dir"', '<arg name="robots" default="6"/>\n'
                   '  <arg name="bag_dir"')
    assert 'arg robots is never used' in problems_of(path)


def launch_ros_arguments(node: LaunchNode, values: dict[str, str], folder: Path) -> list[str]:
    """Return the ROS arguments launch_ros gives `node`: its name, then its files in order."""
    args = ['--ros-args', '-r', f'__node:={node.name}']
    if node.namespace is not None:
        args += ['-r', f'__ns:={resolve(node.namespace, values)}']
    for k, param in enumerate(node.params):
        if param.source is not None:
            args += ['--params-file', resolve(param.source, values)]
            continue
        value = coerce(resolve(param.value, values), param.kind)
        path = folder / f'{node.name}_{k}.yaml'
        path.write_text(yaml.dump({'/**': {'ros__parameters': {param.name: value}}}),
                        encoding='utf-8')
        args += ['--params-file', str(path)]
    return args


def started(node: LaunchNode, values: dict[str, str]) -> bool:
    """Return whether launch starts `node`: its ``if`` is true (launch's true or 1)."""
    if node.condition is None:
        return True
    return resolve(node.condition, values).strip().lower() in ('true', '1')


def start_nodes(launch: LaunchFile, values: dict[str, str], folder: Path,
                also: tuple[str, ...] = ()) -> dict[str, dict]:
    """Start each node of `launch` in-process as launched; return its parameter values.

    Those of its name/value params, and those named in `also`.
    """
    out = {}
    for node in launch.nodes:
        if not started(node, values):
            continue
        context = Context()
        rclpy.init(context=context,
                   args=[node.executable, *launch_ros_arguments(node, values, folder)])
        try:
            instance = NODE_CLASSES[node.executable](context=context)
            names = [p.name for p in node.params if p.name] + list(also)
            out[node.executable] = {name: instance.get_parameter(name).value
                                    for name in names}
            out[node.executable]['(namespace)'] = instance.get_namespace()
            close = getattr(instance, 'close', None)
            if close is not None:
                close()
            instance.destroy_node()
        finally:
            rclpy.try_shutdown(context=context)
    return out


RUN = {'num_robots': '9', 'strategy': 'sa', 'timing_mode': 'realtime', 'seed': '3',
       'duration': '12', 'pose_timeout': '0.5', 'run_name': 'launched', 'namespace': '/lab1',
       'markers': 'true'}


def test_a_launch_value_overrides_the_parameter_file(tmp_path):
    launch = parse_resolved(SOURCE_DIR / 'swarm.launch.xml')
    values = {**{n: a.default for n, a in launch.args.items()}, **RUN,
              'bag_dir': str(tmp_path / 'bags')}
    got = start_nodes(launch, values, tmp_path)
    for node in launch.nodes:
        for param in node.params:
            if param.name:
                expected = coerce(resolve(param.value, values), param.kind)
                assert got[node.executable][param.name] == expected, (node.executable, param.name)
    # Each of these differs from the file, so the file could have won.
    assert got['controller_node']['num_robots'] == 9
    assert got['controller_node']['strategy'] == 'sa'
    assert got['simulator_node']['duration'] == 12.0
    assert {got[node]['(namespace)'] for node in got} == {'/lab1'}
    assert got['markers_node']['num_robots'] == 9 and got['markers_node']['pose_timeout'] == 0.5


def test_markers_start_only_when_asked():
    launch = parse_resolved(SOURCE_DIR / 'swarm.launch.xml')
    defaults = {n: a.default for n, a in launch.args.items()}
    launched = [n.executable for n in launch.nodes if started(n, defaults)]
    assert 'markers_node' not in launched and 'controller_node' in launched
    launched = [n.executable for n in launch.nodes if started(n, {**defaults, 'markers': '1'})]
    assert 'markers_node' in launched


def test_a_file_after_the_launch_values_would_win(tmp_path):
    # The order matters: a node whose file came last would get the file's num_robots.
    launch = parse_resolved(SOURCE_DIR / 'swarm.launch.xml')
    controller = next(n for n in launch.nodes if n.executable == 'controller_node')
    controller.params = controller.params[1:] + controller.params[:1]
    launch.nodes = [controller]
    values = {**{n: a.default for n, a in launch.args.items()}, **RUN}
    got = start_nodes(launch, values, tmp_path)
    assert got['controller_node']['num_robots'] == 6
    assert got['controller_node']['strategy'] == 'clf_ca'


def test_the_profile_argument_gives_every_node_its_robot_model(tmp_path):
    launch = parse_resolved(SOURCE_DIR / 'swarm.launch.xml')
    assert launch.args['profile'].default == PROFILE_NAMES[0] == 'table1'
    assert launch.args['profile'].choices == list(PROFILE_NAMES)
    share = get_package_share_directory('swarm_ros')
    for node in launch.nodes:
        # swarm.yaml, then the profile's file (whose '/**' overrides swarm.yaml's).
        files = [resolve(p.source, {'profile': 'gritsbot'}) for p in node.params
                 if p.source is not None]
        assert files == [f'{share}/config/swarm.yaml', f'{share}/config/gritsbot.yaml']
    values = {**{n: a.default for n, a in launch.args.items()}, **RUN,
              'bag_dir': str(tmp_path / 'bags'), 'profile': 'gritsbot'}
    got = start_nodes(launch, values, tmp_path, also=MODEL_FIELDS)
    expected = profile_values('gritsbot')
    assert expected['d_iw'] != profile_values('table1')['d_iw']  # the file could lose
    for node, params in got.items():
        assert {f: params[f] for f in MODEL_FIELDS} == expected, node
        assert params['num_robots'] == 9  # the launch values still win over both files
