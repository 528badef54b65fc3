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

"""Animations of recorded runs: a bag to a GIF, or an MP4 with ffmpeg (no ROS runtime).

`animate_run` draws one frame every ``speed / fps`` seconds of the run's time over a time
window (default: the whole run), with `figures.SwarmView`: the swarm as the live markers
show it (discs by mode, headings, the kappa graph's links, pairs below 2 r in red, the
target, t, kappa, delta~ and eta) above a strip of kappa and delta~ over time. A frame
shows the newest complete pose set at or before its time, the controller's modes at that
stamp and the metrics of that stamp.

The file's suffix says what is written: ``.gif`` (Pillow; one palette for every frame,
so frames differ only where something moved; a frame identical to the one before is
merged into it, which keeps the timing; GIF delays are whole hundredths of a second, so
fps that divide 100 keep it exactly) or ``.mp4`` (H.264 or ffmpeg's default MPEG-4
codec, yuv420p; frames piped to the ``ffmpeg`` on PATH). `default_suffix` is ``.mp4``
when ffmpeg is on PATH, else ``.gif``.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
import shutil
import subprocess
import tempfile
from typing import Any, IO, Sequence

import numpy as np
from swarm_analysis.analysis import _run_start_ns, run_params, time_series, TimeSeries
from swarm_analysis.bag_metadata import run_info_value
from swarm_analysis.figures import modes_at, SwarmView
from swarm_analysis.run_data import RunData
from swarm_core import style
from swarm_core.params import SwarmClfError, SwarmParams, validate_target
from swarm_core.strategies import needs_target

__all__ = ['Animation', 'MAX_FPS', 'animate_run', 'default_suffix', 'ffmpeg_path',
           'frame_times', 'recorded_target', 'swarm_limits']

#: Highest frame rate [1/s] (GIF delays are whole hundredths of a second).
MAX_FPS = 100.0

#: Suffixes `animate_run` writes.
SUFFIXES = ('.gif', '.mp4')


@dataclasses.dataclass(frozen=True)
class Animation:
    """What `animate_run` wrote.

    Attributes:
        path: The file.
        frames: Frames rendered (a GIF merges a frame identical to the one before it).
        fps: Frames per second of the video.
        speed: Seconds of the run per second of the video.
        start: Time of the first frame, s from the run's start.
        end: Time of the last frame, s from the run's start.
        size_px: (width, height) of a frame.

    """

    path: Path
    frames: int
    fps: float
    speed: float
    start: float
    end: float
    size_px: tuple[int, int]


def ffmpeg_path() -> str | None:
    """Return the ffmpeg executable on PATH, or None."""
    return shutil.which('ffmpeg')


def default_suffix() -> str:
    """Return '.mp4' when ffmpeg is on PATH, else '.gif'."""
    return '.mp4' if ffmpeg_path() else '.gif'


def frame_times(t_first: float, t_last: float, *, speed: float = 1.0, fps: float = 10.0,
                start: float | None = None, end: float | None = None) -> np.ndarray:
    """Return the times of the frames, s: start, start + speed / fps, ... up to end.

    Args:
        t_first: Time of the run's first pose set, s.
        t_last: Time of its last, s.
        speed: Seconds of the run per second of video, > 0.
        fps: Frames per second of video, 0 < fps <= MAX_FPS.
        start: First frame's time, s (default t_first; earlier is clipped to it).
        end: Last frame's time at most, s (default t_last; later is clipped to it).

    Returns:
        (F,) float64, F = floor((end - start) fps / speed) + 1.

    Raises:
        SwarmClfError: A speed or fps out of range, or a window that holds no pose set.

    """
    if not (math.isfinite(speed) and speed > 0):
        raise SwarmClfError('speed', speed, 'speed > 0 (seconds of the run per second)')
    if not (math.isfinite(fps) and 0 < fps <= MAX_FPS):
        raise SwarmClfError('fps', fps, f'0 < fps <= {MAX_FPS:g}')
    lo = t_first if start is None else max(float(start), t_first)
    hi = t_last if end is None else min(float(end), t_last)
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi < lo:
        raise SwarmClfError('time window', (start, end),
                            f'start <= end, overlapping the run [{t_first:g}, {t_last:g}] s')
    step = speed / fps
    count = int(math.floor((hi - lo) / step + 1e-9)) + 1
    return lo + np.arange(count) * step


def swarm_limits(poses: np.ndarray, r: float,
                 target: Sequence[float] | np.ndarray | None = None,
                 *, pad: float = 4.0) -> tuple[float, float, float, float]:
    """Return (x_min, x_max, y_min, y_max) holding every pose and the target, m.

    Args:
        poses: (..., N, 3) poses, m.
        r: Robot radius, m.
        target: The target [x, y], m, or None.
        pad: Margin around them, in multiples of r.

    """
    xy = np.asarray(poses, dtype=np.float64)[..., :2].reshape(-1, 2)
    if target is not None:
        xy = np.vstack([xy, np.asarray(target, dtype=np.float64)[None]])
    low = xy.min(axis=0) - pad * r
    high = xy.max(axis=0) + pad * r
    return float(low[0]), float(high[0]), float(low[1]), float(high[1])


def recorded_target(run: RunData) -> np.ndarray | None:
    """Return the target [x, y] the run description records, else None.

    Only for a strategy that needs a target (`swarm_core.strategies.needs_target`).
    """
    if not needs_target(run.strategy):
        return None
    value = run_info_value(run.run_info, 'target')
    try:
        return None if value is None else validate_target(value)
    except SwarmClfError:
        return None


class _GifWriter:
    """Frames to a GIF with one palette: the first frame's colours and the style's."""

    def __init__(self, path: Path, fps: float) -> None:
        self._path = path
        self._duration_ms = 1000.0 / fps
        self._palette = None
        self._frames: list[Any] = []

    def add(self, image) -> None:
        from PIL import Image
        if self._palette is None:
            self._palette = _palette(image)
        self._frames.append(image.quantize(palette=self._palette, dither=Image.Dither.NONE))

    def close(self) -> None:
        first, rest = self._frames[0], self._frames[1:]
        first.save(self._path, format='GIF', save_all=True, append_images=rest,
                   duration=self._duration_ms, loop=0, optimize=False)
        self._frames = []

    def abort(self) -> None:
        self._frames = []


def _palette(image):
    """Return a P image whose palette holds `image`'s colours and every style colour."""
    from PIL import Image
    colors = [style.MODE_COLORS[0], style.MODE_COLORS[1], style.UNKNOWN_MODE_COLOR,
              style.LINK_COLOR, style.CLOSE_PAIR_COLOR, style.TARGET_COLOR,
              style.HEADING_COLOR, style.SERIES_COLOR, style.REFERENCE_COLOR]
    alphas = np.linspace(0.1, 1.0, 10)
    swatch = np.array([[(1 - a) * 255 + a * np.array(style.rgba(c)[:3]) * 255
                        for a in alphas] for c in colors]).round().astype(np.uint8)
    swatch = np.repeat(np.repeat(swatch, 8, axis=0), 8, axis=1)
    width = max(image.width, swatch.shape[1])
    source = Image.new('RGB', (width, image.height + swatch.shape[0]), 'white')
    source.paste(image, (0, 0))
    source.paste(Image.fromarray(swatch), (0, image.height))
    return source.quantize(colors=255, method=Image.Quantize.MEDIANCUT,
                           dither=Image.Dither.NONE)


