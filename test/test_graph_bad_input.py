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

"""Bad input to the nodes: parameters, malformed poses, unknown and missing robots."""

from __future__ import annotations

import math
import time

from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.exceptions import InvalidParameterValueException
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from std_msgs.msg import Bool
from swarm_clf_controller.controller_node import ControllerNode
from swarm_core.initial import random_poses
from swarm_core.params import SwarmClfError
from swarm_interfaces.msg import SwitchingString
from swarm_kinematic_sim.simulator_node import SimulatorNode
from swarm_recorder.metrics_node import MetricsNode
from swarm_ros.messages import pose_messages
from swarm_ros.qos import DATA_QOS

N = 6
PERIOD_NS = 33_000_000


@pytest.fixture
def context():
    ctx = Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def make(cls, context, **values):
    return cls(context=context,
               parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])


@pytest.mark.parametrize('cls', [SimulatorNode, ControllerNode, MetricsNode])
def test_out_of_range_parameter_stops_the_node_naming_it(context, cls):
    with pytest.raises(InvalidParameterValueException, match=r'\(-0\.5\).*\br\b'):
        make(cls, context, r=-0.5, record=False) if cls is MetricsNode else \
            make(cls, context, r=-0.5)


@pytest.mark.parametrize('cls', [SimulatorNode, ControllerNode])
def test_inconsistent_parameters_are_refused_with_the_allowed_range(context, cls):
    with pytest.raises(SwarmClfError, match=r'd_min=0\.2: allowed 2\*r=0\.11 <= d_min < d_bar'):
        make(cls, context, d_min=0.2)


def test_unknown_strategy_is_refused(context):
    with pytest.raises(SwarmClfError, match=r"strategy='bogus'.*clf_ca"):
        make(ControllerNode, context, strategy='bogus')


def test_initial_poses_of_the_wrong_length_are_refused(context):
    with pytest.raises(SwarmClfError, match=r'initial_poses has 4 values: need 3 \* num_robots'):
        make(SimulatorNode, context, initial_poses=[0.0, 0.0, 0.0, 1.0])
    with pytest.raises(SwarmClfError, match='poses'):
        make(SimulatorNode, context, num_robots=2,
             initial_poses=[0.0, 0.0, 0.0, 1.0, math.nan, 0.0])


def test_bad_runtime_change_is_refused_with_a_reason_and_a_good_one_taken(context):
    node = make(ControllerNode, context)
    result, = node.set_parameters([Parameter('d_min', value=0.5)])
    assert not result.successful and 'd_min=0.5' in result.reason
    result, = node.set_parameters([Parameter('strategy', value='bogus')])
    assert not result.successful and 'bogus' in result.reason
    result, = node.set_parameters([Parameter('num_robots', value=3)])
    assert not result.successful
    assert node.params.d_min == pytest.approx(2.1 * 0.055) and node.strategy == 'clf_ca'
    result = node.set_parameters_atomically([Parameter('strategy', value='clf_track'),
                                             Parameter('target_x', value=1.0)])
    assert result.successful
    assert node.strategy == 'clf_track' and node.target.tolist() == [1.0, 0.0]
    node.destroy_node()


class Harness:
    """Publishes poses as a simulator would, plus rogue ones; collects decisions."""

    def __init__(self, context):
        self.node = rclpy.create_node('harness', context=context)
        self.pubs = {i: self.node.create_publisher(PoseStamped, f'/robot_{i}/pose', DATA_QOS)
                     for i in range(N + 4)}
        self.strings: list[SwitchingString] = []
        self.bits = {i: [] for i in range(N)}
        self.node.create_subscription(SwitchingString, '/swarm/switching_string',
                                      self.strings.append, DATA_QOS)
        for i in range(N):
            self.node.create_subscription(
                Bool, f'/robot_{i}/mode', lambda m, i=i: self.bits[i].append(m.data), DATA_QOS)
        self.poses = random_poses(N, seed=3)

    def publish(self, k: int, robots=range(N)):
        msgs = pose_messages(self.poses, k * PERIOD_NS)
        for i in robots:
            self.pubs[i].publish(msgs[i])

    def publish_raw(self, i: int, k: int, **fields):
        msg = pose_messages(self.poses, k * PERIOD_NS)[i % N]
        for name, value in fields.items():
            obj, attr = name.split('.')
            setattr(getattr(msg.pose, obj), attr, value)
        self.pubs[i].publish(msg)


def spin_until(executor, condition, timeout=10.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.02)
        if condition():
            return True
    return False


def connected(controller, harness, context):
    """Return an executor spinning both, once the harness's pose topics are matched."""
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(controller)
    executor.add_node(harness.node)
    assert spin_until(executor, lambda: all(
        p.get_subscription_count() >= 1 for p in list(harness.pubs.values())[:N]))
    return executor


