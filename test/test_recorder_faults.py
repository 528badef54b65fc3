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

"""The recorder against hostile parameters and a hostile disk."""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import time

import pytest
from swarm_bringup.graph import GraphConfig, node_command, node_parameters
import yaml


@pytest.mark.parametrize('run_name', ['../../escaped_run', '/tmp/absolute_run', '..',
                                      'a/b', '-rf'])
def test_a_run_name_that_leaves_bag_dir_is_refused_naming_it(tmp_path, run_name):
    bag_dir = tmp_path / 'deep' / 'bags'
    out = subprocess.run(
        node_command('metrics_node', {'bag_dir': str(bag_dir), 'run_name': run_name}),
        capture_output=True, text=True, timeout=60)
    assert out.returncode == 2, out.stderr
    assert f'invalid run_name={run_name!r}' in out.stderr and 'Traceback' not in out.stderr
    # Nothing was created, inside bag_dir or outside it.
    assert not any(tmp_path.rglob('*.mcap')) and not bag_dir.exists()


def test_a_recorder_whose_plant_died_closes_its_bag_and_says_so(tmp_path):
    values = node_parameters(GraphConfig(duration=40.0, bag_dir=str(tmp_path), run_name='x'))
    procs = {exe: subprocess.Popen(node_command(exe, values[exe]), stderr=subprocess.PIPE,
                                   text=True)
             for exe in ('metrics_node', 'controller_node', 'simulator_node')}
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not any((tmp_path / 'x').glob('*.mcap')):
            time.sleep(0.1)
        time.sleep(1.0)
        procs['simulator_node'].kill()
        _out, err = procs['metrics_node'].communicate(timeout=60)
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
            proc.communicate(timeout=30)
    # Discovery forgets a killed process after its lease (Fast DDS: 20 s), then end_timeout.
    assert procs['metrics_node'].returncode == 1, err
    assert 'the plant left before the last step 1212' in err, err
    meta = yaml.safe_load((tmp_path / 'x' / 'metadata.yaml').read_text())
    run = json.loads(meta['rosbag2_bagfile_information']['custom_data']['swarm_clf.run'])
    record = run['completeness']
    assert record['ended'] == 'the plant stopped before its last step'
    assert record['missed']['/robot_0/pose']['steps'][-1][1] == 1212


@pytest.fixture
def small_disk(tmp_path):
    """Mount a 512 KiB tmpfs for the test, unmount it after (needs root, else skipped)."""
    where = tmp_path / 'disk'
    where.mkdir()
    if shutil.which('mount') is None:
        pytest.skip('no mount command')
    done = subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=512k', 'tmpfs', str(where)],
                          capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f'cannot mount a tmpfs here: {done.stderr.strip()}')
    yield where
    if subprocess.run(['umount', str(where)], capture_output=True).returncode:
        subprocess.run(['umount', '-l', str(where)], check=False)


def test_a_full_disk_stops_the_recording_not_the_metrics(small_disk):
    from swarm_bringup.lockstep import run_graph
    from swarm_analysis.run_data import read_run
    duration = 20.0
    result = run_graph(GraphConfig(duration=duration, bag_dir=str(small_disk),
                                   run_name='full'))
    # The metrics went on to the last step, after the disk was full.
    final_step = int(round(duration / 0.033))
    assert result.final_metrics is not None
    stamp = result.final_metrics.header.stamp
    assert stamp.sec * 10**9 + stamp.nanosec == final_step * 33_000_000
    bag = small_disk / 'full'
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())
    run_info = json.loads(meta['rosbag2_bagfile_information']['custom_data']['swarm_clf.run'])
    assert run_info['completeness']['ended'].startswith('write failed: ')
    assert 'No space left on device' in run_info['completeness']['ended']
    # Readable up to its last complete chunk, and said to be incomplete.
    run = read_run(bag)
    assert 50 < len(run.metrics) < final_step and not run.status.complete


def test_a_forged_simulator_info_while_the_poses_flow_splits_no_bag(tmp_path):
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from std_msgs.msg import String
    from swarm_clf_controller.controller_node import ControllerNode
    from swarm_recorder.metrics_node import MetricsNode
    from swarm_core.initial import random_poses
    from swarm_ros.messages import pose_messages
    from swarm_ros.qos import DATA_QOS, INFO_QOS
    from geometry_msgs.msg import PoseStamped

    context = Context()
    rclpy.init(context=context)
    try:
        metrics = MetricsNode(context=context, parameter_overrides=[
            Parameter('bag_dir', value=str(tmp_path)), Parameter('run_name', value='f')])
        controller = ControllerNode(context=context)
        plant = rclpy.create_node('fake_plant', context=context)
        robots = [plant.create_publisher(PoseStamped, f'/robot_{i}/pose', DATA_QOS)
                  for i in range(6)]
        info = plant.create_publisher(String, '/swarm/simulator_info', INFO_QOS)
        executor = SingleThreadedExecutor(context=context)
        for node in (metrics, controller, plant):
            executor.add_node(node)

        def describe(run_id: str) -> None:
            # The run's description, as a plant publishes it.
            info.publish(String(data=json.dumps({
                'run_id': run_id, 'num_robots': 6, 'robot_prefix': 'robot',
                'timing': 'lockstep', 'period_ns': 33_000_000, 'final_step': None,
                'first_stamp_ns': 0})))

        def steps(ks) -> None:
            for k in ks:
                for pub, msg in zip(robots, pose_messages(random_poses(6, seed=k),
                                                          k * 33_000_000)):
                    pub.publish(msg)
                end = time.monotonic() + 0.05
                while time.monotonic() < end:
                    executor.spin_once(timeout_sec=0.005)

        describe('real')
        end = time.monotonic() + 10
        while time.monotonic() < end and not all(p.get_subscription_count() >= 2
                                                 for p in robots):
            executor.spin_once(timeout_sec=0.05)
        steps(range(0, 30))
        describe('forged')
        steps(range(30, 60))
        assert metrics.runs == 0 and controller.decisions >= 50
        metrics.close()
        assert sorted(p.name for p in tmp_path.iterdir()) == ['f']
    finally:
        rclpy.try_shutdown(context=context)
