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

"""The colcon workspace: messages, installed executables and the ament index."""

from __future__ import annotations

import math
import os
from pathlib import Path
import re
import subprocess
import sys

from ament_index_python.packages import get_package_prefix, get_packages_with_prefixes
from conftest import WORKSPACE
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from swarm_core.profiles import PROFILE_NAMES
from swarm_interfaces.msg import SwarmMetrics, SwitchingString

PACKAGES = ('swarm_interfaces', 'swarm_core', 'swarm_ros', 'swarm_kinematic_sim',
            'swarm_clf_controller', 'swarm_analysis', 'swarm_recorder', 'swarm_robots',
            'swarm_robotarium', 'swarm_mujoco', 'swarm_bringup')
EXECUTABLES = {
    'swarm_kinematic_sim': ('simulator_node',),
    'swarm_clf_controller': ('controller_node', 'markers_node'),
    'swarm_analysis': ('swarm_analyze',),
    'swarm_recorder': ('metrics_node', 'replay_node'),
    'swarm_robots': ('cmd_vel_adapter',),
    'swarm_robotarium': ('robotarium_plant', 'swarm_robotarium_submission'),
    'swarm_mujoco': ('mujoco_plant',),
}


def test_metrics_message_survives_cdr_round_trip():
    msg = SwarmMetrics(num_robots=6, strategy='clf_ca', kappa=1.0, delta=12.25,
                       delta_tilde=5.83, eta=20.6, delta_star=5 - 1 / 6, v=0.5,
                       v_dot=-0.01, min_distance=0.123, collisions=2)
    msg.header.stamp.sec, msg.header.stamp.nanosec = 39, 996_000_000
    back = deserialize_message(serialize_message(msg), SwarmMetrics)
    assert back == msg


def test_switching_string_survives_cdr_round_trip_with_nan():
    msg = SwitchingString(modes=[True, False, True], g=[-1.5, 0.0, float('nan')],
                          stale=[2], compute_time=1e-4)
    back = deserialize_message(serialize_message(msg), SwitchingString)
    assert back.modes == [True, False, True]
    assert back.stale.tolist() == [2]
    assert back.g[:2].tolist() == [-1.5, 0.0] and math.isnan(back.g[2])


def test_every_package_is_in_the_ament_index():
    found = get_packages_with_prefixes()
    for pkg in PACKAGES:
        assert pkg in found, f'{pkg} missing from the ament index'
        assert Path(found[pkg]).resolve().is_relative_to((WORKSPACE / 'install').resolve())


@pytest.mark.parametrize('pkg,exe', [(p, e) for p, es in EXECUTABLES.items() for e in es])
def test_executables_are_where_ros2_run_looks(pkg, exe):
    path = Path(get_package_prefix(pkg)) / 'lib' / pkg / exe
    assert path.is_file() and os.access(path, os.X_OK), f'{path} is not an executable'
    out = subprocess.run([str(path), '--help'], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    if exe == 'swarm_robotarium_submission':  # a plain command, not a node
        assert exe in out.stdout and '--out' in out.stdout
        return
    if exe == 'swarm_analyze':  # the offline analysis, not a node
        assert 'usage: swarm_analyze' in out.stdout and '--figures' in out.stdout
        return
    shared = 'bag' if exe == 'replay_node' else 'num_robots'
    assert exe in out.stdout and shared in out.stdout and '--ros-args' in out.stdout


def test_the_parameter_file_is_installed():
    # swarm.yaml, and one file per robot profile (swarm_core.profiles).
    share = Path(get_package_prefix('swarm_ros')) / 'share' / 'swarm_ros' / 'config'
    assert sorted(p.name for p in share.glob('*.yaml')) == sorted(
        ['swarm.yaml', *(f'{name}.yaml' for name in PROFILE_NAMES)])


def test_python_is_the_venv_or_a_ros_install():
    # The entry points must run with the interpreter that has rclpy.
    assert sys.version_info[:2] == (3, 11) or os.environ.get('ROS_DISTRO') == 'jazzy'


def test_rclpy_is_jazzys_on_fast_dds():
    # The rclpy that imports is the one of the ament prefix that registers it, and it is
    # Jazzy's (rclpy 7.x; Humble's is 3.x, Kilted's 9.x), on the RMW the project is made
    # and measured with.
    import rclpy
    from rclpy.utilities import get_rmw_implementation_identifier
    prefix = Path(get_package_prefix('rclpy')).resolve()
    assert Path(rclpy.__file__).resolve().is_relative_to(prefix), \
        f'rclpy imports from {rclpy.__file__}, outside its ament prefix {prefix}'
    xml = (prefix / 'share' / 'rclpy' / 'package.xml').read_text(encoding='utf-8')
    version = re.search(r'<version>\s*([^<\s]+)\s*</version>', xml).group(1)
    assert version.split('.')[0] == '7', f"rclpy {version} is not Jazzy's 7.x"
    assert get_rmw_implementation_identifier() == 'rmw_fastrtps_cpp'