def test_controller_survives_rogue_input_and_a_silent_robot(context):
    controller = make(ControllerNode, context, pose_timeout=0.3)
    harness = Harness(context)
    executor = connected(controller, harness, context)

    harness.publish(0)
    assert spin_until(executor, lambda: len(harness.strings) == 1)
    assert harness.strings[0].stale.tolist() == []

    # Malformed poses: NaN, inf, a non-unit quaternion, a stamp running backwards.
    harness.publish_raw(2, 1, **{'position.x': math.nan})
    harness.publish_raw(3, 1, **{'position.y': math.inf})
    harness.publish_raw(1, 1, **{'orientation.w': 2.0})
    harness.publish(1, robots=[0])
    # A robot the controller does not know.
    harness.publish_raw(N + 2, 1)
    assert spin_until(executor, lambda: controller.rejected >= 3)
    harness.publish(1, robots=[1, 2, 3, 4, 5])
    assert spin_until(executor, lambda: len(harness.strings) == 2)
    assert harness.strings[1].stale.tolist() == []
    assert np.isfinite(harness.strings[1].g).all()
    harness.publish_raw(0, 0)                       # backwards for robot 0
    assert spin_until(executor, lambda: controller.rejected >= 4)
    assert spin_until(executor, lambda: f'/robot_{N + 2}/pose' in
                      controller.unknown_robot_topics, timeout=5.0)

    # Robot 4 goes silent: after the time-out it gets mode 0, the others go on.
    for k in range(2, 6):
        harness.publish(k, robots=[0, 1, 2, 3, 5])
        assert spin_until(executor, lambda k=k: len(harness.strings) == k + 1, timeout=5.0)
    late = harness.strings[2:]
    assert all(s.stale.tolist() == [4] for s in late)
    assert all(not s.modes[4] and math.isnan(s.g[4]) for s in late)
    assert all(np.isfinite(np.delete(s.g, 4)).all() for s in late)
    assert spin_until(executor, lambda: len(harness.bits[4]) == 6)
    assert harness.bits[4][2:] == [False] * 4
    # And it rejoins.
    harness.publish(6)
    assert spin_until(executor, lambda: len(harness.strings) == 7)
    assert harness.strings[6].stale.tolist() == []
    controller.destroy_node()
    harness.node.destroy_node()


def test_simulator_refuses_overlapping_initial_poses_and_model_changes(context):
    with pytest.raises(SwarmClfError, match=r'robots 0 and 1 0\.05 m apart: their bodies overlap'):
        make(SimulatorNode, context, num_robots=2, initial_poses=[0.0, 0.0, 0.0, 0.05, 0.0, 0.0])
    node = make(SimulatorNode, context, num_robots=2,
                initial_poses=[0.0, 0.0, 0.0, 0.5, 0.0, 0.0])
    # The robot model is fixed once the simulation runs (stamps and timers use T).
    for name, value in (('T', 0.05), ('r', 0.06), ('integrator', 'euler')):
        result, = node.set_parameters([Parameter(name, value=value)])
        assert not result.successful and 'read-only' in result.reason
    assert node.params.T == 0.033 and node.period_ns == 33_000_000
    node.destroy_node()


def test_a_pose_from_the_future_does_not_stall_the_controller(context):
    controller = make(ControllerNode, context, pose_timeout=0.3)
    harness = Harness(context)
    executor = connected(controller, harness, context)
    harness.publish(0)
    assert spin_until(executor, lambda: len(harness.strings) == 1)
    far = 10**9  # steps: about a year ahead
    harness.publish(far, robots=[0])
    assert spin_until(executor, lambda: controller.rejected == 1)
    for k in range(1, 4):
        harness.publish(k)
        assert spin_until(executor, lambda k=k: len(harness.strings) == k + 1)
        assert harness.strings[k].stale.tolist() == []
    controller.destroy_node()
    harness.node.destroy_node()


def test_metrics_node_survives_rogue_switching_strings(context, tmp_path):
    from swarm_interfaces.msg import SwarmMetrics
    from swarm_ros.messages import time_from_ns
    metrics = make(MetricsNode, context, bag_dir=str(tmp_path), run_name='rogue')
    harness = Harness(context)
    got: list = []
    harness.node.create_subscription(SwarmMetrics, '/swarm/metrics', got.append, DATA_QOS)
    strings = harness.node.create_publisher(SwitchingString, '/swarm/switching_string',
                                            DATA_QOS)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(metrics)
    executor.add_node(harness.node)
    assert spin_until(executor, lambda: strings.get_subscription_count() >= 1)

    def decide(k, n_bits=N):
        msg = SwitchingString(modes=[False] * n_bits, g=[0.0] * n_bits)
        msg.header.stamp = time_from_ns(k * PERIOD_NS)
        strings.publish(msg)

    harness.publish(0)
    decide(0)
    assert spin_until(executor, lambda: len(got) == 1)
    decide(10**9)            # from the future
    decide(1, n_bits=3)      # of the wrong length
    spin_until(executor, lambda: False, timeout=0.6)  # past pose_timeout: nothing taken
    for k in range(1, 4):
        harness.publish(k)
        decide(k)
        assert spin_until(executor, lambda k=k: len(got) == k + 1)
    assert [m.header.stamp.nanosec for m in got] == [k * PERIOD_NS for k in range(4)]
    assert all(m.num_robots == N and math.isfinite(m.delta) for m in got)
    metrics.close()
    metrics.destroy_node()
    harness.node.destroy_node()


