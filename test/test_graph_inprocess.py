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

"""The node graph in one process, lockstep, as the experiment runner uses it."""

from __future__ import annotations

from collections import Counter
import json
from pathlib import Path
import time

import numpy as np
import pytest
from swarm_analysis.bag_reader import iter_raw_messages, make_typestore
from swarm_analysis.run_data import read_run
from swarm_bringup.graph import GraphConfig
from swarm_bringup.lockstep import run_graph
from swarm_core.geometry import transmit_poses
from swarm_core.initial import random_poses
from swarm_core.links import LinkConfig
from swarm_core.params import SwarmParams
from swarm_core.rollout import rollout
import yaml

N = 6
DURATION = 40.0
STEPS = int(round(DURATION / 0.033))


@pytest.fixture(scope='module')
def paper_run(tmp_path_factory):
    """One run of the paper's setting: N = 6, 40 s, clf_ca, seed 7."""
    bag_dir = tmp_path_factory.mktemp('bags')
    result = run_graph(GraphConfig(num_robots=N, duration=DURATION, strategy='clf_ca',
                                   seed=7, bag_dir=str(bag_dir), run_name='paper'))
    return result, read_run(result.bag_path)


def test_paper_run_aggregates_without_collision(paper_run):
    result, run = paper_run
    assert result.steps == STEPS
    final = result.final_metrics
    assert final.kappa == 1.0
    assert final.collisions == 0
    # Paper, Table 2: mean delta~ 5.8 over 100 runs; Fig. 5c keeps every run within a
    # few units of delta* = 4.83 at 40 s.
    assert final.delta_star <= final.delta_tilde < 8.0
    assert np.all(run.metrics.collisions == 0)


def test_bag_holds_exactly_what_was_published(paper_run):
    result, run = paper_run
    counts = Counter(run.topic_counts)
    for i in range(N):
        assert counts[f'/robot_{i}/pose'] == STEPS + 1
        assert counts[f'/robot_{i}/mode'] == STEPS + 1
    assert counts['/swarm/switching_string'] == STEPS + 1
    assert counts['/swarm/metrics'] == STEPS + 1
    # The run's description at its start, and at its end (finished, steps published).
    assert counts['/swarm/simulator_info'] == 2
    assert run.poses.shape == (STEPS + 1, N, 3)
    assert result.decisions == STEPS + 1
    # The bag's metadata.yaml alone says how to reproduce the run.
    meta = yaml.safe_load((Path(result.bag_path) / 'metadata.yaml').read_text())
    info = json.loads(meta['rosbag2_bagfile_information']['custom_data']['swarm_clf.run'])
    assert (info['seed'], info['strategy'], info['timing']) == (7, 'clf_ca', 'lockstep')
    assert info['parameters'] == SwarmParams().to_dict()


QOS_KEYS = ['history', 'depth', 'reliability', 'durability', 'deadline', 'lifespan',
            'liveliness', 'liveliness_lease_duration', 'avoid_ros_namespace_conventions']


