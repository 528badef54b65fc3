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

"""Hostile input to the controller, in one process (issue 19, items 1, 2, 3, 9, 10, 11).

A harness node publishes what a plant would, plus what an attacker or a broken clock
would, to a real ControllerNode: a robot whose clock runs ahead, forged frames between
the plant's, two robots forged at once, a backlog of old poses after a stall, and a
frame of a million poses.
"""

from __future__ import annotations

import time

from geometry_msgs.msg import PoseArray, PoseStamped
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from swarm_clf_controller.controller_node import ControllerNode
from swarm_core.initial import random_poses
from swarm_interfaces.msg import ModeFrame, SwitchingString
from swarm_ros.batched import encode_pose_array
from swarm_ros.messages import ns_from_time, pose_messages
from swarm_ros.qos import DATA_QOS

N = 6
PERIOD_NS = 33_000_000


@pytest.fixture
def context():
    ctx = Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


class Plant:
    """Publishes poses per robot and in frames; collects the controller's decisions."""

    def __init__(self, context):
        self.node = rclpy.create_node('hostile_plant', context=context)
        self.robots = [self.node.create_publisher(PoseStamped, f'/robot_{i}/pose', DATA_QOS)
                       for i in range(N)]
        self.frames = self.node.create_publisher(PoseArray, '/swarm/poses', DATA_QOS)
        self.strings: list[SwitchingString] = []
        self.node.create_subscription(SwitchingString, '/swarm/switching_string',
                                      self.strings.append, DATA_QOS)
        self.node.create_subscription(ModeFrame, '/swarm/modes', lambda _m: None, DATA_QOS)
        self.poses = random_poses(N, seed=3)

    def publish(self, stamps_ns, robots=range(N)):
        """Publish robot i's pose stamped stamps_ns[i] (or one stamp for all)."""
        stamps = np.broadcast_to(np.asarray(stamps_ns, dtype=np.int64), (N,))
        for i in robots:
            self.robots[i].publish(pose_messages(self.poses, int(stamps[i]))[i])

    def frame(self, stamp_ns: int, count: int = N):
        poses = self.poses if count == N else np.zeros((count, 3))
        self.frames.publish(encode_pose_array(poses, stamp_ns))

    def stamps(self) -> list[int]:
        return [ns_from_time(s.header.stamp) for s in self.strings]


def make(context, **values):
    return ControllerNode(context=context, parameter_overrides=[
        Parameter(k, value=v) for k, v in values.items()])


def spin_until(executor, condition, timeout=10.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.02)
        if condition():
            return True
    return False


def spin_for(executor, seconds):
    spin_until(executor, lambda: False, timeout=seconds)


def connected(controller, plant, context, batched=False):
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(controller)
    executor.add_node(plant.node)
    pubs = [plant.frames] if batched else plant.robots
    assert spin_until(executor, lambda: all(p.get_subscription_count() >= 1 for p in pubs)
                      and plant.node.count_publishers('/swarm/switching_string') >= 1)
    return executor


def close(*nodes):
    for node in nodes:
        node.destroy_node()


@pytest.mark.parametrize('skew_s', [1.0, 5.0])
def test_one_robots_clock_ahead_costs_only_that_robot_and_is_named(context, capfd, skew_s):
    """Item 1: robot 3's poses stamped 1 s or 5 s ahead, inside max_stamp_jump."""
    controller = make(context, pose_timeout=0.3)
    plant = Plant(context)
    executor = connected(controller, plant, context)
    skew = int(skew_s * 1e9)
    for k in range(20):
        stamps = np.full(N, k * PERIOD_NS)
        stamps[3] += skew
        plant.publish(stamps)
        assert spin_until(executor, lambda k=k: k * PERIOD_NS in plant.stamps(), timeout=5.0)
    decided = plant.strings
    assert plant.stamps() == [k * PERIOD_NS for k in range(20)]
    # Every decision has the five good robots; only robot 3 is stale, with mode 0.
    assert all(s.stale.tolist() == [3] for s in decided)
    assert all(not s.modes[3] and np.isfinite(np.delete(s.g, 3)).all() for s in decided)
    out = capfd.readouterr()
    log = out.out + out.err
    assert 'rejected pose of robot 3' in log and 'robots [3] disagrees' in log
    assert 'runs backwards' not in log
    close(controller, plant.node)


