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

"""Tests of the marker builder and of markers_node (in process, with rclpy)."""

from __future__ import annotations

import itertools
import math
import time

import numpy as np
import pytest
from swarm_clf_controller.markers import build_markers
from swarm_core import style
from swarm_core.params import SwarmClfError, SwarmParams
from visualization_msgs.msg import Marker

PARAMS = SwarmParams()
R = PARAMS.r


def _state(n, seed, spread):
    rng = np.random.default_rng(seed)
    poses = np.column_stack([rng.uniform(-spread, spread, (n, 2)),
                             rng.uniform(-math.pi, math.pi, n)])
    return poses, rng.random(n) < 0.5


def _brute_force_pairs(poses, radius):
    return {(i, j) for i, j in itertools.combinations(range(len(poses)), 2)
            if math.dist(poses[i, :2], poses[j, :2]) < radius}


def _by_ns(array):
    out = {}
    for m in array.markers[1:]:
        out.setdefault(m.ns, []).append(m)
    return out


def _color(m):
    return (m.color.r, m.color.g, m.color.b)


def _line_pairs(marker, poses):
    points = [(p.x, p.y) for p in marker.points]
    assert len(points) % 2 == 0
    index = {tuple(p[:2]): k for k, p in enumerate(poses)}
    return {tuple(sorted((index[a], index[b]))) for a, b in zip(points[::2], points[1::2])}


@pytest.mark.parametrize('n, seed, spread', [(6, 0, 0.2), (12, 1, 0.25), (30, 2, 0.3),
                                             (80, 3, 0.5)])
def test_markers_show_every_robot_where_it_is_coloured_by_its_mode(n, seed, spread):
    poses, modes = _state(n, seed, spread)
    array = build_markers(poses, modes, PARAMS, t=1.5, kappa=0.5, delta_tilde=7.25,
                          eta=12.5, frame_id='map', stamp_ns=1_500_000_000)
    assert array.markers[0].action == Marker.DELETEALL
    ns = _by_ns(array)
    discs, arrows = ns['robots'], ns['headings']
    assert len(discs) == len(arrows) == n
    assert [m.id for m in discs] == list(range(n)) == [m.id for m in arrows]
    mode_rgb = [style.rgba(c)[:3] for c in style.MODE_COLORS]
    for i, (disc, arrow) in enumerate(zip(discs, arrows)):
        assert disc.type == Marker.CYLINDER and arrow.type == Marker.ARROW
        assert (disc.pose.position.x, disc.pose.position.y) == tuple(poses[i, :2])
        assert (arrow.pose.position.x, arrow.pose.position.y) == tuple(poses[i, :2])
        assert disc.scale.x == disc.scale.y == 2 * R
        assert _color(disc) == pytest.approx(mode_rgb[int(modes[i])])
        yaw = 2 * math.atan2(arrow.pose.orientation.z, arrow.pose.orientation.w)
        assert math.remainder(yaw - poses[i, 2], 2 * math.pi) == pytest.approx(0, abs=1e-12)
    for m in array.markers:
        assert m.header.frame_id == 'map'
        assert (m.header.stamp.sec, m.header.stamp.nanosec) == (1, 500_000_000)
        assert m.lifetime.sec == m.lifetime.nanosec == 0
    text = ns['status'][0]
    assert text.type == Marker.TEXT_VIEW_FACING
    assert text.text == 't = 1.50 s   kappa = 0.500   delta~ = 7.25   eta = 12.5 %'
    # Links and red pairs against a brute-force pair search.
    links4, links2 = _brute_force_pairs(poses, 4 * R), _brute_force_pairs(poses, 2 * R)
    got_links = _line_pairs(ns['links'][0], poses) if 'links' in ns else set()
    got_close = _line_pairs(ns['close_pairs'][0], poses) if 'close_pairs' in ns else set()
    assert got_links == links4 - links2
    assert got_close == links2
    assert links4, 'the state should have links'
    if got_close:
        assert _color(ns['close_pairs'][0]) == pytest.approx(
            style.rgba(style.CLOSE_PAIR_COLOR)[:3])
    links, close = style.link_pairs(poses, R)
    assert {tuple(p) for p in links} == links4 - links2
    assert {tuple(p) for p in close} == links2


def test_some_states_have_red_pairs():
    poses = np.array([[0.0, 0.0, 0.0], [1.5 * R, 0.0, 0.0], [4.5 * R, 0.0, 0.0],
                      [20 * R, 0.0, 0.0]])
    ns = _by_ns(build_markers(poses, None, PARAMS))
    assert _line_pairs(ns['close_pairs'][0], poses) == {(0, 1)}
    assert _line_pairs(ns['links'][0], poses) == {(1, 2)}
    grey = style.rgba(style.UNKNOWN_MODE_COLOR)[:3]
    assert all(_color(m) == pytest.approx(grey) for m in ns['robots'])
    assert 'target' not in ns


