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

"""swarm_core is pure: importing all of it loads no rclpy and no message package."""

from __future__ import annotations

import json
from pathlib import Path
import pkgutil
import subprocess
import sys

import swarm_core

PACKAGE_DIR = Path(swarm_core.__file__).resolve().parent

# Runs in a fresh interpreter, so that nothing else of the test session is loaded.
PROBE = """
import importlib, json, pkgutil, sys
import swarm_core
names = [m.name for m in pkgutil.iter_modules(swarm_core.__path__, 'swarm_core.')]
for name in names:
    importlib.import_module(name)
ros = sorted(m for m in sys.modules
             if m.split('.')[0] in ('rclpy', 'rosidl_parser', 'rosidl_runtime_py',
                                    'builtin_interfaces', 'rcl_interfaces', 'rosbags', 'mcap')
             or m.split('.')[0].endswith('_msgs') or m.split('.')[0] == 'swarm_ros'
             or m.split('.')[0] == 'swarm_interfaces')
print(json.dumps({'modules': names, 'ros': ros}))
"""


def test_importing_every_module_loads_nothing_of_ros():
    out = subprocess.run([sys.executable, '-c', PROBE], capture_output=True, text=True,
                         check=True, timeout=120)
    found = json.loads(out.stdout)
    expected = sorted(f'swarm_core.{m.name}' for m in pkgutil.iter_modules([str(PACKAGE_DIR)]))
    assert sorted(found['modules']) == expected and len(expected) >= 11
    assert found['ros'] == []


def test_the_probe_would_see_a_ros_import():
    # The check above is only worth something if it catches a ROS import.
    probe = PROBE.replace('import swarm_core\n', 'import swarm_core\nimport rclpy\n', 1)
    out = subprocess.run([sys.executable, '-c', probe], capture_output=True, text=True,
                         check=True, timeout=120)
    assert 'rclpy' in json.loads(out.stdout)['ros']


def test_the_package_declares_only_numpy_and_scipy():
    xml = (Path(__file__).resolve().parents[1] / 'package.xml').read_text(encoding='utf-8')
    depends = sorted(line.strip() for line in xml.splitlines() if '<exec_depend>' in line)
    assert depends == ['<exec_depend>python3-numpy</exec_depend>',
                       '<exec_depend>python3-scipy</exec_depend>']