def test_the_bag_is_one_rosbag2_takes_as_its_own(paper_run):
    # rosbag2's metadata format version 9: the keys, the distro, and real offered QoS
    # profiles, so that a rosbag2 replay latches /swarm/simulator_info.
    result, run = paper_run
    meta = yaml.safe_load((Path(result.bag_path) / 'metadata.yaml').read_text())
    info = meta['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert info['ros_distro'] == 'jazzy'
    for key in ('duration', 'starting_time', 'message_count', 'topics_with_message_count',
                'compression_format', 'compression_mode', 'relative_file_paths', 'files',
                'custom_data'):
        assert key in info, key
    qos = {t['topic_metadata']['name']: t['topic_metadata']['offered_qos_profiles']
           for t in info['topics_with_message_count']}
    for name, profiles in qos.items():
        if name == '/swarm/run_info':
            continue  # written by the recorder itself, offered by no publisher
        assert isinstance(profiles, list) and list(profiles[0]) == QOS_KEYS, name
    assert qos['/swarm/simulator_info'][0]['durability'] == 'transient_local'
    assert qos['/robot_0/pose'][0]['reliability'] == 'reliable'
    assert qos['/robot_0/pose'][0]['history'] == 'keep_all'


def test_every_bag_starts_with_a_complete_run_record(paper_run):
    result, run = paper_run
    messages, _ = iter_raw_messages(result.bag_path)
    first = messages[0]
    assert first.topic == '/swarm/run_info'
    record = json.loads(make_typestore().deserialize_cdr(first.data, first.msgtype).data)
    for key in ('num_robots', 'parameters', 'seed', 'duration', 'timing', 'arena',
                'strategy', 'log_time'):
        assert key in record, key
    assert record['seed'] == 7 and record['timing'] == 'lockstep'
    assert record['log_time'] == 'header_stamp'
    assert not run.warnings


def test_graph_reproduces_the_core_trajectory_bit_for_bit(paper_run):
    _result, run = paper_run
    params = SwarmParams()
    poses0 = random_poses(N, seed=7, params=params)
    core = rollout(poses0, params, 'clf_ca', STEPS, observe=transmit_poses)
    recorded = run.poses
    # x and y travel as float64 unchanged; theta only as a quaternion.
    assert np.array_equal(recorded[:, :, :2], core.poses[:, :, :2])
    assert np.array_equal(recorded[:, :, 2], transmit_poses(core.poses)[..., 2])
    assert np.array_equal(run.switching.modes[:STEPS], core.modes)


def test_tracking_brings_the_aggregated_swarm_to_the_target(tmp_path):
    target = (1.0, 0.5)
    result = run_graph(GraphConfig(num_robots=N, duration=80.0, strategy='clf_track',
                                   seed=2, target=target, bag_dir=str(tmp_path),
                                   run_name='track'), log_level='warn')
    run = read_run(result.bag_path)
    start = run.poses[0, :, :2].mean(axis=0)
    end = run.poses[-1, :, :2].mean(axis=0)
    assert np.linalg.norm(start - target) > 0.5
    assert np.linalg.norm(end - target) < 0.15
    assert result.final_metrics.kappa == 1.0
    assert np.all(run.metrics.collisions == 0)


def test_realtime_mode_steps_on_the_wall_clock_and_is_recorded(tmp_path):
    import rclpy
    from rclpy.context import Context
    from rclpy.parameter import Parameter
    from swarm_clf_controller.controller_node import ControllerNode
    from swarm_recorder.metrics_node import MetricsNode
    from swarm_ros.executors import make_executor
    from swarm_kinematic_sim.simulator_node import SimulatorNode

    def overrides(**values):
        return [Parameter(k, value=v) for k, v in values.items()]

    ctx = Context()
    rclpy.init(context=ctx)
    wall_start = time.time_ns()
    try:
        metrics = MetricsNode(context=ctx, parameter_overrides=overrides(
            bag_dir=str(tmp_path), run_name='rt'))
        controller = ControllerNode(context=ctx)
        sim = SimulatorNode(context=ctx, parameter_overrides=overrides(
            timing_mode='realtime', duration=1.0, seed=4))
        executor = make_executor(ctx)
        for node in (metrics, controller, sim):
            executor.add_node(node)
        while not sim.done:
            executor.spin_once(timeout_sec=0.05)
        for _ in range(20):
            executor.spin_once(timeout_sec=0.02)
        metrics.close()
        bag = metrics.bag_path
        for node in (metrics, controller, sim):
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
    run = read_run(bag)
    steps = int(round(1.0 / 0.033))
    assert sim.k == steps
    assert run.poses.shape[0] == steps + 1
    # Live poses carry ROS time (here wall time), one period apart, as real localisation
    # would stamp them.
    assert wall_start <= run.pose_stamps_ns[0] <= run.pose_stamps_ns[-1] <= time.time_ns()
    gaps = np.diff(run.pose_stamps_ns)
    assert np.all(gaps > 0) and abs(np.median(gaps) - 33_000_000) < 3_000_000
    # ... and are logged at receive time, as rosbag2 logs: a bag of this wall-clock second.
    meta = yaml.safe_load((Path(bag) / 'metadata.yaml').read_text())
    info = meta['rosbag2_bagfile_information']
    assert wall_start <= info['starting_time']['nanoseconds_since_epoch'] <= time.time_ns()
    assert info['duration']['nanoseconds'] < 10 * 10**9
    assert run.run_info['log_time'] == 'receive_time'
    assert run.run_info['timing'] == 'realtime' and run.run_info['seed'] == 4
    assert controller.decisions >= steps // 2 and len(run.metrics) >= steps // 2
    # The robots moved under the controller's bits.
    assert not np.array_equal(run.poses[0], run.poses[-1])
    assert run.switching.modes.any()


def test_the_recorded_v_follows_the_controllers_strategy_at_runtime(tmp_path):
    import rclpy
    from rclpy.context import Context
    from rclpy.parameter import Parameter
    from swarm_clf_controller.controller_node import ControllerNode
    from swarm_recorder.metrics_node import MetricsNode
    from swarm_core.strategies import decide
    from swarm_kinematic_sim.simulator_node import SimulatorNode
    from swarm_ros.executors import make_executor
    from swarm_bringup.graph import node_parameters

    values = node_parameters(GraphConfig(duration=2.0, seed=5, bag_dir=str(tmp_path),
                                         run_name='switch', start_delay=0.0))
    ctx = Context()
    rclpy.init(context=ctx)
    try:
        nodes = [cls(context=ctx, parameter_overrides=[
                     Parameter(k, value=v) for k, v in values[name].items()])
                 for cls, name in ((MetricsNode, 'metrics_node'),
                                   (ControllerNode, 'controller_node'),
                                   (SimulatorNode, 'simulator_node'))]
        metrics, controller, sim = nodes
        executor = make_executor(ctx)
        for node in nodes:
            executor.add_node(node)
        switched_at = None
        while not (sim.done and metrics.done):
            executor.spin_once(timeout_sec=0.05)
            if switched_at is None and sim.k >= 30:
                result = controller.set_parameters([Parameter('strategy', value='clf')])
                assert result[0].successful
                switched_at = sim.k
        metrics.close()
        for node in nodes:
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
    run = read_run(tmp_path / 'switch')
    strategies = run.metrics.strategy
    assert strategies[0] == 'clf_ca' and strategies[-1] == 'clf'
    first_clf = strategies.index('clf')
    assert switched_at <= first_clf <= switched_at + 2
    assert set(strategies[:first_clf]) == {'clf_ca'} and set(strategies[first_clf:]) == {'clf'}
    # The metrics node recorded the controller's V, whichever law made it.
    np.testing.assert_array_equal(run.metrics.v, run.switching.v)
    np.testing.assert_array_equal(run.metrics.v_dot, run.switching.v_dot)
    params = SwarmParams()
    for k in (first_clf - 1, first_clf, len(strategies) - 1):
        law = decide(strategies[k], run.poses[k], params)
        assert run.metrics.v[k] == law.v
    # clf_ca's V differs from clf's at the same poses: the check above could fail.
    assert decide('clf_ca', run.poses[-1], params).v != run.metrics.v[-1]
    assert run.run_info['strategy'] == 'clf_ca'


@pytest.mark.parametrize('transport', ['batched', 'both'])
def test_each_transport_gives_the_same_run(tmp_path, transport):
    duration = 4.0
    steps = int(round(duration / 0.033))
    result = run_graph(GraphConfig(num_robots=N, duration=duration, seed=7,
                                   transport=transport, bag_dir=str(tmp_path),
                                   run_name=transport))
    run = read_run(result.bag_path)
    assert run.complete and not run.warnings, run.warnings
    counts = Counter(run.topic_counts)
    assert counts['/swarm/poses'] == steps + 1 and counts['/swarm/modes'] == steps + 1
    per_robot = 0 if transport == 'batched' else steps + 1
    for i in range(N):
        assert counts[f'/robot_{i}/pose'] == per_robot
        assert counts[f'/robot_{i}/mode'] == per_robot
    assert counts['/swarm/metrics'] == steps + 1
    assert run.run_info['transport'] == transport
    params = SwarmParams()
    core = rollout(random_poses(N, seed=7, params=params), params, 'clf_ca', steps,
                   observe=transmit_poses)
    assert np.array_equal(run.switching.modes[:steps], core.modes)
    assert np.array_equal(run.poses[:, :, :2], core.poses[:, :, :2])


@pytest.mark.parametrize('links', [
    LinkConfig(pose_delay=2, bit_delay=1, seed=3),
    LinkConfig(pose_loss=0.2, bit_loss=0.3, seed=4),
    LinkConfig(pose_delay=1, bit_delay=2, pose_loss=0.1, compensate=True, seed=5),
])
def test_imperfect_links_in_the_graph_equal_the_cores(tmp_path, links):
    """Delays and losses are a graph feature: the lockstep run equals the core's."""
    duration = 3.0
    steps = int(round(duration / 0.033))
    result = run_graph(GraphConfig(num_robots=N, duration=duration, seed=7, links=links,
                                   transport='batched', bag_dir=str(tmp_path),
                                   run_name='links'))
    run = read_run(result.bag_path)
    assert run.complete and not run.warnings, run.warnings
    params = SwarmParams()
    core = rollout(random_poses(N, seed=7, params=params), params, 'clf_ca', steps,
                   observe=transmit_poses, links=links)
    # The bits the robots applied, and so the poses, equal the core's bit for bit.
    assert np.array_equal(run.switching.modes[:steps], core.modes)
    assert np.array_equal(run.poses[:, :, :2], core.poses[:, :, :2])
    ideal = rollout(random_poses(N, seed=7, params=params), params, 'clf_ca', steps,
                    observe=transmit_poses)
    assert not np.array_equal(core.modes, ideal.modes)  # the links did change the run