@pytest.mark.parametrize('timeout,kept', [(5.0, True), (0.0, False)])
def test_a_silent_robot_stays_an_obstacle_until_dropped(context, timeout, kept):
    # Robot 5 would back straight into where robot 4 last was, towards the others.
    controller = make(ControllerNode, context, pose_timeout=0.3,
                      stale_obstacle_timeout=timeout)
    harness = Harness(context)
    harness.poses = np.array([[1.0, 0.0, 0.3], [1.2, 0.1, 1.0], [1.1, -0.2, 2.0],
                              [1.3, -0.1, -1.0], [0.0, 0.0, 0.0], [-0.1355, 0.0, math.pi]])
    executor = connected(controller, harness, context)
    harness.publish(0)
    assert spin_until(executor, lambda: len(harness.strings) == 1)
    first = harness.strings[0]
    assert first.g[5] > 0 and not first.modes[5]  # robot 4, present, repels it
    for k in range(1, 4):
        harness.publish(k, robots=[0, 1, 2, 3, 5])
        assert spin_until(executor, lambda k=k: len(harness.strings) == k + 1, timeout=5.0)
    late = harness.strings[-1]
    assert late.stale.tolist() == [4] and late.g[5] < 0
    assert bool(late.modes[5]) is not kept
    assert (late.demoted.tolist() == [5]) is kept
    controller.destroy_node()
    harness.node.destroy_node()


def test_a_change_of_law_with_a_pair_below_d_min_says_what_keeps_it_apart(context, capfd):
    # After sa, two robots are 2.05 r apart, inside d_min: switching to clf_ca warns that
    # the shield holds them, switching to the unshielded plain law that nothing does.
    controller = make(ControllerNode, context, strategy='sa')
    harness = Harness(context)
    harness.poses = random_poses(N, seed=3)
    harness.poses[1, :2] = harness.poses[0, :2] + [2.05 * 0.055, 0.0]
    executor = connected(controller, harness, context)
    harness.publish(0)
    assert spin_until(executor, lambda: len(harness.strings) == 1)
    capfd.readouterr()
    assert controller.set_parameters([Parameter('strategy', value='clf_ca')])[0].successful
    out = capfd.readouterr()
    text = out.out + out.err
    assert 'robots 0 and 1' in text and 'below d_min' in text and 'shield' in text
    assert controller.set_parameters([Parameter('strategy', value='clf')])[0].successful
    out = capfd.readouterr()
    assert 'no shield is active' in out.out + out.err
    # A change that leaves the law as it is says nothing.
    assert controller.set_parameters([Parameter('target_x', value=0.5)])[0].successful
    out = capfd.readouterr()
    assert 'below d_min' not in out.out + out.err
    controller.destroy_node()
    harness.node.destroy_node()


def test_the_recorder_ignores_the_simulator_info_of_another_graph(context, tmp_path):
    import json as json_module
    from std_msgs.msg import String
    from swarm_analysis.run_data import read_run
    from swarm_ros.messages import time_from_ns
    from swarm_ros.qos import INFO_QOS
    metrics = make(MetricsNode, context, bag_dir=str(tmp_path), run_name='mixed')
    harness = Harness(context)
    info = harness.node.create_publisher(String, '/swarm/simulator_info', INFO_QOS)
    strings = harness.node.create_publisher(SwitchingString, '/swarm/switching_string',
                                            DATA_QOS)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(metrics)
    executor.add_node(harness.node)
    assert spin_until(executor, lambda: info.get_subscription_count() >= 1
                      and strings.get_subscription_count() >= 1)
    # This graph's simulator talks, then another graph's (9 robots) on the same domain.
    info.publish(String(data=json_module.dumps({'num_robots': N, 'seed': 5,
                                                'timing': 'lockstep'})))
    spin_until(executor, lambda: False, timeout=0.3)
    info.publish(String(data=json_module.dumps({'num_robots': 9, 'seed': 77,
                                                'timing': 'realtime'})))
    spin_until(executor, lambda: False, timeout=0.3)
    for k in range(3):
        harness.publish(k)
        msg = SwitchingString(strategy='clf_ca', modes=[False] * N, g=[0.0] * N)
        msg.header.stamp = time_from_ns(k * PERIOD_NS)
        strings.publish(msg)
    assert spin_until(executor, lambda: metrics.metrics_count == 3)
    metrics.close()
    metrics.destroy_node()
    harness.node.destroy_node()
    run = read_run(tmp_path / 'mixed')
    assert run.run_info['seed'] == 5 and run.run_info['num_robots'] == N
    assert run.run_info['timing'] == 'lockstep' and run.run_info['log_time'] == 'header_stamp'
