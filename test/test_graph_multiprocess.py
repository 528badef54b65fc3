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

"""The three entry points as separate processes, started as a user starts them."""

from __future__ import annotations

from pathlib import Path
import signal
import subprocess

from ament_index_python.packages import get_package_prefix, get_package_share_directory
import numpy as np
from swarm_clf_controller.bag_io import read_run
from swarm_clf_controller.rollout import rollout
from swarm_kinematic_sim.geometry import transmit_poses
from swarm_kinematic_sim.initial import random_poses
from swarm_kinematic_sim.params import SwarmParams


def executable(pkg: str, exe: str, yaml: str, **params) -> list[str]:
    cmd = [str(Path(get_package_prefix(pkg)) / 'lib' / pkg / exe), '--ros-args',
           '--params-file', str(Path(get_package_share_directory(pkg)) / 'config' / yaml)]
    for key, value in params.items():
        cmd += ['-p', f'{key}:={value}']
    return cmd


def test_three_processes_aggregate_and_record(tmp_path):
    duration = 40.0
    metrics = subprocess.Popen(executable(
        'swarm_clf_controller', 'metrics_node', 'metrics.yaml', bag_dir=str(tmp_path),
        run_name='mp', stop_after=duration))
    controller = subprocess.Popen(executable(
        'swarm_clf_controller', 'controller_node', 'controller.yaml'))
    simulator = subprocess.Popen(executable(
        'swarm_kinematic_sim', 'simulator_node', 'simulator.yaml', seed=11,
        duration=duration))
    try:
        assert simulator.wait(timeout=300) == 0
        assert metrics.wait(timeout=60) == 0
    finally:
        for proc in (controller, simulator, metrics):
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
    assert controller.wait(timeout=30) == 0
    run = read_run(tmp_path / 'mp')
    assert run.complete and not run.warnings
    steps = int(round(duration / 0.033))
    assert run.poses.shape == (steps + 1, 6, 3)
    assert run.run_info.get('seed') == 11 or run.seed == 11
    assert run.metrics.kappa[-1] == 1.0
    assert np.all(run.metrics.collisions == 0)
    assert run.metrics.delta[-1] < run.metrics.delta[0]
    # Lockstep across processes is as deterministic as in one: the core's trajectory.
    params = SwarmParams()
    core = rollout(random_poses(6, seed=11, params=params), params, 'clf_ca', steps,
                   observe=transmit_poses)
    assert np.array_equal(run.switching.modes[:steps], core.modes)
    assert np.array_equal(run.poses[:, :, :2], core.poses[:, :, :2])
