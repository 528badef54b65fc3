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

"""The nodes' shared start-up (SwarmNode) and pose intake (PoseIntake), in-process."""

from __future__ import annotations

from geometry_msgs.msg import Pose, PoseArray, PoseStamped
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from swarm_core.params import SwarmClfError
from swarm_core.pose_sets import Offer
from swarm_ros.cdr import pose_row
from swarm_ros.node_base import SwarmNode
from swarm_ros.pose_intake import PoseIntake
from swarm_ros.ros_params import Spec

SPECS = {
    'num_robots': Spec(3, 'N', 2, 100, read_only=True),
    'robot_prefix': Spec('robot', 'prefix', read_only=True),
    'gain': Spec(1.0, 'a gain', 0.0, 10.0),
}


class GainNode(SwarmNode):
    """A node whose rule across parameters is: gain <= 5."""

    def __init__(self, **kwargs) -> None:
        super().__init__('gain_node', **kwargs)
        self.applied: list[float] = []
        self.take_parameters(SPECS)

    def _apply(self, candidate: dict) -> None:
        if candidate['gain'] > 5.0:
            raise SwarmClfError(f'gain {candidate["gain"]} > 5')
        self.applied = [*getattr(self, 'applied', []), candidate['gain']]


@pytest.fixture
def context():
    """Give a test a context of its own."""
    ctx = Context()
    rclpy.init(context=ctx)
    try:
        yield ctx
    finally:
        rclpy.try_shutdown(context=ctx)


def test_a_swarm_node_takes_validates_and_guards_its_table(context):
    node = GainNode(context=context, parameter_overrides=[Parameter('gain', value=2.0)])
    try:
        assert (node.num_robots, node.prefix, node._values['gain']) == (3, 'robot', 2.0)
        assert node.applied == [2.0]
        refused = node.set_parameters([Parameter('gain', value=7.0)])[0]
        assert not refused.successful and 'gain 7.0 > 5' in refused.reason
        assert node._values['gain'] == 2.0
        assert node.set_parameters([Parameter('gain', value=4.0)])[0].successful
        assert node._values['gain'] == 4.0 and node.applied == [2.0, 4.0]
        assert not node.set_parameters([Parameter('num_robots', value=4)])[0].successful
    finally:
        node.destroy_node()


@pytest.mark.parametrize('override, error', [
    (Parameter('gain', value=6.0), SwarmClfError),
    (Parameter('robot_prefix', value='9bad'), ValueError),
])
def test_a_swarm_node_refuses_to_start_on_a_bad_value(context, override, error):
    with pytest.raises(error):
        GainNode(context=context, parameter_overrides=[override])


class Logged:
    """Stands in for a node: its logger keeps each warning; a clock that stands still."""

    def __init__(self, now_ns: int = 0) -> None:
        self.warnings: list[tuple[str, float]] = []
        self.now_ns = now_ns

    def get_logger(self):
        return self

    def warn(self, text: str, throttle_duration_sec: float = 0.0) -> None:
        self.warnings.append((text, throttle_duration_sec))

    def get_clock(self):
        return self

    def now(self):
        return self

    @property
    def nanoseconds(self) -> int:
        return self.now_ns


VALUES = {'num_robots': 2, 'pose_timeout': 0.2, 'max_stamp_jump': 10.0}


def pose_bytes(stamp_ns: int, x: float, qw: float = 1.0) -> bytes:
    msg = PoseStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 10**9)
    msg.pose.position.x = x
    msg.pose.orientation.w = qw
    return serialize_message(msg)


def frame_bytes(stamp_ns: int, xs: list[float], qw: list[float]) -> bytes:
    msg = PoseArray()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 10**9)
    for x, w in zip(xs, qw):
        pose = Pose()
        pose.position.x = x
        pose.orientation.w = w
        msg.poses.append(pose)
    return serialize_message(msg)


def test_a_malformed_pose_is_rejected_counted_and_said_as_the_node_says_it():
    node = Logged()
    intake = PoseIntake(node, VALUES, pose_row, verb='dropped', throttle_s=5.0)
    assert intake.pose(1, b'\x00\x01') is None
    assert intake.pose(0, pose_bytes(5, 1.0, qw=2.0)) is None  # not a unit quaternion
    assert intake.rejected == 2
    assert [text.split(':')[0] for text, _ in node.warnings] == \
        ['dropped pose of robot 1', 'dropped pose of robot 0']
    assert {throttle for _, throttle in node.warnings} == {5.0}
    stamp, row = intake.pose(0, pose_bytes(5, 1.0))
    assert stamp == 5 and row[0] == 1.0


def test_a_silent_intake_counts_but_says_nothing():
    node = Logged()
    intake = PoseIntake(node, VALUES, pose_row, verb=None)
    assert intake.pose(0, b'') is None and intake.frame(b'') is None
    assert intake.rejected == 2 and node.warnings == []


def test_a_frame_keeps_its_valid_poses_and_may_name_the_others():
    node = Logged()
    intake = PoseIntake(node, VALUES, pose_row, name_bad_robots=True)
    stamp, rows, robots = intake.frame(frame_bytes(7, [0.0, 1.0], [1.0, 0.0]))
    assert stamp == 7 and robots.tolist() == [0] and rows.shape == (1, 6)
    assert intake.rejected == 1
    assert node.warnings[0][0].startswith('rejected the poses of robots [1] in the frame '
                                          'stamped 7 ns')
    quiet = PoseIntake(Logged(), VALUES, pose_row)
    assert quiet.frame(frame_bytes(7, [0.0, 1.0], [1.0, 0.0]))[2].tolist() == [0]
    assert quiet.rejected == 0


def test_poses_go_to_the_join_or_with_decide_on_clock_to_the_latest():
    row = np.array([1.0, 2.0, 0.0, 0.0, 0.0, 1.0])
    joined = PoseIntake(Logged(), VALUES, pose_row)
    assert not joined.clocked
    fate, closed = joined.offer(0, 10, row)
    assert fate is Offer.ACCEPTED and closed == []
    fate, closed = joined.offer(1, 10, row)
    assert [s.stamp_ns for s in closed] == [10]
    node = Logged(now_ns=100)
    clocked = PoseIntake(node, dict(VALUES, decide_on='clock', max_pose_age=0.5), pose_row)
    assert clocked.clocked and clocked.latest.max_ahead_ns == 500_000_000
    assert clocked.offer(0, 90, row) == (Offer.ACCEPTED, [])
    assert clocked.offer(0, 80, row)[0] is Offer.BACKWARDS
    assert clocked.offer(1, 100 + 10**9, row, now_ns=100)[0] is Offer.FUTURE
    assert clocked.latest.stamps_ns.tolist() == [90, -1]
    fates, closed = clocked.offer_frame(np.array([0, 1]), 95, np.stack([row, row]))
    assert fates == [Offer.ACCEPTED, Offer.ACCEPTED] and closed == []