@pytest.mark.parametrize('forged', [10**15 + 10**18, 10**9, -10**15, 'backwards'])
def test_forged_frames_between_the_plants_are_never_decided_on(context, capfd, forged):
    """Item 2: frames +10^15 ns, 1 s after the epoch, -10^6 s, or going backwards."""
    controller = make(context, transport='batched', pose_timeout=0.2)
    plant = Plant(context)
    executor = connected(controller, plant, context, batched=True)
    start = 10**18  # a realtime-like epoch, far from this node's clock: no age limit
    real = []
    for k in range(40):
        real.append(start + k * PERIOD_NS)
        plant.frame(real[-1])
        if k % 2:
            plant.frame(start - k * 10 * PERIOD_NS if forged == 'backwards' else forged)
        assert spin_until(executor, lambda: plant.stamps()[-1:] == real[-1:], timeout=5.0)
    spin_for(executor, 0.3)
    assert plant.stamps() == real and controller.runs == 0
    out = capfd.readouterr()
    log = out.out + out.err
    assert 'held a pose frame' in log and 'new run' not in log
    close(controller, plant.node)


def test_a_single_frame_back_in_time_makes_no_decision_and_no_new_run(context):
    controller = make(context, transport='batched', pose_timeout=0.2)
    plant = Plant(context)
    executor = connected(controller, plant, context, batched=True)
    for k in range(5):
        plant.frame(k * PERIOD_NS)
        assert spin_until(executor, lambda k=k: len(plant.strings) == k + 1)
    spin_for(executor, 0.5)          # the plant goes silent: still one frame is no run
    plant.frame(-10**15)
    spin_for(executor, 0.5)
    assert len(plant.strings) == 5 and controller.runs == 0
    close(controller, plant.node)


def test_two_robots_forged_at_once_neither_stall_nor_split_the_run(context):
    """Item 2: per-robot stamps forged on two robots at once, ahead and then back."""
    controller = make(context, pose_timeout=0.3)
    plant = Plant(context)
    executor = connected(controller, plant, context)
    for k in range(30):
        plant.publish(k * PERIOD_NS)
        if k in (5, 6, 7):       # robots 3 and 4 forged 5 s ahead, together
            plant.publish(k * PERIOD_NS + 5 * 10**9, robots=[3, 4])
        if k in (20, 21):        # and back to step 0, together
            plant.publish(0, robots=[3, 4])
        assert spin_until(executor, lambda k=k: k * PERIOD_NS in plant.stamps(), timeout=5.0)
    assert plant.stamps() == [k * PERIOD_NS for k in range(30)]
    assert all(s.stale.tolist() == [] for s in plant.strings)
    assert controller.runs == 0
    close(controller, plant.node)


def test_a_restarted_plant_is_a_new_run_once_its_frames_agree(context):
    """A lockstep restart: step 0 again, published every resend_period."""
    controller = make(context, transport='batched', pose_timeout=0.3)
    plant = Plant(context)
    executor = connected(controller, plant, context, batched=True)
    for k in range(10):
        plant.frame(k * PERIOD_NS)
        assert spin_until(executor, lambda k=k: len(plant.strings) == k + 1)
    spin_for(executor, 0.4)
    for _ in range(3):
        plant.frame(0)
        spin_for(executor, 0.1)
    assert spin_until(executor, lambda: controller.runs == 1)
    assert plant.stamps()[-1] == 0 and len(plant.strings) == 11
    close(controller, plant.node)


def now_ns(node) -> int:
    return node.get_clock().now().nanoseconds


