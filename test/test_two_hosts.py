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

"""Two hosts: the simulator on one, controller and recorder on the other, over a veth.

Two network namespaces joined by a veth pair stand for two machines: link-local
addresses (169.254.x.1 and .2, chosen by this test), a multicast route for DDS discovery,
`ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET` (LOCALHOST would keep each side alone) and
`FASTDDS_BUILTIN_TRANSPORTS=UDPv4` (else Fast DDS would take the shared memory that the
namespaces share). Nothing can leave: each namespace holds only its loopback and its end
of the pair. The lockstep run must equal the one-host run, that is the core's, bit for
bit. Skipped, with the reason, where namespaces cannot be made (not root, no iproute2).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess

import numpy as np
import pytest
from swarm_analysis.run_data import read_run
from swarm_bringup.graph import GraphConfig, node_command, node_parameters
from swarm_core.geometry import transmit_poses
from swarm_core.initial import random_poses
from swarm_core.params import SwarmParams
from swarm_core.rollout import rollout


def _ip(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(['ip', *args], capture_output=True, text=True, timeout=30)


@pytest.fixture
def two_hosts():
    """Yield (namespace, veth end) of the two hosts; remove the namespaces afterwards."""
    if os.geteuid() != 0 or shutil.which('ip') is None:
        pytest.skip('network namespaces need root and iproute2')
    tag = os.getpid() % 10000
    hosts = (f'swarm_a{tag}', f'swarm_b{tag}')
    ends = (f'swa{tag}', f'swb{tag}')
    subnet = 1 + os.getpid() % 250
    made = []
    try:
        for host in hosts:
            out = _ip('netns', 'add', host)
            if out.returncode != 0:
                pytest.skip(f'cannot make a network namespace: {out.stderr.strip()}')
            made.append(host)
        steps = [('link', 'add', ends[0], 'netns', hosts[0], 'type', 'veth', 'peer', 'name',
                  ends[1], 'netns', hosts[1])]
        for k, (host, end) in enumerate(zip(hosts, ends)):
            steps += [('-n', host, 'link', 'set', 'lo', 'up'),
                      ('-n', host, 'addr', 'add', f'169.254.{subnet}.{k + 1}/24', 'dev', end),
                      ('-n', host, 'link', 'set', end, 'up', 'multicast', 'on'),
                      ('-n', host, 'route', 'add', '224.0.0.0/4', 'dev', end)]
        for step in steps:
            out = _ip(*step)
            if out.returncode != 0:
                pytest.skip(f'cannot join the namespaces (ip {" ".join(step)}): '
                            f'{out.stderr.strip()}')
        yield tuple(zip(hosts, ends))
    finally:
        for host in made:
            _ip('netns', 'del', host)


def test_a_lockstep_run_across_two_hosts_equals_the_core_bit_for_bit(two_hosts, tmp_path):
    duration, seed = 4.0, 13
    values = node_parameters(GraphConfig(duration=duration, seed=seed, bag_dir=str(tmp_path),
                                         run_name='two_hosts'))
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET',
               FASTDDS_BUILTIN_TRANSPORTS='UDPv4')
    procs = []

    def start(host: str, node: str) -> subprocess.Popen:
        proc = subprocess.Popen(['ip', 'netns', 'exec', host,
                                 *node_command(node, values[node])],
                                env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                text=True)
        procs.append(proc)
        return proc

    try:
        (host_a, end_a), (host_b, _) = two_hosts
        metrics = start(host_a, 'metrics_node')
        start(host_a, 'controller_node')
        simulator = start(host_b, 'simulator_node')
        assert simulator.wait(timeout=180) == 0, simulator.stderr.read()
        assert metrics.wait(timeout=60) == 0, metrics.stderr.read()
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        for proc in procs:
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
    # The run went over the veth: the controller's side received the simulator's poses.
    stats = json.loads(_ip('-n', host_a, '-s', '-j', 'link', 'show', end_a).stdout)
    assert stats[0]['stats64']['rx']['bytes'] > 100_000
    run = read_run(tmp_path / 'two_hosts')
    params = SwarmParams()
    steps = int(round(duration / params.T))
    assert run.complete and not run.warnings
    assert run.poses.shape == (steps + 1, 6, 3)
    core = rollout(random_poses(6, seed=seed, params=params), params, 'clf_ca', steps,
                   observe=transmit_poses)
    assert np.array_equal(run.switching.modes[:steps], core.modes)
    assert np.array_equal(run.poses[:, :, :2], core.poses[:, :, :2])
