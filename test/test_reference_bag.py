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

"""The committed reference bag: read, analysed, replayed, and cut short.

bags/reference/clf_ca_n6_seed1 is one paper run (N = 6, 40 s, clf_ca, seed 1) through
the lockstep graph, made by scripts/make_reference_bag.py.
"""

from __future__ import annotations

import json
import shutil
import time

from conftest import WORKSPACE
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from swarm_analysis.analysis import check_metrics
from swarm_analysis.analyze_cli import main as analyze
from swarm_analysis.bag_metadata import run_info_value
from swarm_analysis.run_data import read_run
from swarm_clf_controller.controller_node import ControllerNode
from swarm_core.laws import pair_potential
from swarm_core.params import SwarmParams
from swarm_interfaces.msg import SwitchingString
from swarm_recorder.replay_node import ReplayNode
from swarm_ros import topics
from swarm_ros.executors import make_executor
from swarm_ros.qos import DATA_QOS

BAG = WORKSPACE / 'bags' / 'reference' / 'clf_ca_n6_seed1'
N = 6
STAMPS = 1213  # steps 0 .. round(40 / 0.033) = 1212
FIGURES = ('fig3_final_configuration_clf_ca_n6.png', 'fig4_vdot_sigma_clf_ca_n6.png',
           'fig5_metrics_clf_ca_n6.png')


@pytest.fixture(scope='module')
def run():
    """Read the reference run once per module."""
    return read_run(BAG)


def test_reference_bag_reads_completely(run):
    assert run.complete and run.source == 'rosbag2'
    assert run.warnings == ()
    assert run.num_robots == N
    assert run.seed == 1 and run_info_value(run.run_info, 'seed') == 1
    assert run.strategy == 'clf_ca' and run.run_info['strategy'] == 'clf_ca'
    assert run.poses.shape == (STAMPS, N, 3)
    np.testing.assert_array_equal(run.pose_stamps_ns, np.arange(STAMPS) * 33_000_000)
    np.testing.assert_array_equal(run.switching.stamps_ns, run.pose_stamps_ns)
    np.testing.assert_array_equal(run.metrics.stamps_ns, run.pose_stamps_ns)


def test_reference_run_aggregates_without_collision(run):
    assert run.metrics.kappa[-1] == 1.0
    assert run.metrics.kappa[0] < 1.0  # it starts apart and aggregates
    assert np.all(run.metrics.collisions == 0)
    assert run.metrics.min_distance.min() > 2 * 0.055
    assert not run.switching.stale.any()
    assert run.switching.modes.any() and not run.switching.modes.all()


def test_recorded_metrics_match_the_recompute_from_the_poses(run):
    check = check_metrics(run)
    assert check.skipped is None
    assert check.compared == STAMPS and check.unmatched == 0
    assert check.mismatches == ()
    assert {'kappa', 'delta', 'delta_tilde', 'eta', 'v_dot'} <= set(check.fields)


def test_swarm_analyze_writes_summary_and_figures(tmp_path, capsys):
    status = analyze([str(BAG), '--figures', '--out', str(tmp_path)])
    out, err = capsys.readouterr()
    assert status == 0, err
    assert 'Traceback' not in out + err
    assert 'clf_ca, N = 6: 1 runs' in out
    assert f'{STAMPS} samples' in out and '0 mismatches' in out
    for name in ('summary.csv', 'summary.json') + FIGURES:
        path = tmp_path / name
        assert path.is_file() and path.stat().st_size > 0, name
    for name in FIGURES:
        assert (tmp_path / name).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    summary = json.loads((tmp_path / 'summary.json').read_text())
    (group,) = summary['groups']
    assert group['strategy'] == 'clf_ca' and group['num_robots'] == N
    assert group['runs'] == 1 and group['collisions_total'] == 0
    assert group['kappa']['mean'] == 1.0
    assert summary['runs'][0]['seed'] == 1
    assert summary['runs'][0]['metrics_mismatches'] == 0


