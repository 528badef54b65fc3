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

"""Tests of the replay: the pure schedule, the node in-process, and its entry point."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path
import queue
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from swarm_analysis.bag_metadata import RUN_INFO_TOPIC
from swarm_analysis.bag_reader import iter_raw_messages, RawMessage
from swarm_analysis.synthetic import shared_typestore, T_NS, write_run
from swarm_recorder import replay_node, replay_schedule, specs
from swarm_recorder.replay_schedule import (build_schedule, Player, ReplayError,
                                            select_topics)
from swarm_ros import topics, wiring
from swarm_ros.qos import CLOCK_QOS, DATA_QOS, INFO_QOS


def _msgs(times_ns, topic='/a'):
    return [RawMessage(topic, 'std_msgs/msg/Bool', t, bytes([i % 256]))
            for i, t in enumerate(times_ns)]


# -- pure: topic selection --------------------------------------------------------------

AVAILABLE = [RUN_INFO_TOPIC, '/robot_0/pose', '/robot_1/pose', '/robot_0/mode',
             '/robot_10/pose_raw', '/swarm/metrics']


def test_default_selection_is_everything_but_run_info():
    assert select_topics(AVAILABLE) == AVAILABLE[1:]


def test_selection_by_names_and_full_match_regex():
    assert select_topics(AVAILABLE, regex=r'/robot_[0-9]+/pose') == \
        ['/robot_0/pose', '/robot_1/pose']  # not /robot_10/pose_raw
    assert select_topics(AVAILABLE, names=['/swarm/metrics'], regex=r'/robot_1/.*') == \
        ['/robot_1/pose', '/swarm/metrics']
    assert select_topics(AVAILABLE, names=[RUN_INFO_TOPIC]) == [RUN_INFO_TOPIC]


def test_selection_errors_name_the_problem():
    with pytest.raises(ReplayError, match=r'not in the bag: /nope'):
        select_topics(AVAILABLE, names=['/nope'])
    with pytest.raises(ReplayError, match=r'invalid topic_regex'):
        select_topics(AVAILABLE, regex='(')
    with pytest.raises(ReplayError, match=r'no topic selected'):
        select_topics(AVAILABLE, regex='/clock')


# -- pure: schedule and player ----------------------------------------------------------


def test_schedule_offsets_follow_log_times_and_rate():
    times = [5_000_000_000 + k * T_NS for k in (0, 1, 1, 3, 7)]
    msgs = _msgs(times)
    sched = build_schedule(msgs[::-1], rate=2.0)  # any input order
    assert [m.t_ns for m in sched.messages] == sorted(times)
    np.testing.assert_allclose(sched.offsets, np.array([0, 1, 1, 3, 7]) * T_NS * 1e-9 / 2)
    # one pass: the last offset plus the median positive gap (2 T / 2)
    assert sched.period == pytest.approx((7 + 2) * T_NS * 1e-9 / 2)
    # equal times keep their input order (stable): the reversed input put msg 2 first
    assert [m.data for m in sched.messages][1:3] == [msgs[2].data, msgs[1].data]


def test_schedule_start_offset_counts_from_the_bag_start():
    msgs = _msgs([k * 10**9 for k in range(6)])
    sched = build_schedule(msgs, start_offset=2.5)
    assert [m.t_ns for m in sched.messages] == [3 * 10**9, 4 * 10**9, 5 * 10**9]
    np.testing.assert_allclose(sched.offsets, [0.5, 1.5, 2.5])
    # the bag started earlier than the selected topic: the offset counts from there
    sched = build_schedule(msgs[2:], start_offset=2.5, bag_start_ns=0)
    np.testing.assert_allclose(sched.offsets, [0.5, 1.5, 2.5])
    with pytest.raises(ReplayError, match='past the end'):
        build_schedule(msgs, start_offset=6.0)


@pytest.mark.parametrize('rate', [0.0, -1.0, float('nan'), float('inf'), 1e6])
def test_schedule_refuses_bad_rates(rate):
    with pytest.raises(ReplayError, match='invalid rate'):
        build_schedule(_msgs([0, 1]), rate=rate)


def test_schedule_refuses_bad_offsets_and_empty_input():
    with pytest.raises(ReplayError, match='invalid start_offset'):
        build_schedule(_msgs([0, 1]), start_offset=-0.1)
    with pytest.raises(ReplayError, match='no message'):
        build_schedule([])


def test_player_hands_out_messages_when_due():
    msgs = _msgs([0, 10**8, 10**8, 5 * 10**8])
    player = Player(build_schedule(msgs))
    assert player.next_time() == 0.0
    assert player.due(-1.0) == []
    assert player.due(0.0) == msgs[:1]
    assert player.due(0.09) == []
    assert player.next_time() == pytest.approx(0.1)
    assert player.due(0.2) == msgs[1:3]
    assert not player.finished
    assert player.due(10.0) == msgs[3:]
    assert player.finished and player.next_time() is None and player.published == 4
    assert player.due(20.0) == []


def test_player_loops_with_the_pass_period():
    msgs = _msgs([0, 10**8, 3 * 10**8])
    sched = build_schedule(msgs)
    assert sched.period == pytest.approx(0.3 + 0.15)  # last offset + median gap
    player = Player(sched, loop=True)
    assert player.due(0.35) == msgs
    assert player.next_time() == pytest.approx(0.45)  # next pass starts after one period
    assert player.due(0.4501) == msgs[:1]
    assert player.due(0.95) == msgs[1:] + msgs[:1]  # end of pass 2, start of pass 3
    assert player.passes == 2 and not player.finished


def test_a_single_message_loop_does_not_spin():
    player = Player(build_schedule(_msgs([7])), loop=True)
    assert len(player.due(0.0105)) == 11  # one per millisecond at most


def test_the_schedule_module_loads_no_ros():
    code = ('import sys, swarm_recorder.replay_schedule; '
            'print(sorted(m for m in sys.modules if m.split(".")[0] == "rclpy" '
            'or m.split(".")[0].endswith(("_msgs", "_interfaces"))))')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=60, check=True).stdout
    assert out.strip() == '[]'


def test_the_schedule_rate_limit_is_the_parameter_range():
    spec = specs.node_specs('replay_node')['rate']
    assert replay_schedule.MAX_RATE == specs.MAX_REPLAY_RATE == spec.high
    build_schedule(_msgs([0, 1]), rate=spec.low)
    build_schedule(_msgs([0, 1]), rate=spec.high)


def test_message_classes_and_qos():
    from geometry_msgs.msg import PoseStamped
    from swarm_interfaces.msg import SwarmMetrics
    assert replay_node.message_class('geometry_msgs/msg/PoseStamped') is PoseStamped
    assert replay_node.message_class(topics.METRICS_TYPE) is SwarmMetrics
    with pytest.raises(ReplayError, match='malformed'):
        replay_node.message_class('geometry_msgs/PoseStamped')
    with pytest.raises(ReplayError, match='not installed'):
        replay_node.message_class('nope_msgs/msg/Nope')
    assert replay_node.qos_for_topic(topics.qualify(topics.SIMULATOR_INFO_TOPIC)) is INFO_QOS
    assert replay_node.qos_for_topic('/lab1/swarm/simulator_info') is INFO_QOS
    assert replay_node.qos_for_topic(topics.CLOCK_TOPIC) is CLOCK_QOS
    assert replay_node.qos_for_topic(topics.qualify(topics.pose_topic(3))) is DATA_QOS


# -- in-process replay ------------------------------------------------------------------


@pytest.fixture
def context():
    ctx = Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def _record(node, topics_types):
    got = defaultdict(list)
    for topic, msgtype in topics_types.items():
        def callback(data, topic=topic):
            got[topic].append(bytes(data))
        node.create_subscription(replay_node.message_class(msgtype), topic, callback,
                                 replay_node.qos_for_topic(topic), raw=True)
    return got


def _spin_until(executor, condition, timeout=20.0):
    deadline = time.monotonic() + timeout
    while not condition() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.02)
    return condition()


def test_replayed_bytes_equal_the_bags_in_order(tmp_path, context):
    run = write_run(tmp_path / 'run', n=2, steps=8, use_core=False)
    messages, _ = iter_raw_messages(run.path)
    wanted = {m.topic: m.msgtype for m in messages
              if m.topic not in (RUN_INFO_TOPIC, topics.CLOCK_TOPIC)}
    expected = defaultdict(list)
    for m in messages:
        if m.topic in wanted:
            expected[m.topic].append(m.data)
    listener = Node('listener', context=context)
    got = _record(listener, wanted)
    node = replay_node.ReplayNode(context=context, parameter_overrides=[
        Parameter('bag', value=str(run.path)), Parameter('rate', value=4.0),
        Parameter('topics', value=sorted(wanted)),
        Parameter('wait_for_subscribers', value=1)])
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(listener)
    try:
        total = sum(len(v) for v in expected.values())
        assert _spin_until(executor, lambda: sum(len(v) for v in got.values()) >= total)
        assert _spin_until(executor, lambda: node.done)
        assert node.finished.result() == node.published == total
        assert dict(got) == dict(expected)  # the very bytes, in order, per topic
    finally:
        executor.shutdown()
        node.destroy_node()
        listener.destroy_node()


def test_regex_and_offset_select_what_is_replayed(tmp_path, context):
    run = write_run(tmp_path / 'run', n=3, steps=10, use_core=False)
    listener = Node('listener', context=context)
    got = _record(listener,
                  {topics.qualify(topics.pose_topic(i)): topics.POSE_TYPE for i in range(3)})
    got.update(_record(listener, {topics.qualify(topics.METRICS_TOPIC): topics.METRICS_TYPE}))
    node = replay_node.ReplayNode(context=context, parameter_overrides=[
        Parameter('bag', value=str(run.path)), Parameter('rate', value=10.0),
        Parameter('topic_regex', value=r'/robot_[0-9]+/pose'),
        Parameter('start_offset', value=5.5 * T_NS * 1e-9),
        Parameter('wait_for_subscribers', value=1)])
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(listener)
    try:
        assert _spin_until(executor, node.finished.done)
        assert _spin_until(executor, lambda: sum(len(v) for v in got.values()) >= 12)
        executor.spin_once(timeout_sec=0.05)
        by_topic = _by_topic_of(run.messages)
        for i in range(3):
            name = topics.qualify(topics.pose_topic(i))
            assert got[name] == by_topic[name][6:]
        assert got[topics.qualify(topics.METRICS_TOPIC)] == []
    finally:
        executor.shutdown()
        node.destroy_node()
        listener.destroy_node()


def _graph_message_count(path):
    """Return the number of messages of a bag that a default replay publishes."""
    messages, _ = iter_raw_messages(path)
    assert any(m.topic == RUN_INFO_TOPIC for m in messages)
    return sum(m.topic != RUN_INFO_TOPIC for m in messages)


def test_the_node_is_done_a_drain_time_after_the_last_message(tmp_path, context):
    run = write_run(tmp_path / 'run', n=2, steps=4, use_core=False)
    node = replay_node.ReplayNode(context=context, parameter_overrides=[
        Parameter('bag', value=str(run.path)), Parameter('rate', value=20.0)])
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        assert not node.done
        assert _spin_until(executor, node.finished.done, timeout=10.0)
        finished_at = time.monotonic()
        assert not node.done  # subscribers still get their time to take the last ones
        assert node.published == len(node.schedule) == _graph_message_count(run.path)
        assert _spin_until(executor, lambda: node.done, timeout=10.0)
        waited = time.monotonic() - finished_at
        assert replay_node.DRAIN_S - 0.05 <= waited < replay_node.DRAIN_S + 1.0
    finally:
        executor.shutdown()
        node.destroy_node()


def test_a_looping_node_is_never_done(tmp_path, context):
    run = write_run(tmp_path / 'run', n=2, steps=3, use_core=False)
    node = replay_node.ReplayNode(context=context, parameter_overrides=[
        Parameter('bag', value=str(run.path)), Parameter('rate', value=50.0),
        Parameter('loop', value=True)])
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        assert _spin_until(executor, lambda: node.player.passes >= 3, timeout=10.0)
        deadline = time.monotonic() + replay_node.DRAIN_S + 0.2
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.02)
        assert not node.done and not node.finished.done()
        assert node.published >= 3 * len(node.schedule)
    finally:
        executor.shutdown()
        node.destroy_node()


def _by_topic_of(messages):
    out = defaultdict(list)
    for topic, _t, data in messages:
        out[topic].append(bytes(data))
    return out


def test_bad_parameters_are_refused(tmp_path, context):
    run = write_run(tmp_path / 'run', n=2, steps=3, use_core=False)
    with pytest.raises(rclpy.exceptions.InvalidParameterValueException):
        replay_node.ReplayNode(context=context, parameter_overrides=[
            Parameter('bag', value=str(run.path)), Parameter('rate', value=0.0)])
    with pytest.raises(ReplayError, match='parameter bag is empty'):
        replay_node.ReplayNode(context=context)
    with pytest.raises(ReplayError, match='not in the bag'):
        replay_node.ReplayNode(context=context, parameter_overrides=[
            Parameter('bag', value=str(run.path)), Parameter('topics', value=['/x'])])


# -- the entry point --------------------------------------------------------------------


@pytest.fixture
def keep_signal_handlers():
    """Restore the SIGINT/SIGTERM handlers that an in-process main() replaces."""
    saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    yield
    for signum, handler in saved.items():
        signal.signal(signum, handler)


def test_main_help_lists_every_parameter(capsys):
    assert replay_node.main(['replay_node', '--help']) == 0
    out = capsys.readouterr().out
    assert out.startswith('usage: ros2 run swarm_recorder replay_node [--ros-args')
    assert 'publish a recorded bag back onto the graph' in out
    for name, spec in specs.node_specs('replay_node').items():
        assert f'\n  {name} = ' in out and spec.description in out
    assert 'rate = 1.0 range [0.001, 1000] (read-only)' in out


@pytest.mark.parametrize('params, reason', [
    (None, 'parameter bag is empty'),
    ({'bag': '{tmp}/missing'}, 'no such bag (the path does not exist)'),
    ({'rate': 0.0}, 'Invalid parameter value (0.0)'),
    ({'rate': 5000.0}, 'Invalid parameter value (5000.0)'),
    ({'rate': 2}, "expecting type 'DOUBLE'"),
    ({'topic_regex': '('}, 'invalid topic_regex'),
    ({'topics': ['/nope']}, 'topic(s) not in the bag: /nope'),
    ({'start_offset': 100.0}, 'past the end'),
])
def test_main_a_bad_start_exits_2_with_the_reason(
        tmp_path, capsys, keep_signal_handlers, params, reason):
    run = write_run(tmp_path / 'run', n=2, steps=3, use_core=False)
    values = {} if params is None else {'bag': str(run.path), **params}
    values = {k: v.format(tmp=tmp_path) if isinstance(v, str) else v
              for k, v in values.items()}
    argv = ['replay_node', '--ros-args', *wiring.ros_arguments(values)]
    assert replay_node.main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith('replay_node: ') and err.count('\n') == 1, err
    assert reason in err
    assert 'Traceback' not in err


def _installed(values):
    """Return the command line of the installed executable with these parameters."""
    from ament_index_python.packages import get_package_prefix
    exe = Path(get_package_prefix('swarm_recorder')) / 'lib' / 'swarm_recorder'
    return [str(exe / 'replay_node'), '--ros-args', *wiring.ros_arguments(values)]


def test_installed_executable_replays_to_the_end_and_exits_0(tmp_path):
    run = write_run(tmp_path / 'run', n=2, steps=5, use_core=False)
    proc = subprocess.run(_installed({'bag': str(run.path), 'rate': 10.0}),
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert f'replay done: {_graph_message_count(run.path)} messages' in proc.stderr
    assert 'Traceback' not in proc.stderr


def test_installed_executable_a_bad_start_is_one_line_and_exit_2(tmp_path):
    proc = subprocess.run(_installed({'bag': str(tmp_path / 'missing.mcap')}),
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert proc.stderr.splitlines() == [
        f'replay_node: {tmp_path}/missing.mcap: no such bag (the path does not exist)']


def test_installed_executable_stops_cleanly_on_sigint(tmp_path):
    run = write_run(tmp_path / 'run', n=2, steps=3, use_core=False)
    proc = subprocess.Popen(_installed({'bag': str(run.path), 'loop': True}),
                            stderr=subprocess.PIPE, text=True)
    lines: queue.Queue[str] = queue.Queue()
    reader = threading.Thread(target=lambda: [lines.put(x) for x in proc.stderr],
                              daemon=True)
    reader.start()
    try:
        deadline = time.monotonic() + 30.0
        seen = []
        while not any('replaying' in x for x in seen) and time.monotonic() < deadline:
            try:
                seen.append(lines.get(timeout=0.5))
            except queue.Empty:
                assert proc.poll() is None, ''.join(seen)
        assert any('replaying' in x for x in seen), ''.join(seen)
        time.sleep(0.3)
        assert proc.poll() is None  # a loop goes on until stopped
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=10) == 0
        reader.join(timeout=5)
        while not lines.empty():
            seen.append(lines.get())
        assert 'Traceback' not in ''.join(seen)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_replayed_poses_drive_a_fresh_controller_to_the_recorded_modes(tmp_path, context):
    from swarm_clf_controller.controller_node import ControllerNode
    run = write_run(tmp_path / 'run', n=4, steps=15, seed=11, strategy='clf_ca')
    ts = shared_typestore()
    listener = Node('listener', context=context)
    string_topic = topics.qualify(topics.SWITCHING_STRING_TOPIC)
    got = _record(listener, {string_topic: topics.SWITCHING_STRING_TYPE})
    controller = ControllerNode(context=context, parameter_overrides=[
        Parameter('num_robots', value=4), Parameter('strategy', value='clf_ca')])
    node = replay_node.ReplayNode(context=context, parameter_overrides=[
        Parameter('bag', value=str(run.path)), Parameter('rate', value=5.0),
        Parameter('topic_regex', value=r'/robot_[0-9]+/pose'),
        Parameter('wait_for_subscribers', value=1)])  # the controller's pose subscriptions
    executor = SingleThreadedExecutor(context=context)
    for n in (listener, controller, node):
        executor.add_node(n)
    try:
        assert _spin_until(executor, lambda: len(got[string_topic]) >= 15)
        strings = [ts.deserialize_cdr(b, topics.SWITCHING_STRING_TYPE)
                   for b in got[string_topic]]
        stamps = [s.header.stamp.sec * 10**9 + s.header.stamp.nanosec for s in strings]
        assert stamps == run.stamps_ns.tolist()
        np.testing.assert_array_equal(np.array([s.modes for s in strings]), run.modes)
        assert run.modes.any() and not run.modes.all()  # a non-trivial string
    finally:
        executor.shutdown()
        for n in (node, controller, listener):
            n.destroy_node()