@pytest.mark.parametrize('transport', ['per_robot', 'batched'])
def test_a_backlog_of_old_poses_is_dropped_not_decided_on(context, capfd, transport):
    """Items 3 and 11: after a stall, sets older than max_pose_age are never decided on."""
    batched = transport == 'batched'
    controller = make(context, transport=transport, pose_timeout=0.2, max_pose_age=0.2)
    plant = Plant(context)
    executor = connected(controller, plant, context, batched=batched)

    def send(stamp):
        plant.frame(stamp) if batched else plant.publish(stamp)

    # Realtime: the plant stamps with its ROS time, which is the controller's, every T.
    for _ in range(5):
        stamp = now_ns(plant.node)
        send(stamp)
        spin_for(executor, PERIOD_NS * 1e-9)
    assert spin_until(executor, lambda s=stamp: s in plant.stamps())
    # The controller does not run for a second (a stall) while the plant goes on.
    backlog = []
    for _ in range(30):
        backlog.append(now_ns(plant.node))
        send(backlog[-1])
        time.sleep(PERIOD_NS * 1e-9)
    resumed = now_ns(plant.node)
    spin_for(executor, 0.5)
    decided = sorted(set(backlog) & set(plant.stamps()))
    # Nothing older than max_pose_age at decision time (which is after `resumed`).
    assert decided and all(resumed - stamp < 0.2e9 for stamp in decided)
    assert controller.dropped >= 20
    assert decided == backlog[-1:]   # the newest only
    # The plant goes on: fresh poses are decided on again.
    fresh = []
    for _ in range(10):
        fresh.append(now_ns(plant.node))
        send(fresh[-1])
        spin_for(executor, PERIOD_NS * 1e-9)
    assert spin_until(executor, lambda: fresh[-1] in plant.stamps())
    out = capfd.readouterr()
    log = out.out + out.err
    assert log.count('behind: dropping') == 1 and log.count('caught up: dropped') == 1
    close(controller, plant.node)


def test_only_the_newest_of_queued_frames_is_decided_on(context):
    """Item 11: a controller that fell behind decides on the newest frame, not each."""
    controller = make(context, transport='batched', pose_timeout=5.0)
    plant = Plant(context)
    executor = connected(controller, plant, context, batched=True)
    plant.frame(0)
    assert spin_until(executor, lambda: len(plant.strings) == 1)
    for k in range(1, 21):
        plant.frame(k * PERIOD_NS)
    time.sleep(0.5)              # queued while the controller does not run
    spin_for(executor, 0.5)
    assert plant.stamps() == [0, 20 * PERIOD_NS] and controller.dropped == 19
    close(controller, plant.node)


def test_an_oversized_frame_is_refused_from_its_header(context, capfd):
    """Item 9: a frame of 10^6 poses (56 MB) between the plant's."""
    controller = make(context, transport='batched')
    plant = Plant(context)
    executor = connected(controller, plant, context, batched=True)
    plant.frame(0)
    assert spin_until(executor, lambda: len(plant.strings) == 1)
    plant.frame(PERIOD_NS // 2, count=10**6)
    plant.frame(PERIOD_NS)
    assert spin_until(executor, lambda: len(plant.strings) == 2)
    assert plant.stamps() == [0, PERIOD_NS]
    out = capfd.readouterr()
    assert 'a PoseArray of 1000000 poses: this graph has num_robots = 6' in out.out + out.err
    close(controller, plant.node)


def test_decide_on_clock_a_robots_clock_ahead_is_refused_and_named(context, capfd):
    """Item 1, decide_on clock: a pose stamped 1 s ahead never holds its slot as fresh."""
    controller = make(context, decide_on='clock', max_pose_age=0.2)
    plant = Plant(context)
    executor = connected(controller, plant, context)
    for _ in range(15):
        stamps = np.full(N, now_ns(plant.node))
        stamps[3] += 10**9
        plant.publish(stamps)
        spin_for(executor, PERIOD_NS * 1e-9)
    late = plant.strings[-5:]
    assert len(late) == 5 and all(s.stale.tolist() == [3] for s in late)
    out = capfd.readouterr()
    assert 'the clock of robot 3 disagrees' in out.out + out.err
    close(controller, plant.node)
