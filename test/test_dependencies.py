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

"""Dependencies point down: core, then glue, then node packages, then the runners.

Every import of every module of a package (and its package.xml) may name only the
packages below it: swarm_core nothing of ROS, swarm_ros only swarm_core and the
messages (swarm_interfaces), the simulator
and the controller each other never, and only swarm_bringup both.
"""

from __future__ import annotations

import ast
from pathlib import Path
import xml.etree.ElementTree as ElementTree

from conftest import WORKSPACE
import pytest

SRC = WORKSPACE / 'src'
OURS = ('swarm_core', 'swarm_interfaces', 'swarm_ros', 'swarm_kinematic_sim',
        'swarm_clf_controller', 'swarm_analysis', 'swarm_recorder', 'swarm_robots',
        'swarm_robotarium', 'swarm_mujoco', 'swarm_bringup')
ALLOWED = {
    'swarm_core': set(),
    'swarm_ros': {'swarm_core', 'swarm_interfaces'},
    'swarm_kinematic_sim': {'swarm_core', 'swarm_ros', 'swarm_interfaces'},
    'swarm_clf_controller': {'swarm_core', 'swarm_ros', 'swarm_interfaces'},
    'swarm_analysis': {'swarm_core', 'swarm_ros', 'swarm_interfaces'},
    'swarm_recorder': {'swarm_core', 'swarm_ros', 'swarm_interfaces', 'swarm_analysis'},
    'swarm_robots': {'swarm_core', 'swarm_ros'},
    'swarm_robotarium': {'swarm_core', 'swarm_ros', 'swarm_interfaces'},
    'swarm_mujoco': {'swarm_core', 'swarm_ros', 'swarm_interfaces'},
    'swarm_bringup': {'swarm_core', 'swarm_ros', 'swarm_interfaces', 'swarm_kinematic_sim',
                      'swarm_clf_controller', 'swarm_analysis', 'swarm_recorder',
                      'swarm_robotarium', 'swarm_robots'},
}


def imported_roots(path: Path) -> set[str]:
    """Return the top-level names of every module `path` imports, anywhere in it."""
    roots = set()
    for node in ast.walk(ast.parse(path.read_text(encoding='utf-8'))):
        if isinstance(node, ast.Import):
            roots.update(alias.name.split('.')[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            roots.add(node.module.split('.')[0])
    return roots


@pytest.mark.parametrize('package', list(ALLOWED))
def test_modules_import_only_the_packages_below(package):
    modules = sorted((SRC / package / package).glob('*.py'))
    assert modules
    for path in modules:
        ours = imported_roots(path) & set(OURS) - {package}
        assert ours <= ALLOWED[package], f'{path.name} imports {sorted(ours)}'


@pytest.mark.parametrize('package', list(ALLOWED))
def test_package_xml_depends_only_on_the_packages_below(package):
    root = ElementTree.parse(SRC / package / 'package.xml').getroot()
    depends = {e.text for e in root if e.tag.endswith('depend')}
    assert depends & set(OURS) <= ALLOWED[package]


def test_the_check_sees_an_import_inside_a_function(tmp_path):
    probe = tmp_path / 'probe.py'
    probe.write_text('def f():\n    from swarm_kinematic_sim import simulator_node\n')
    assert 'swarm_kinematic_sim' in imported_roots(probe)


def test_swarm_core_imports_no_ros_at_all():
    ros = {'rclpy', 'rcl_interfaces', 'builtin_interfaces', 'std_msgs', 'geometry_msgs',
           'rosgraph_msgs', 'rosbags', 'mcap', 'ament_index_python'}
    for path in sorted((SRC / 'swarm_core' / 'swarm_core').glob('*.py')):
        found = imported_roots(path)
        assert not found & ros and not any(r.endswith('_msgs') for r in found), path.name
