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

"""Tests of the animations (frames, files, ffmpeg piping, the CLI) and of bags with markers."""

from __future__ import annotations

import math
import os
from pathlib import Path
import stat
import sys
import time

import numpy as np
from PIL import Image
import pytest
from swarm_analysis import analysis
from swarm_analysis.analyze_cli import main
from swarm_analysis.animate import animate_run, frame_times
from swarm_analysis.bag_reader import iter_raw_messages
from swarm_analysis.figures import SwarmView
from swarm_analysis.run_data import read_run
from swarm_analysis.summary import summarize_run
from swarm_analysis.synthetic import T_NS, write_run
from swarm_core import style
from swarm_core.params import SwarmClfError, SwarmParams

STEPS = 40
T_LAST = (STEPS - 1) * T_NS * 1e-9


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    path = tmp_path_factory.mktemp('anim') / 'run'
    return read_run(write_run(path, n=4, steps=STEPS, seed=3).path)


def _gif_frames(path):
    with Image.open(path) as image:
        durations = []
        for k in range(image.n_frames):
            image.seek(k)
            durations.append(image.info['duration'])
            assert image.size == (480, 600)
        return image.n_frames, durations


def test_frame_times_cover_the_window_at_speed_over_fps():
    times = frame_times(0.0, 1.0, speed=2.0, fps=10.0)
    np.testing.assert_allclose(times, np.arange(6) * 0.2)
    times = frame_times(0.0, 40.0, speed=1.0, fps=25.0, start=10.0, end=12.0)
    assert times.size == 51 and times[0] == 10.0 and times[-1] == pytest.approx(12.0)
    # A window larger than the run is clipped to it.
    np.testing.assert_allclose(frame_times(1.0, 2.0, fps=2.0, start=-5.0, end=9.0),
                               [1.0, 1.5, 2.0])


@pytest.mark.parametrize('kwargs, match', [
    ({'speed': 0.0}, 'speed'), ({'speed': math.inf}, 'speed'), ({'fps': 0.0}, 'fps'),
    ({'fps': 101.0}, 'fps'), ({'start': 3.0}, 'time window'),
    ({'start': 0.6, 'end': 0.5}, 'time window'),
])
def test_frame_times_refuse_bad_options(kwargs, match):
    with pytest.raises(SwarmClfError, match=match):
        frame_times(0.0, 1.0, **kwargs)


def test_gif_has_one_frame_per_frame_time(run, tmp_path):
    # 0.05 s of the run per frame, more than T: every frame shows another pose set.
    movie = animate_run(run, tmp_path / 'a.gif', speed=0.5, fps=10.0)
    expected = int(math.floor(T_LAST / 0.05 + 1e-9)) + 1
    assert movie.frames == expected == 26
    frames, durations = _gif_frames(movie.path)
    assert frames == expected
    assert durations == [100] * expected
    assert (movie.start, movie.end) == (0.0, pytest.approx((expected - 1) * 0.05))


def test_gif_of_a_time_window(run, tmp_path):
    movie = animate_run(run, tmp_path / 'sub' / 'w.gif', speed=1.0, fps=20.0, start=0.3,
                        end=0.9)
    assert movie.frames == 13 and movie.start == 0.3 and movie.end == pytest.approx(0.9)
    frames, durations = _gif_frames(movie.path)
    assert frames == 13 and sum(durations) == 13 * 50


def test_identical_frames_are_merged_and_keep_the_timing(run, tmp_path):
    # Ten frames per pose set: the GIF merges the repeats, its length stays 1/fps each.
    movie = animate_run(run, tmp_path / 'slow.gif', speed=0.1, fps=30.0, end=0.2)
    assert movie.frames == int(math.floor(0.2 / (0.1 / 30) + 1e-9)) + 1
    frames, durations = _gif_frames(movie.path)
    assert frames < movie.frames
    assert sum(durations) == pytest.approx(movie.frames * 1000 / 30, abs=10 * frames)