def test_ids_are_the_robot_indices_and_the_array_is_stable():
    poses, modes = _state(5, 4, 2.0)  # far apart: no links
    a = build_markers(poses, modes, PARAMS, ids=[0, 2, 3, 7, 9], target=(0.5, -0.25))
    b = build_markers(poses + 0.01, ~modes, PARAMS, ids=[0, 2, 3, 7, 9], target=(0.5, -0.25))
    keys = [(m.ns, m.id, m.type) for m in a.markers]
    assert keys == [(m.ns, m.id, m.type) for m in b.markers]
    ns = _by_ns(a)
    assert [m.id for m in ns['robots']] == [0, 2, 3, 7, 9]
    assert 'links' not in ns and 'close_pairs' not in ns
    target = ns['target'][0]
    assert (target.pose.position.x, target.pose.position.y) == (0.5, -0.25)


def test_status_text_shows_missing_values_as_a_dash():
    assert style.status_text(None, math.nan, 3.0, None) == \
        't = - s   kappa = -   delta~ = 3.00   eta = - %'


@pytest.mark.parametrize('poses, modes, match', [
    (np.zeros((3, 2)), None, 'poses shape'),
    (np.array([[0.0, 0.0, math.nan], [1.0, 0.0, 0.0]]), None, 'finite'),
    (np.zeros((3, 3)), np.zeros(2, bool), 'modes shape'),
])
def test_bad_input_is_refused_with_a_clear_error(poses, modes, match):
    with pytest.raises(SwarmClfError, match=match):
        build_markers(poses, modes, PARAMS)


def test_markers_node_publishes_the_markers_of_the_poses_it_receives():
    import rclpy
    from rclpy.context import Context
    from rclpy.parameter import Parameter
    from swarm_clf_controller.markers_node import MarkersNode
    from swarm_interfaces.msg import SwarmMetrics, SwitchingString
    from swarm_ros import topics
    from swarm_ros.executors import make_executor
    from swarm_ros.messages import pose_messages, time_from_ns
    from swarm_ros.qos import DATA_QOS
    from geometry_msgs.msg import PoseStamped
    from visualization_msgs.msg import MarkerArray

    n = 4
    poses = np.array([[0.0, 0.0, 0.3], [0.15, 0.0, -1.0], [0.3, 0.1, 2.0], [1.0, 1.0, 0.0]])
    modes = [True, False, True, False]
    steps = 7  # stamps 0, 33, ..., 198 ms: at 10 Hz the sets at 0, 132 ms are shown
    ctx = Context()
    rclpy.init(context=ctx)
    received = []
    try:
        node = MarkersNode(context=ctx, parameter_overrides=[
            Parameter('num_robots', value=n), Parameter('frame_id', value='map'),
            Parameter('pose_timeout', value=5.0)])
        harness = rclpy.create_node('harness', context=ctx)
        pose_pubs = [harness.create_publisher(PoseStamped, topics.pose_topic(i), DATA_QOS)
                     for i in range(n)]
        string_pub = harness.create_publisher(SwitchingString, topics.SWITCHING_STRING_TOPIC,
                                              DATA_QOS)
        metrics_pub = harness.create_publisher(SwarmMetrics, topics.METRICS_TOPIC, DATA_QOS)
        harness.create_subscription(MarkerArray, topics.MARKERS_TOPIC, received.append, DATA_QOS)
        executor = make_executor(ctx)
        executor.add_node(node)
        executor.add_node(harness)
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and (
                node.count_publishers(topics.pose_topic(n - 1)) < 1
                or harness.count_subscribers(topics.MARKERS_TOPIC) < 1
                or harness.count_publishers(topics.MARKERS_TOPIC) < 1):
            executor.spin_once(timeout_sec=0.05)
        for k in range(steps):
            stamp_ns = k * 33_000_000
            for pub, msg in zip(pose_pubs, pose_messages(poses + [0.01 * k, 0, 0], stamp_ns)):
                pub.publish(msg)
            string = SwitchingString(strategy='clf_ca', modes=modes)
            string.header.stamp = time_from_ns(stamp_ns)
            string_pub.publish(string)
            metrics = SwarmMetrics(num_robots=n, kappa=0.75, delta_tilde=10.0 + k, eta=5.0)
            metrics.header.stamp = time_from_ns(stamp_ns)
            metrics_pub.publish(metrics)
            for _ in range(5):
                executor.spin_once(timeout_sec=0.01)
        while time.monotonic() < deadline and len(received) < 2:
            executor.spin_once(timeout_sec=0.05)
        node.destroy_node()
        harness.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
    assert len(received) == 2
    for array, k in zip(received, (0, 4)):
        ns = _by_ns(array)
        assert array.markers[0].action == Marker.DELETEALL
        assert len(ns['robots']) == n
        shown = poses + [0.01 * k, 0, 0]
        for i, disc in enumerate(ns['robots']):
            assert (disc.pose.position.x, disc.pose.position.y) == tuple(shown[i, :2])
            assert disc.header.frame_id == 'map'
            assert _color(disc) == pytest.approx(
                style.rgba(style.MODE_COLORS[int(modes[i])])[:3])
        assert ns['status'][0].text == style.status_text(k * 0.033, 0.75, 10.0 + k, 5.0)
        assert _line_pairs(ns['links'][0], shown) == {(0, 1), (1, 2)}
        assert ns['robots'][0].header.stamp.nanosec == k * 33_000_000