class _Mp4Writer:
    """Frames piped as raw RGB to ffmpeg, which encodes them as an MP4 (yuv420p)."""

    def __init__(self, path: Path, fps: float, size_px: tuple[int, int]) -> None:
        exe = ffmpeg_path()
        if exe is None:
            raise SwarmClfError(f'{path}: an .mp4 needs ffmpeg on PATH; none found (write '
                                'a .gif instead)')
        self._path = path
        self._log = tempfile.TemporaryFile()
        width, height = size_px
        self._proc = subprocess.Popen(
            [exe, '-nostdin', '-y', '-loglevel', 'error', '-f', 'rawvideo', '-pix_fmt',
             'rgb24', '-s', f'{width}x{height}', '-framerate', f'{fps:g}', '-i', 'pipe:0',
             '-an', '-pix_fmt', 'yuv420p', '-movflags', '+faststart', str(path)],
            stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=self._log)
        if self._proc.stdin is None:  # pragma: no cover - stdin=PIPE gives one
            raise SwarmClfError(f'{path}: no pipe to ffmpeg')
        self._stdin: IO[bytes] = self._proc.stdin

    def add(self, image) -> None:
        try:
            self._stdin.write(image.tobytes())
        except BrokenPipeError:
            self._fail()

    def close(self) -> None:
        self._stdin.close()
        if self._proc.wait() != 0:
            self._fail()
        self._log.close()

    def abort(self) -> None:
        self._proc.kill()
        self._proc.wait()
        self._log.close()

    def _fail(self) -> None:
        self._proc.kill()
        self._proc.wait()
        self._log.seek(0)
        text = ' '.join(self._log.read().decode('utf-8', 'replace').split())[-300:]
        self._log.close()
        raise SwarmClfError(f'{self._path}: ffmpeg failed (exit {self._proc.returncode}): '
                            f'{text or "no message"}')


