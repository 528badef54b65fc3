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

"""The controller stands alone: built without the simulator, it drives a swarm.

``colcon build --packages-up-to swarm_clf_controller`` into a fresh build and install
folder must leave out the simulator, the recorder and the offline tooling (swarm_analysis,
the one package that needs matplotlib); the controller of that install then drives a short
lockstep run of the workspace's own simulator and recorder, in a process whose environment
holds only the venv and that one install.
"""

from __future__ import annotations

import os
from pathlib import Path
import shlex
import subprocess

from conftest import WORKSPACE
import pytest
from swarm_analysis.run_data import read_run
from swarm_bringup.graph import GraphConfig, node_command, node_parameters

UP_TO = ('swarm_core', 'swarm_interfaces', 'swarm_ros', 'swarm_clf_controller')


def clean_env(tmp_install: Path | None) -> dict[str, str]:
    """Return an environment with the venv and, if given, only `tmp_install` sourced."""
    keep = {k: os.environ[k] for k in ('HOME', 'ROS_DOMAIN_ID', 'ROS_DISTRO',
                                       'ROS_AUTOMATIC_DISCOVERY_RANGE',
                                       'FASTRTPS_DEFAULT_PROFILES_FILE', 'ROS_HOME')
            if k in os.environ}
    script = f'. {shlex.quote(str(WORKSPACE / "tools" / "env.sh"))} ' \
             f'{shlex.quote(str(WORKSPACE))} build'
    if tmp_install is not None:
        script += f' && . {shlex.quote(str(tmp_install / "setup.bash"))}'
    out = subprocess.run(['bash', '-c', script + ' && env -0'], env=dict(
        keep, PATH='/usr/local/bin:/usr/bin:/bin'), capture_output=True, check=True,
        timeout=60)
    pairs = (item.split('=', 1) for item in out.stdout.decode().split('\0') if '=' in item)
    return dict(pairs)


@pytest.fixture(scope='module')
def controller_install(tmp_path_factory):
    """Build the controller and what it depends on, and nothing else, into a new prefix."""
    base = tmp_path_factory.mktemp('standalone')
    env = clean_env(None)
    listed = subprocess.run(
        ['colcon', 'list', '--names-only', '--base-paths', str(WORKSPACE / 'src'),
         '--packages-up-to', 'swarm_clf_controller'],
        env=env, capture_output=True, text=True, check=True, timeout=120)
    build = subprocess.run(
        ['colcon', 'build', '--base-paths', str(WORKSPACE / 'src'),
         '--build-base', str(base / 'build'), '--install-base', str(base / 'install'),
         '--packages-up-to', 'swarm_clf_controller', '--event-handlers', 'console_direct-',
         '--cmake-args', '-DBUILD_TESTING=OFF'],
        cwd=base, env=env, capture_output=True, text=True, timeout=600)
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-3000:]
    return base / 'install', sorted(listed.stdout.split())


def test_the_controller_needs_neither_simulator_nor_runners(controller_install):
    install, listed = controller_install
    assert listed == sorted(UP_TO)
    built = sorted(p.name for p in install.iterdir() if p.is_dir())
    assert built == sorted(UP_TO)
    env = clean_env(install)
    probe = subprocess.run(
        ['python', '-c', 'import importlib.util as u; import swarm_clf_controller.controller_node;'
         ' print([u.find_spec(p) for p in ("swarm_kinematic_sim", "swarm_recorder",'
         ' "swarm_analysis")])'],
        env=env, capture_output=True, text=True, timeout=60)
    assert probe.returncode == 0, probe.stderr
    assert probe.stdout.strip() == '[None, None, None]'


def test_the_controller_from_that_install_drives_a_swarm(controller_install, tmp_path):
    install, _ = controller_install
    env = clean_env(install)
    duration = 2.0
    values = node_parameters(GraphConfig(duration=duration, seed=5, bag_dir=str(tmp_path),
                                         run_name='alone'))
    procs = []

    def start(node: str, env: dict | None) -> subprocess.Popen:
        cmd = node_command(node, values[node])
        if env is not None:  # the same executable and file, from the standalone install
            package = 'swarm_clf_controller'
            cmd[0] = str(install / package / 'lib' / package / node)
            cmd[3] = str(install / 'swarm_ros' / 'share' / 'swarm_ros' / 'config' /
                         'swarm.yaml')
        proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                text=True)
        procs.append(proc)
        return proc

    try:
        metrics = start('metrics_node', None)
        controller = start('controller_node', env)
        simulator = start('simulator_node', None)
        assert simulator.wait(timeout=120) == 0
        assert metrics.wait(timeout=60) == 0, metrics.stdout.read()
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.terminate()
            proc.wait(timeout=30)
    assert controller.returncode == 0
    run = read_run(tmp_path / 'alone')
    steps = int(round(duration / 0.033))
    assert run.complete and not run.warnings
    assert run.poses.shape == (steps + 1, 6, 3)
    assert len(run.switching) == steps + 1 and run.switching.modes.any()
    assert run.strategy == 'clf_ca'