def g_tolerance(poses: np.ndarray) -> np.ndarray:
    """Return the absolute tolerance of a recomputed g against the bag's, (K, N).

    g_i = v_t sum_k phi'(d_ik) / d_ik (p_i - p_k) . e_i is a sum of N terms, and NumPy
    picks its SIMD kernels (summation order, cos and sin) by CPU, so the committed g was
    rounded differently from one computed here. The law bounds the rounding error of each
    g_i by (N + 16) eps |v_t| size_i, size_i = sum_k |phi'(d_ik) / d_ik| (|dx_ik| + |dy_ik|)
    (swarm_core.laws, the bound it also uses for ties): two computations, each within that
    bound of the exact g_i, differ by at most twice it. On the reference run this is 1e-16
    to 4e-14, against differences of at most 8.3e-16 between an AVX-512 and an AVX2 CPU.
    """
    params = SwarmParams()  # the controller's, as the test starts it
    p = poses[..., :2]
    dx = p[:, :, None, 0] - p[:, None, :, 0]
    dy = p[:, :, None, 1] - p[:, None, :, 1]
    d = np.hypot(dx, dy)
    _, dphi = pair_potential(d, params)
    with np.errstate(divide='ignore', invalid='ignore'):
        coef = np.where(d > 0.0, dphi / d, 0.0)
    size = (np.abs(coef) * (np.abs(dx) + np.abs(dy))).sum(axis=-1)
    n = poses.shape[1]
    return 2.0 * (n + 16) * np.finfo(np.float64).eps * abs(params.v_t1) * size


def _spin_until(executor, condition, timeout):
    deadline = time.monotonic() + timeout
    while not condition() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    return condition()


def test_replayed_poses_give_a_fresh_controller_the_recorded_modes(run):
    ctx = Context()
    rclpy.init(context=ctx)
    nodes = []
    executor = None
    try:
        strings: list[SwitchingString] = []
        listener = Node('reference_listener', context=ctx)
        nodes.append(listener)
        listener.create_subscription(SwitchingString, topics.SWITCHING_STRING_TOPIC,
                                     strings.append, DATA_QOS)
        controller = ControllerNode(context=ctx, parameter_overrides=[
            Parameter('num_robots', value=N), Parameter('strategy', value='clf_ca'),
            Parameter('pose_timeout', value=2.0)])
        nodes.append(controller)
        replay = ReplayNode(context=ctx, parameter_overrides=[
            Parameter('bag', value=str(BAG)), Parameter('rate', value=40.0),
            Parameter('topic_regex', value=r'/robot_[0-9]+/pose'),
            Parameter('wait_for_subscribers', value=1)])  # the controller's subscriptions
        nodes.append(replay)
        assert len(replay.schedule) == N * STAMPS  # poses only, nothing else
        executor = make_executor(ctx)
        for node in nodes:
            executor.add_node(node)
        assert _spin_until(executor, lambda: len(strings) >= STAMPS, timeout=20.0), \
            f'{len(strings)} of {STAMPS} switching strings'
        assert _spin_until(executor, replay.finished.done, timeout=5.0)
        executor.spin_once(timeout_sec=0.1)  # nothing more may come
        assert replay.published == N * STAMPS
        assert len(strings) == STAMPS
        stamps = np.array([s.header.stamp.sec * 10**9 + s.header.stamp.nanosec
                           for s in strings])
        np.testing.assert_array_equal(stamps, run.switching.stamps_ns)
        assert all(len(s.stale) == 0 for s in strings)
        # Bits exact; g, a float computed here against one computed on another machine,
        # within its rounding bound (g_tolerance) plus 1e-12 relative.
        np.testing.assert_array_equal(np.array([s.modes for s in strings]),
                                      run.switching.modes)
        g = np.array([s.g for s in strings])
        assert g.shape == run.switching.g.shape
        assert np.array_equal(np.isnan(g), np.isnan(run.switching.g))
        error = np.abs(g - run.switching.g)
        allowed = g_tolerance(run.poses) + 1e-12 * np.abs(run.switching.g)
        far = ~(error <= allowed) & ~np.isnan(g)
        assert not far.any(), \
            f'{far.sum()} of {g.size} g differ beyond their rounding bound, by up to ' \
            f'{np.max(error[far]):.3g} (allowed there {np.min(allowed[far]):.3g})'
    finally:
        if executor is not None:
            executor.shutdown()
        for node in reversed(nodes):
            node.destroy_node()
        rclpy.try_shutdown(context=ctx)


