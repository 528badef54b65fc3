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
import time

import numpy as np
import pytest
from swarm_analysis.run_data import read_run
from swarm_bringup.graph import GraphConfig, node_command, node_parameters
from swarm_core.geometry import transmit_poses
from swarm_core.initial import random_poses
from swarm_core.params import SwarmParams
from swarm_core.rollout import rollout


def test_three_processes_aggregate_and_record(tmp_path):
    duration = 40.0
    # Lockstep: a pose set may wait (a loaded machine); the run must not differ for it.
    values = node_parameters(GraphConfig(seed=11, duration=duration, bag_dir=str(tmp_path),
                                         run_name='mp'))
    metrics = subprocess.Popen(node_command('metrics_node', values['metrics_node']))
    controller = subprocess.Popen(node_command('controller_node', values['controller_node']))
    simulator = subprocess.Popen(node_command('simulator_node', values['simulator_node']))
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


@pytest.mark.parametrize('exe', ['simulator_node', 'controller_node', 'metrics_node'])
def test_a_bad_start_says_what_is_wrong_without_a_traceback(exe, tmp_path):
    for extra, expected in ((['-p', 'r:=-1.0'], 'Parameter r out of range'),
                            (['-p', 'd_min:=0.3'], 'invalid d_min=0.3: allowed'),
                            (['--params-file', str(tmp_path / 'missing.yaml')],
                             'cannot start ROS')):
        cmd = node_command(exe, {'bag_dir': str(tmp_path)} if exe == 'metrics_node' else {})
        out = subprocess.run(cmd + extra, capture_output=True, text=True, timeout=60)
        assert out.returncode == 2, out.stderr
        assert expected in out.stderr and 'Traceback' not in out.stderr


def _start_graph(tmp_path, name):
    # The parameter file's defaults, except that the simulator runs until stopped.
    metrics = subprocess.Popen(node_command('metrics_node', {
        'bag_dir': str(tmp_path), 'run_name': name}), stderr=subprocess.PIPE, text=True)
    controller = subprocess.Popen(node_command('controller_node'))
    simulator = subprocess.Popen(node_command('simulator_node', {'duration': 0.0}))
    return metrics, controller, simulator


def _wait_for_steps(path: Path, timeout: float = 60.0) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        # The writer flushes a chunk every 256 KiB of data.
        if any(p.stat().st_size > 600_000 for p in path.glob('*.mcap')):
            return
        time.sleep(0.2)
    raise AssertionError(f'{path} did not grow')


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_recorder_closes_its_bag_cleanly_on_a_signal(tmp_path, signum):
    metrics, controller, simulator = _start_graph(tmp_path, 'sig')
    try:
        _wait_for_steps(tmp_path / 'sig')
        metrics.send_signal(signum)
        assert metrics.wait(timeout=30) == 0
    finally:
        for proc in (simulator, controller, metrics):
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
            proc.wait(timeout=30)
    assert (tmp_path / 'sig' / 'metadata.yaml').is_file()
    run = read_run(tmp_path / 'sig')
    assert run.complete and run.source == 'rosbag2'
    # Stopped mid-run: at most the last step's poses may be partly in.
    assert all('1 of' in w and 'incomplete' in w for w in run.warnings)
    assert len(run.metrics) > 50 and run.poses.shape[0] >= len(run.metrics)


def test_a_killed_recorder_leaves_a_bag_readable_to_its_last_chunk(tmp_path):
    metrics, controller, simulator = _start_graph(tmp_path, 'killed')
    try:
        _wait_for_steps(tmp_path / 'killed')
        metrics.kill()
        metrics.wait(timeout=30)
    finally:
        for proc in (simulator, controller):
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout=30)
    assert not (tmp_path / 'killed' / 'metadata.yaml').exists()
    run = read_run(tmp_path / 'killed')
    assert not run.complete and run.warnings
    assert run.poses.shape[0] > 50 and len(run.metrics) > 50
    assert run.seed == 1
