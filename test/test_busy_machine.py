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

"""A run that always finishes, with a bag that holds all of it, on a busy machine.

The demo's four processes (as `make demo` starts them) run beside two CPU hogs, one per
core, five times; a recorder that starts late makes the lockstep plant wait for it, and
in realtime leaves a bag whose metadata names the steps it missed.
"""

from __future__ import annotations

from collections import defaultdict
import json
from pathlib import Path
import signal
import subprocess
import sys
import time

from mcap.reader import make_reader
import pytest
from swarm_bringup.graph import GraphConfig, node_command, node_parameters, run_timeout
import yaml

DEMO_NODES = ('metrics_node', 'controller_node', 'markers_node', 'simulator_node')


def _bag_stamps(bag: Path) -> dict[str, list[int]]:
    """Return the log times of every message of the bag, per topic, in file order."""
    out: dict[str, list[int]] = defaultdict(list)
    (mcap,) = bag.glob('*.mcap')
    with mcap.open('rb') as stream:
        for _schema, channel, message in make_reader(stream).iter_messages():
            out[channel.topic].append(message.log_time)
    return out


def _completeness(bag: Path) -> dict:
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())
    run = json.loads(meta['rosbag2_bagfile_information']['custom_data']['swarm_clf.run'])
    return run['completeness']


def _stop(procs) -> None:
    for proc in procs:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
    for proc in procs:
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.fixture
def two_cpu_hogs():
    """Two busy Python loops, one per core, for as long as the test runs."""
    hogs = [subprocess.Popen([sys.executable, '-c', 'while True: pass']) for _ in range(2)]
    yield hogs
    for hog in hogs:
        hog.kill()
        hog.wait()


def test_the_demo_graph_finishes_with_a_whole_bag_beside_two_cpu_hogs(tmp_path, two_cpu_hogs):
    duration, n = 40.0, 6
    steps = int(round(duration / 0.033)) + 1  # 1213: steps 0 to 1212
    walls = []
    for attempt in range(5):
        name = f'busy{attempt}'
        values = node_parameters(GraphConfig(num_robots=n, duration=duration, seed=1 + attempt,
                                             bag_dir=str(tmp_path), run_name=name))
        procs = {exe: subprocess.Popen(node_command(exe, values[exe]),
                                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                 for exe in DEMO_NODES}
        start = time.monotonic()
        try:
            limit = run_timeout(duration, n)
            assert procs['simulator_node'].wait(timeout=limit) == 0, f'run {attempt}'
            assert procs['metrics_node'].wait(timeout=60) == 0, f'run {attempt}'
        finally:
            walls.append(time.monotonic() - start)
            _stop(procs.values())
        bag = tmp_path / name
        stamps = _bag_stamps(bag)
        per_step = [f'/robot_{i}/pose' for i in range(n)] + [
            '/swarm/switching_string', '/swarm/metrics']
        for topic in per_step:
            assert len(set(stamps[topic])) == steps, (attempt, topic, len(set(stamps[topic])))
        for i in range(n):
            assert len(stamps[f'/robot_{i}/mode']) == steps, (attempt, i)
        assert min(stamps['/swarm/metrics']) == 0, attempt
        record = _completeness(bag)
        assert record == {'final_step': steps - 1, 'expected_steps': steps,
                          'ended': 'complete', 'missed': {}}, attempt
    print(f'wall times beside two hogs: {", ".join(f"{w:.1f}" for w in walls)} s')


def _plant_and_controller(values: dict) -> list[subprocess.Popen]:
    return [subprocess.Popen(node_command('controller_node', values['controller_node'])),
            subprocess.Popen(node_command('simulator_node', values['simulator_node']),
                             stderr=subprocess.PIPE, text=True)]


def test_a_recorder_two_seconds_late_in_realtime_names_the_steps_it_missed(tmp_path):
    duration = 8.0
    values = node_parameters(GraphConfig(duration=duration, timing_mode='realtime',
                                         bag_dir=str(tmp_path), run_name='late'))
    procs = _plant_and_controller(values)
    try:
        time.sleep(2.0)
        metrics = subprocess.Popen(node_command('metrics_node', values['metrics_node']),
                                   stderr=subprocess.PIPE, text=True)
        procs.append(metrics)
        _out, err = metrics.communicate(timeout=duration + 60)
        assert metrics.returncode == 1, err
    finally:
        _stop(procs)
    record = _completeness(tmp_path / 'late')
    steps = int(round(duration / 0.033)) + 1
    assert record['ended'] == 'missed steps' and record['expected_steps'] == steps
    for i in range(6):
        miss = record['missed'][f'/robot_{i}/pose']
        assert miss['estimated'] and miss['expected'] == steps
        # The recorder came about 2 s (60 steps) late: those steps, from step 0, are gone.
        # The count is exact; where they were is estimated from the stamps, in periods. A
        # plant whose timer runs late on a loaded machine skips periods (it does not catch
        # up), so the missed steps span at least as many periods, more under load, and a
        # skipped period later in the run looks like a gap too (seen at load 6: 44 steps
        # missed over the first 62 periods, and 6 skipped periods later).
        missed = steps - miss['recorded']
        assert 30 <= missed < steps - 60, miss
        (first, last), *later = miss['steps']
        assert first == 0 and last + 1 >= missed - 3, miss
        assert all(b - a < last - first for a, b in later), miss  # later gaps: shorter
    assert '/robot_0/pose' in err and 'misses steps' in err
    analyzed = subprocess.run(
        [sys.executable, '-m', 'swarm_analysis.analyze_cli', str(tmp_path / 'late'),
         '--out', str(tmp_path / 'late_analysis')], capture_output=True, text=True,
        timeout=120)
    assert analyzed.returncode != 0
    assert 'missed' in analyzed.stdout + analyzed.stderr


def test_in_lockstep_the_plant_waits_for_a_recorder_two_seconds_late(tmp_path):
    duration = 3.0
    values = node_parameters(GraphConfig(duration=duration, bag_dir=str(tmp_path),
                                         run_name='wait'))
    procs = _plant_and_controller(values)
    try:
        time.sleep(2.0)
        assert procs[1].poll() is None  # the plant did not run off without the recorder
        metrics = subprocess.Popen(node_command('metrics_node', values['metrics_node']))
        procs.append(metrics)
        assert metrics.wait(timeout=run_timeout(duration, 6)) == 0
        assert procs[1].wait(timeout=30) == 0
        plant_log = procs[1].stderr.read()
    finally:
        _stop(procs)
    waits = [line for line in plant_log.splitlines() if 'waiting before step 0' in line]
    assert waits and 'metrics_node' in waits[-1]
    assert plant_log.index(waits[-1]) < plant_log.index('step 0 of')
    steps = int(round(duration / 0.033)) + 1
    record = _completeness(tmp_path / 'wait')
    assert record['ended'] == 'complete' and record['expected_steps'] == steps
    stamps = _bag_stamps(tmp_path / 'wait')
    assert len(set(stamps['/robot_0/pose'])) == steps and min(stamps['/swarm/metrics']) == 0


def test_a_plant_names_the_node_that_never_came_and_exits_1(tmp_path):
    values = node_parameters(GraphConfig(duration=1.0, bag_dir=str(tmp_path)))
    plant = subprocess.Popen(
        node_command('simulator_node', dict(values['simulator_node'], start_timeout=2.0)),
        stderr=subprocess.PIPE, text=True)
    try:
        _out, err = plant.communicate(timeout=60)
    finally:
        _stop([plant])
    assert plant.returncode == 1
    assert 'start_timeout' in err and 'controller_node' in err and 'metrics_node' in err