@pytest.fixture
def cut_bag(tmp_path):
    """Copy the reference bag, cut its .mcap at 60 % and leave out metadata.yaml."""
    bag = tmp_path / 'cut'
    bag.mkdir()
    source = BAG / f'{BAG.name}.mcap'
    target = bag / source.name
    shutil.copyfile(source, target)
    with target.open('r+b') as f:
        f.truncate(int(source.stat().st_size * 0.6))
    return bag


def test_cut_bag_gives_partial_data_and_warnings(cut_bag, run):
    cut = read_run(cut_bag)
    assert not cut.complete and cut.source == 'mcap-stream'
    text = ' '.join(cut.warnings)
    assert 'metadata.yaml is missing' in text and 'truncated' in text
    assert cut.num_robots == N and cut.strategy == 'clf_ca' and cut.seed == 1
    k = len(cut.pose_stamps_ns)
    assert 0.4 * STAMPS < k < 0.7 * STAMPS
    # What survived the cut is the start of the run, unchanged.
    np.testing.assert_array_equal(cut.pose_stamps_ns, run.pose_stamps_ns[:k])
    np.testing.assert_array_equal(cut.poses, run.poses[:k])
    m = len(cut.switching)
    assert m >= k - 1
    np.testing.assert_array_equal(cut.switching.modes, run.switching.modes[:m])


def test_swarm_analyze_reports_a_cut_bag_without_a_traceback(cut_bag, tmp_path, capsys):
    out_dir = tmp_path / 'analysis'
    status = analyze([str(cut_bag), '--out', str(out_dir)])
    out, err = capsys.readouterr()
    assert status == 4  # an incomplete bag is never silent
    assert 'Traceback' not in out + err
    assert 'swarm_analyze: warning:' in err and 'truncated' in err
    assert 'INCOMPLETE bag' in out
    summary = json.loads((out_dir / 'summary.json').read_text())
    assert summary['runs'][0]['complete'] is False
    assert summary['groups'][0]['incomplete_runs'] == 1


def test_a_replayed_simulator_info_reaches_a_late_subscriber():
    # Transient local, as the simulator offers it: a node that joins after the replay
    # published /swarm/simulator_info still gets it (rosbag2 replays it latched too, from
    # the offered QoS in metadata.yaml).
    from std_msgs.msg import String
    from swarm_ros.qos import INFO_QOS
    ctx = Context()
    rclpy.init(context=ctx)
    try:
        replay = ReplayNode(context=ctx, parameter_overrides=[
            Parameter('bag', value=str(BAG)),
            Parameter('topics', Parameter.Type.STRING_ARRAY,
                      [topics.qualify(topics.SIMULATOR_INFO_TOPIC)])])
        executor = make_executor(ctx)
        executor.add_node(replay)
        assert _spin_until(executor, lambda: replay.finished.done(), 10.0)
        late = Node('late_listener', context=ctx)
        got = []
        late.create_subscription(String, topics.qualify(topics.SIMULATOR_INFO_TOPIC),
                                 lambda m: got.append(json.loads(m.data)), INFO_QOS)
        executor.add_node(late)
        assert _spin_until(executor, lambda: bool(got), 10.0)
        assert got[0]['seed'] == 1 and got[0]['num_robots'] == 6
        late.destroy_node()
        replay.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
