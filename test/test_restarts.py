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

"""Restarts: any one node of the running multi-process graph restarted, and it resumes.

In each timing mode the simulator, then the controller, then the metrics node is stopped
and started again with the same command line, as a user would from a terminal. A test
node in this process watches /swarm/metrics: after each restart the graph must go on.
A restarted simulator begins a new run (its poses go back to step 0 in lockstep, its
simulator_info has a new run id), which the recorder puts in a bag of its own.
"""

from __future__ import annotations

from pathlib import Path
import re
import signal
import subprocess
import time

import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from swarm_analysis.run_data import read_run
from swarm_bringup.graph import GraphConfig, node_command, node_parameters
from swarm_core.geometry import transmit_poses
from swarm_core.initial import random_poses
from swarm_core.params import SwarmParams
from swarm_core.rollout import rollout
from swarm_interfaces.msg import SwarmMetrics
from swarm_ros import topics
from swarm_ros.messages import ns_from_time
from swarm_ros.qos import DATA_QOS

SEED = 5
PERIOD_NS = 33_000_000


class Watcher:
    """Receives /swarm/metrics in this process: (receive time, stamp) of each."""

    def __init__(self) -> None:
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = Node('restart_watcher', context=self.context)
        self.got: list[tuple[float, int]] = []
        self.node.create_subscription(
            SwarmMetrics, topics.METRICS_TOPIC,
            lambda m: self.got.append((time.monotonic(), ns_from_time(m.header.stamp))),
            DATA_QOS)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def wait(self, condition, timeout: float = 60.0, what: str = '') -> None:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)
            if condition():
                return
        raise AssertionError(f'the graph did not resume: {what} within {timeout} s')

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)

    def since(self, t: float) -> list[int]:
        return [stamp for when, stamp in self.got if when > t]

    def close(self) -> None:
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def went_back(stamps: list[int], before: int) -> int:
    """Return how many stamps followed the first one below `before` (0 if none)."""
    back = [i for i, s in enumerate(stamps) if s < before]
    return len(stamps) - back[0] if back else 0


def stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=30) == 0


@pytest.mark.parametrize('timing, transport, kill', [('lockstep', 'per_robot', False),
                                                     ('realtime', 'per_robot', False),
                                                     ('lockstep', 'batched', False),
                                                     ('lockstep', 'per_robot', True)])
def test_any_one_node_restarted_and_the_graph_resumes(tmp_path, timing, transport, kill):
    """Restart each node in turn (the simulator by SIGKILL where `kill`)."""
    bags = tmp_path / 'bags'
    config = GraphConfig(seed=SEED, duration=0.0, timing_mode=timing, bag_dir=str(bags),
                         run_name='r', transport=transport)
    values = node_parameters(config)
    commands = {node: node_command(node, values[node]) for node in values}
    # The recorder's log (both of its processes), to read what it says of each bag.
    log = open(tmp_path / 'metrics_node.log', 'w')

    def start(node: str) -> subprocess.Popen:
        return subprocess.Popen(commands[node], stderr=log if node == 'metrics_node' else None)

    procs = {node: start(node) for node in ('metrics_node', 'controller_node', 'simulator_node')}
    watcher = Watcher()
    lockstep = timing == 'lockstep'
    try:
        watcher.wait(lambda: len(watcher.got) >= 40, what='first 40 steps')
        phases = []
        for node in ('simulator_node', 'controller_node', 'metrics_node'):
            before = max(stamp for _, stamp in watcher.got)
            if kill and node == 'simulator_node':
                # Killed: no goodbye to discovery; the old bag must still hold only its run.
                procs[node].kill()
                procs[node].wait(timeout=30)
            else:
                stop(procs[node])
            restarted = time.monotonic()
            procs[node] = start(node)
            if node == 'simulator_node' and lockstep:
                # A new run: step 0 again, then on.
                watcher.wait(lambda: went_back(watcher.since(restarted), before) >= 40,
                             what='40 steps of the new run')
            else:
                # A restarted recorder first works through what queued while it started
                # (a lockstep simulator does not wait for it): give it 200 steps.
                steps = 200 if node == 'metrics_node' else 40
                watcher.wait(lambda: len(watcher.since(restarted)) >= steps,
                             what=f'{steps} steps after {node}')
                if node == 'metrics_node':
                    # Its latched simulator_info comes once discovery matched its reader.
                    watcher.wait(lambda: watcher.node.count_subscribers(
                        topics.SIMULATOR_INFO_TOPIC) >= 1, what='the info reader')
                    watcher.spin_for(1.0)
            phases.append((node, before))
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        for proc in procs.values():
            proc.wait(timeout=30)
        watcher.close()
        log.close()
    # Three bags: run 1 (until the simulator's restart), run 2 (until the recorder's),
    # and what the restarted recorder saw of run 2.
    assert sorted(p.name for p in bags.iterdir()) == ['r', 'r_2', 'r_3']
    runs = [read_run(bags / name) for name in ('r', 'r_2', 'r_3')]
    # "bag closed" names what that bag holds, not what the node published in all.
    closed = dict(re.findall(r'bag closed: (\S+) \((\d+) metrics messages\)',
                             (tmp_path / 'metrics_node.log').read_text()))
    assert {Path(path).name: int(count) for path, count in closed.items()} == {
        name: len(run.metrics) for name, run in zip(('r', 'r_2', 'r_3'), runs)}
    for run in runs:
        assert run.complete and len(run.metrics) >= 20
        assert not any('disagree' in w or 'backwards' in w for w in run.warnings), run.warnings
        assert run.metrics.stamps_ns.size == np.unique(run.metrics.stamps_ns).size
    ids = [run.run_info.get('run_id') for run in runs]
    assert ids[0] and ids[1] and ids[0] != ids[1] and ids[2] == ids[1]
    if lockstep:
        # Both runs from step 0, and each equals the core's run from the same poses,
        # across the controller's restart too (it decides the step it finds waiting).
        assert runs[0].pose_stamps_ns[0] == 0 and runs[1].pose_stamps_ns[0] == 0
        assert runs[2].pose_stamps_ns[0] > 0
        params = SwarmParams()
        # A bag cut by a signal may end with a decision whose poses it did not get.
        steps = max(int(max(run.pose_stamps_ns[-1], run.switching.stamps_ns[-1]) // PERIOD_NS)
                    for run in runs) + 1
        core = rollout(random_poses(6, seed=SEED, params=params), params, 'clf_ca', steps,
                       observe=transmit_poses)
        for run in runs:
            k = (run.pose_stamps_ns // PERIOD_NS).astype(int)
            assert np.array_equal(run.pose_stamps_ns, k * PERIOD_NS)
            assert np.array_equal(run.poses[:, :, :2], core.poses[k, :, :2])
            decided = (run.switching.stamps_ns // PERIOD_NS).astype(int)
            assert np.array_equal(run.switching.modes, core.modes[decided])