def test_a_frame_shows_each_robot_where_it_is_in_its_modes_colour(run):
    params = SwarmParams()
    series = analysis.time_series(run)
    view = SwarmView(series, params, (-1.0, 1.0, -1.0, 1.0), window=(0.0, T_LAST))
    poses = np.array([[-0.62, -0.37, 0.0], [0.63, -0.38, 1.0], [-0.36, 0.61, 2.0],
                      [0.37, 0.62, -2.0]])  # off the grid lines
    modes = np.array([True, False, False, True])
    image = np.asarray(view.render(poses, modes, 5, 0.165))
    assert image.shape == (600, 480, 3)
    ax = view.figure.axes[0]
    for (x, y, theta), mode in zip(poses, modes):
        # Half a radius behind the centre: inside the disc, away from the heading.
        px, py = ax.transData.transform((x - 0.5 * params.r * math.cos(theta),
                                         y - 0.5 * params.r * math.sin(theta)))
        pixel = image[int(round(600 - py)), int(round(px))].astype(float)
        colour = np.array(style.rgba(style.MODE_COLORS[int(mode)])[:3]) * 255
        np.testing.assert_allclose(pixel, 0.6 * colour + 0.4 * 255, atol=6)
    # Without modes every disc is grey.
    grey = np.asarray(view.render(poses, None, 5, 0.165))
    px, py = ax.transData.transform((poses[0, 0] - 0.5 * params.r, poses[0, 1]))
    np.testing.assert_allclose(grey[int(round(600 - py)), int(round(px))].astype(float),
                               0.6 * np.array(style.rgba(style.UNKNOWN_MODE_COLOR)[:3]) * 255
                               + 0.4 * 255, atol=6)


def _fake_ffmpeg(folder: Path, exit_code: int = 0) -> Path:
    """Write an 'ffmpeg' that counts the raw RGB frames on its stdin into its output."""
    folder.mkdir(parents=True, exist_ok=True)
    exe = folder / 'ffmpeg'
    exe.write_text(
        f'#!{sys.executable}\n'
        'import sys\n'
        'args = sys.argv[1:]\n'
        'w, h = map(int, args[args.index("-s") + 1].split("x"))\n'
        'data = sys.stdin.buffer.read()\n'
        'open(args[-1], "w").write(f"{len(data) // (w * h * 3)} {len(data) % (w * h * 3)} "\n'
        '                          f"{args[args.index(\'-framerate\') + 1]}")\n'
        f'sys.exit({exit_code})\n')
    exe.chmod(exe.stat().st_mode | stat.S_IEXEC)
    return folder


def test_mp4_frames_are_piped_to_ffmpeg(run, tmp_path, monkeypatch):
    monkeypatch.setenv('PATH', str(_fake_ffmpeg(tmp_path / 'bin')))
    movie = animate_run(run, tmp_path / 'a.mp4', speed=0.5, fps=25.0)
    count, rest, fps = movie.path.read_text().split()
    assert int(count) == movie.frames == int(math.floor(T_LAST / 0.02 + 1e-9)) + 1
    assert (int(rest), fps) == (0, '25')


def test_a_failing_ffmpeg_is_an_error_and_leaves_no_file(run, tmp_path, monkeypatch):
    monkeypatch.setenv('PATH', str(_fake_ffmpeg(tmp_path / 'bin', exit_code=1)))
    with pytest.raises(SwarmClfError, match='ffmpeg failed'):
        animate_run(run, tmp_path / 'a.mp4')
    assert not (tmp_path / 'a.mp4').exists()
    monkeypatch.setenv('PATH', str(tmp_path / 'empty'))
    with pytest.raises(SwarmClfError, match='needs ffmpeg on PATH'):
        animate_run(run, tmp_path / 'b.mp4')


def test_bad_suffix_and_empty_runs_are_refused(run, tmp_path):
    import dataclasses
    with pytest.raises(SwarmClfError, match='suffix'):
        animate_run(run, tmp_path / 'a.avi')
    empty = dataclasses.replace(run, poses=np.zeros((0, 4, 3)),
                                pose_stamps_ns=np.zeros(0, np.int64))
    with pytest.raises(SwarmClfError, match='no complete pose set'):
        animate_run(empty, tmp_path / 'a.gif')
    assert not (tmp_path / 'a.gif').exists()


