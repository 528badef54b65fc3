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

"""Namespaces: `-r __ns:=/lab1` moves a whole graph, and two graphs share one domain.

Two swarms of the same size, with different seeds, run at the same time on one ROS
domain, each graph in its own namespace and in processes of its own, as ``ros2 run ...
--ros-args -r __ns:=/lab1`` starts them. Neither may see the other: each bag holds only
its namespace's topics and equals the core's run of its own seed, bit for bit.
"""

from __future__ import annotations

import signal
import subprocess

import numpy as np
from swarm_analysis.run_data import read_run
from swarm_bringup.graph import GraphConfig, node_command, node_parameters
from swarm_bringup.lockstep import run_graph
from swarm_core.geometry import transmit_poses
from swarm_core.initial import random_poses
from swarm_core.params import SwarmParams
from swarm_core.rollout import rollout

DURATION = 3.0
STEPS = int(round(DURATION / 0.033))


def core_run(seed: int):
    params = SwarmParams()
    return rollout(random_poses(6, seed=seed, params=params), params, 'clf_ca', STEPS,
                   observe=transmit_poses)


def check_bag(path, namespace: str, seed: int) -> None:
    run = read_run(path)
    assert run.complete and not run.warnings, run.warnings
    assert run.namespace == namespace and run.run_info['namespace'] == namespace
    # Only this graph's topics, under their qualified names (and the bag's own record).
    assert all(t.startswith(namespace + '/') or t == '/swarm/run_info'
               for t in run.topic_counts), sorted(run.topic_counts)
    assert run.seed == seed
    core = core_run(seed)
    assert run.poses.shape == (STEPS + 1, 6, 3)
    assert np.array_equal(run.switching.modes[:STEPS], core.modes)
    assert np.array_equal(run.poses[:, :, :2], core.poses[:, :, :2])


def test_two_graphs_in_two_namespaces_share_a_domain(tmp_path):
    graphs = {'/lab1': 21, '/lab2': 22}
    procs = []
    try:
        for namespace, seed in graphs.items():
            values = node_parameters(GraphConfig(seed=seed, duration=DURATION,
                                                 bag_dir=str(tmp_path), run_name=namespace[1:]))
            for node in ('metrics_node', 'controller_node', 'simulator_node'):
                procs.append(subprocess.Popen(node_command(node, values[node], namespace)))
        simulators = procs[2::3]
        for proc in simulators:
            assert proc.wait(timeout=120) == 0
        for proc in procs[0::3]:
            assert proc.wait(timeout=60) == 0  # the recorders stop after the duration
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        for proc in procs:
            proc.wait(timeout=30)
    for namespace, seed in graphs.items():
        check_bag(tmp_path / namespace[1:], namespace, seed)


def test_a_graph_in_a_namespace_in_one_process(tmp_path):
    run_graph(GraphConfig(seed=23, duration=DURATION, bag_dir=str(tmp_path), run_name='ns',
                          namespace='/lab3/swarm_a'))
    check_bag(tmp_path / 'ns', '/lab3/swarm_a', 23)
