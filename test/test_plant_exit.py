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

"""A launch whose plant exits ends, with the plant's status, and its bag is not cut.

The plant of every launch file shuts the launch down when it exits (`on_exit="shutdown"`):
a simulator that dies at start-up (no room for N robots in the arena) no longer leaves a
controller and a recorder running with nothing to do. When the plant finishes its run,
that same shutdown sends SIGINT to the recorder at once; the recorder then finishes its
bag before it closes (`linger_after_signal`), as `run_node` lets a node do.
"""

from __future__ import annotations

from pathlib import Path
import re
import signal
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ElementTree

from conftest import WORKSPACE
from swarm_analysis.run_data import read_run
from swarm_bringup.graph import GraphConfig, node_command, node_parameters
from swarm_ros.plant_registry import plants

LAUNCH = WORKSPACE / 'src' / 'swarm_bringup' / 'launch'


def test_every_launched_plant_shuts_the_launch_down_when_it_exits():
    plants_launched = []
    for path in sorted(LAUNCH.glob('*.launch.xml')):
        root = ElementTree.parse(path).getroot()
        defaults = {arg.get('name'): arg.get('default') for arg in root.iter('arg')}
        for node in root.iter('node'):
            exe = re.sub(r'\$\(var (\w+)\)', lambda m: defaults.get(m.group(1)) or '',
                         node.get('exec', ''))
            if exe in plants():
                plants_launched.append((path.name, exe, node.get('on_exit')))
    assert plants_launched, 'no launch file starts a plant'
    assert all(on_exit == 'shutdown' for _, _, on_exit in plants_launched), plants_launched


def test_a_plant_with_no_room_fails_at_start_up_with_its_error():
    values = node_parameters(GraphConfig(num_robots=200, duration=1.0))
    done = subprocess.run(node_command('simulator_node', values['simulator_node']),
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert 'place 200 robots in 3.2 m x 2.0 m' in done.stderr, done.stderr[-2000:]


def test_a_recorder_stopped_as_its_plant_finishes_completes_the_bag(tmp_path):
    """SIGINT to the recorder the moment the simulator exits, as the launch sends it."""
    duration = 3.0
    values = node_parameters(GraphConfig(duration=duration, seed=4, bag_dir=str(tmp_path),
                                         run_name='cut', num_robots=300, arena=(8.0, 6.0),
                                         transport='batched'))
    procs = {node: subprocess.Popen(node_command(node, values[node]), stderr=subprocess.PIPE,
                                    text=True)
             for node in ('metrics_node', 'controller_node', 'simulator_node')}
    try:
        assert procs['simulator_node'].wait(timeout=180) == 0
        procs['metrics_node'].send_signal(signal.SIGINT)
        procs['controller_node'].send_signal(signal.SIGINT)
        # 0, or killed by that SIGINT when it came after the recorder had closed its bag
        # (its handlers are put back then, as it exits).
        assert procs['metrics_node'].wait(timeout=30) in (0, -signal.SIGINT)
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                proc.kill()
            proc.wait(timeout=30)
    run = read_run(tmp_path / 'cut')
    steps = int(round(duration / 0.033)) + 1
    assert run.complete and run.completeness['missed'] == {}, run.completeness
    assert run.completeness['ended'] == 'complete'
    assert run.poses.shape[0] == steps and len(run.metrics) == steps


def test_run_node_lets_a_node_finish_what_it_must_after_a_signal(tmp_path):
    """A node whose work ends 1 s after SIGINT: closed only once it is done."""
    script = textwrap.dedent(f"""
        import os, signal, sys, threading, time
        from rclpy.node import Node
        from swarm_ros.node_main import run_node

        class Lingering(Node):
            def __init__(self):
                super().__init__('lingering')
                self.done = False
                self.stopped_at = None
                self.create_timer(0.05, self.tick)
                threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT)).start()

            def tick(self):
                if self.stopped_at is None:
                    self.stopped_at = time.monotonic() + 1.5
                elif time.monotonic() > self.stopped_at:
                    self.done = True

            def linger_after_signal(self):
                return 3.0

            def close(self):
                open({str(tmp_path / 'closed')!r}, 'w').write(str(self.done))

        sys.exit(run_node(Lingering, package='p', name='lingering', doc='', specs={{}},
                          args=[]))
    """)
    done = subprocess.run([sys.executable, '-c', script], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0, done.stderr
    assert Path(tmp_path / 'closed').read_text() == 'True'