def test_cli_animate_writes_the_chosen_runs_animation(run, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv('PATH', str(tmp_path / 'no_ffmpeg'))
    status = main([str(run.path), '--animate', '--out', str(tmp_path / 'out'), '--speed',
                   '0.5', '-q'])
    out, err = capsys.readouterr()
    assert status == 0 and 'Traceback' not in out + err, err
    gif = tmp_path / 'out' / 'animation_clf_ca_n4.gif'
    assert f'wrote {gif}' in out
    assert _gif_frames(gif)[0] == 26
    status = main([str(run.path), '--animation', str(tmp_path / 'x.gif'), '--fps', '20',
                   '--start', '0.3', '--end', '0.9', '-q'])
    out, err = capsys.readouterr()
    assert status == 0 and '13 frames' in out
    assert _gif_frames(tmp_path / 'x.gif')[0] == 13
    status = main([str(run.path), '--animation', str(tmp_path / 'x.gif'), '--start', '5'])
    out, err = capsys.readouterr()
    assert status == 0 and 'no animation of' in err and 'time window' in err
    assert main([str(run.path), '--animate', '--speed', '0']) == 2


def test_a_bag_with_markers_is_analysed_animated_and_replayed(tmp_path):
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from rclpy.serialization import serialize_message
    from swarm_recorder import replay_node
    from swarm_clf_controller.markers import build_markers
    from swarm_ros import topics
    from swarm_ros.qos import DATA_QOS, rosbag2_offered_qos
    from visualization_msgs.msg import MarkerArray

    topic = topics.qualify(topics.MARKERS_TOPIC)
    synthetic = write_run(tmp_path / 'run', n=3, steps=12, seed=1, close=False)
    bag = synthetic.writer
    bag.add_topic(topic, topics.MARKERS_TYPE, offered_qos_profiles=rosbag2_offered_qos(DATA_QOS))
    for k in range(0, 12, 3):
        array = build_markers(synthetic.poses[k], synthetic.modes[k], SwarmParams(),
                              t=k * T_NS * 1e-9, stamp_ns=k * T_NS)
        bag.write(topic, k * T_NS, serialize_message(array))
    bag.close()
    recorded = read_run(synthetic.path)
    assert recorded.topic_counts[topic] == 4
    summary = summarize_run(recorded)
    assert summary.metrics_checked == 12 and summary.metrics_mismatches == 0
    assert not summary.warnings and not recorded.warnings
    assert animate_run(recorded, tmp_path / 'a.gif', speed=0.5).frames == 8
    expected = [m.data for m in iter_raw_messages(synthetic.path)[0] if m.topic == topic]
    ctx = Context()
    rclpy.init(context=ctx)
    got = []
    try:
        listener = Node('listener', context=ctx)
        listener.create_subscription(MarkerArray, topic, lambda data: got.append(bytes(data)),
                                     DATA_QOS, raw=True)
        node = replay_node.ReplayNode(context=ctx, parameter_overrides=[
            Parameter('bag', value=str(synthetic.path)), Parameter('rate', value=4.0),
            Parameter('topics', value=[topic]), Parameter('wait_for_subscribers', value=1)])
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        executor.add_node(listener)
        deadline = time.monotonic() + 20.0
        while time.monotonic() < deadline and (len(got) < len(expected) or not node.done):
            executor.spin_once(timeout_sec=0.02)
        executor.shutdown()
        node.destroy_node()
        listener.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
    assert got == expected and len(got) == 4


def test_the_demo_gif_is_small():
    gif = Path(__file__).resolve().parents[3] / 'docs' / 'demo.gif'
    if not gif.is_file():
        pytest.skip('docs/demo.gif is not in this tree')
    assert os.path.getsize(gif) < 2 * 1024 * 1024
    with Image.open(gif) as image:
        assert image.n_frames > 10
