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

"""The installed nodes at the largest N: a long start-up shows progress and stops on a signal.

At the top of the num_robots range a per-robot node creates thousands of DDS entities
before it runs (the cmd_vel adapter two per robot, about a minute at N = 5000 here); it
says so every few seconds, and SIGTERM or SIGINT in the middle of it ends the process
within a few seconds with one line. Above the range the node refuses to start.
"""

from __future__ import annotations

import signal
import subprocess
import threading
import time

import pytest
from swarm_bringup.graph import node_command, node_specs

#: Wall time within which a signalled process must be gone [s] (generous: a loaded box).
BOUND_S = 5.0
N_MAX = node_specs('cmd_vel_adapter')['num_robots'].high


class Running:
    """A node executable, with its output read as it comes."""

    def __init__(self, node: str, values: dict) -> None:
        self.proc = subprocess.Popen(node_command(node, values), stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True)
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(line.rstrip('\n'))

    def wait_for(self, condition, timeout: float = 120.0) -> None:
        end = time.monotonic() + timeout
        while time.monotonic() < end and self.proc.poll() is None:
            if condition():
                return
            time.sleep(0.05)
        self.proc.kill()
        pytest.fail(f'condition not met; output: {self.lines[-5:]}')

    def rss_mb(self) -> float:
        with open(f'/proc/{self.proc.pid}/status', encoding='ascii') as status:
            for line in status:
                if line.startswith('VmRSS:'):
                    return int(line.split()[1]) / 1024
        return 0.0

    def stop(self, signum: int) -> float:
        start = time.monotonic()
        self.proc.send_signal(signum)
        try:
            self.proc.wait(timeout=30.0)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            pytest.fail(f'still running 30 s after {signal.Signals(signum).name}')
        took = time.monotonic() - start
        self._reader.join(timeout=5.0)
        return took


def test_the_adapter_at_the_largest_n_shows_progress_and_stops_on_sigterm():
    node = Running('cmd_vel_adapter', {'num_robots': N_MAX})
    node.wait_for(lambda: any('still starting after' in x for x in node.lines))
    took = node.stop(signal.SIGTERM)
    assert node.proc.returncode == 0, node.lines
    assert any(x.startswith('cmd_vel_adapter: stopped by SIGTERM during start-up')
               for x in node.lines), node.lines
    assert not any('Traceback' in x for x in node.lines)
    assert took < BOUND_S


def test_per_robot_markers_at_the_largest_n_stop_on_sigint_while_subscribing():
    node = Running('markers_node', {'num_robots': N_MAX, 'transport': 'per_robot'})
    # Imports take about 100 MB; each subscription about 0.1 MB more.
    node.wait_for(lambda: node.rss_mb() > 250.0)
    took = node.stop(signal.SIGINT)
    assert node.proc.returncode == 0, node.lines
    assert any(x.startswith('markers_node: stopped by SIGINT during start-up')
               for x in node.lines), node.lines
    assert took < BOUND_S


def test_above_the_range_the_node_refuses_to_start():
    out = subprocess.run(node_command('markers_node', {'num_robots': N_MAX + 1}),
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    assert 'num_robots' in out.stderr and str(N_MAX + 1) in out.stderr