def animate_run(run: RunData, path: str | Path, *, series: TimeSeries | None = None,
                params: SwarmParams | None = None, speed: float = 1.0, fps: float = 10.0,
                start: float | None = None, end: float | None = None,
                target: Sequence[float] | np.ndarray | None = None,
                size_px: tuple[int, int] = (480, 600)) -> Animation:
    """Animate a run into a GIF or an MP4 (by the suffix of `path`).

    Args:
        run: A run from `run_data.read_run` with at least one complete pose set.
        path: File to write, ending in .gif or .mp4 (folders are created).
        series: The run's `analysis.time_series` (default: computed).
        params: The robot model (default: the run's, `analysis.run_params`).
        speed: Seconds of the run per second of video.
        fps: Frames per second of video.
        start: First frame's time, s from the run's start (default: its first pose set).
        end: Last frame's time at most, s from the run's start (default: its last).
        target: The target [x, y], m, e.g. clf_track's (default: `recorded_target`).
        size_px: (width, height) of the frames, even numbers of pixels.

    Returns:
        What was written (`Animation`).

    Raises:
        SwarmClfError: No complete pose set, a bad suffix, speed, fps or window, no
            ffmpeg for an .mp4, or ffmpeg failed.

    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise SwarmClfError('animation file suffix', path.suffix or '(none)',
                            ' or '.join(SUFFIXES))
    if not run.poses.shape[0]:
        raise SwarmClfError(f'{run.path}: no complete pose set to animate')
    params = params or run_params(run)[0]
    series = time_series(run, params=params) if series is None else series
    target = recorded_target(run) if target is None else validate_target(target)
    pose_t = (run.pose_stamps_ns - _run_start_ns(run)) * 1e-9
    times = frame_times(float(pose_t[0]), float(pose_t[-1]), speed=speed, fps=fps,
                        start=start, end=end)
    shown = np.maximum(np.searchsorted(pose_t, times + 1e-9, side='right') - 1, 0)
    samples = np.searchsorted(series.t, pose_t[shown] + 1e-9, side='right') - 1
    modes, known = modes_at(run, run.pose_stamps_ns[shown])
    view = SwarmView(
        series, params, swarm_limits(run.poses[shown[0]:shown[-1] + 1], params.r, target),
        window=(float(times[0]), float(times[-1])), target=target, size_px=size_px,
        title=f'{run.path.name}: {run.strategy or "unknown"}, N = {run.num_robots}, '
              f'{speed:g}x')
    path.parent.mkdir(parents=True, exist_ok=True)
    writer = _GifWriter(path, fps) if suffix == '.gif' else _Mp4Writer(path, fps, size_px)
    try:
        for frame, k in enumerate(shown):
            writer.add(view.render(run.poses[k], modes[frame] if known[frame] else None,
                                   int(samples[frame]), float(pose_t[k])))
    except BaseException:
        writer.abort()
        path.unlink(missing_ok=True)
        raise
    try:
        writer.close()
    except SwarmClfError:
        path.unlink(missing_ok=True)
        raise
    return Animation(path, int(times.size), float(fps), float(speed), float(times[0]),
                     float(times[-1]), view.size_px)
