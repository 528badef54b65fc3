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

"""The run figures: the paper's Figures 3-5 and the animation's frames (Agg; no rclpy).

- Fig. 3 `plot_final_configuration`: the robots at the final time, as discs of radius
  r coloured by their last mode, with their heading, the dashed fictitious disc of
  radius d_bar / 2, and the centroid.
- Fig. 4 `plot_vdot_sigma`: V-dot(t) (a) and the switching string Sigma(t) (b), a raster
  of N rows (black = mode 1).
- Fig. 5 `plot_metrics_over_runs`: kappa, delta and delta~ over time across runs: the
  mean (blue), the min/max band (red), delta* and kappa = 1 (green) and one chosen run
  (black; by default the middle one, the 50th of 100).
- `SwarmView`: one frame of an animation (`swarm_analysis.animate`) as an RGB
  array: the content of the live markers (discs by mode, headings, the kappa graph's
  links, pairs below 2 r in red, the target, the status line) above a strip of kappa and
  delta~ over time with kappa = 1 and delta*. Drawn by blitting: the static figure once,
  then only the artists that move, so a frame takes milliseconds.

A sweep's figures (eta, time to kappa = 1 and collisions along an axis) are in
`swarm_analysis.sweep_figures`, drawn the same way.

One style for all (`swarm_core.style`, shared with the markers): the mode
colours, the reference lines (kappa = 1, delta*) in `style.REFERENCE_COLOR`, and axes
labelled with their units. Figures are drawn on `matplotlib.figure.Figure` objects with
the Agg canvas, so no display and no global pyplot state is involved.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence
import warnings

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import EllipseCollection, LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle
import numpy as np
from swarm_analysis.analysis import run_params, TimeSeries
from swarm_analysis.run_data import RunData
from swarm_core import style
from swarm_core.params import SwarmParams

__all__ = [
    'SwarmView',
    'default_run_index',
    'modes_at',
    'plot_final_configuration',
    'plot_metrics_over_runs',
    'plot_vdot_sigma',
    'resample',
    'save_figure',
]

_DPI = 120


def default_run_index(count: int) -> int:
    """Return the 0-based index of the default chosen run: the 50th of 100, the middle one.

    Args:
        count: Number of runs (>= 1).

    """
    return max(0, (count + 1) // 2 - 1)


def save_figure(fig: Figure, path: str | Path) -> Path:
    """Save a figure as PNG through the Agg canvas (folders are created); return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=_DPI, format='png')
    return path


def modes_at(run: RunData, stamps_ns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the modes the controller had chosen at each stamp: its newest decision.

    Args:
        run: A run from `run_data.read_run`.
        stamps_ns: (K,) stamps, ns.

    Returns:
        (modes, known): (K, N) bool, True = mode 1, of the newest switching string
        stamped at or before each stamp; (K,) bool, False where there is none (those
        rows of modes are all False).

    """
    stamps_ns = np.asarray(stamps_ns, dtype=np.int64)
    sw = run.switching
    index = np.searchsorted(sw.stamps_ns, stamps_ns, side='right') - 1
    known = index >= 0
    modes = np.zeros((stamps_ns.size, run.num_robots), dtype=bool)
    if len(sw):
        modes[known] = sw.modes[index[known]]
    return modes, known


def _disc_colors(modes: np.ndarray | None, n: int) -> list[str]:
    if modes is None:
        return [style.UNKNOWN_MODE_COLOR] * n
    return [style.MODE_COLORS[int(m)] for m in modes]


def plot_final_configuration(run: RunData, path: str | Path, *,
                             params: SwarmParams | None = None,
                             title: str | None = None) -> Path:
    """Draw Fig. 3, the robots at the last complete pose set, and save it as PNG.

    The discs have the colours of the modes of the last decision (grey without one).

    Args:
        run: A run from `run_data.read_run` with at least one complete pose set.
        path: PNG file to write (folders are created).
        params: Robot parameters (r, d_bar); default: the run's.
        title: Figure title; default names the run, strategy, N and time.

    Returns:
        The path written.

    Raises:
        ValueError: If the run holds no complete pose set.

    """
    if not run.poses.shape[0]:
        raise ValueError(f'{run.path}: no complete pose set to draw')
    params = params or run_params(run)[0]
    poses = run.poses[-1]
    t = (run.pose_stamps_ns[-1] - run.pose_stamps_ns[0]) * 1e-9
    recorded, known = modes_at(run, run.pose_stamps_ns[-1:])
    modes = recorded[0] if known[0] else None
    fig = Figure(figsize=(6.0, 6.0))
    ax = fig.add_subplot()
    r, r_bar = params.r, params.d_bar / 2.0
    colors = _disc_colors(modes, poses.shape[0])
    for i, (x, y, theta) in enumerate(poses):
        ax.add_patch(Circle((x, y), r_bar, fill=False, linestyle='--', linewidth=0.6,
                            edgecolor='0.6'))
        ax.add_patch(Circle((x, y), r, facecolor=colors[i], alpha=0.45,
                            edgecolor=colors[i], linewidth=1.0))
        length = style.HEADING_LENGTH * r
        ax.plot([x, x + length * math.cos(theta)], [y, y + length * math.sin(theta)],
                color=style.HEADING_COLOR, linewidth=1.2)
        if len(poses) <= 30:
            ax.annotate(str(i + 1), (x, y), ha='center', va='center', fontsize=7)
    centroid = poses[:, :2].mean(axis=0)
    ax.plot(*centroid, marker='+', color=style.CLOSE_PAIR_COLOR, markersize=12,
            markeredgewidth=2, linestyle='none', label='centroid')
    for mode in (0, 1) if modes is not None else ():
        ax.plot([], [], marker='o', linestyle='none', markersize=8, alpha=0.6,
                color=style.MODE_COLORS[mode], label=style.MODE_LABELS[mode])
    pad = 2.0 * r_bar
    ax.set_xlim(poses[:, 0].min() - pad, poses[:, 0].max() + pad)
    ax.set_ylim(poses[:, 1].min() - pad, poses[:, 1].max() + pad)
    ax.set_aspect('equal')
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.grid(True, linewidth=0.3)
    ax.legend(loc='upper right', fontsize=8)
    ax.set_title(title or f'{run.path.name}: final configuration, t = {t:.2f} s\n'
                 f'{run.strategy}, N = {run.num_robots}, r = {r:g} m, '
                 rf'dashed: $\bar d / 2$ = {r_bar:.4g} m', fontsize=9)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_vdot_sigma(series: TimeSeries, path: str | Path, *,
                    title: str | None = None) -> Path:
    """Draw Fig. 4, V-dot(t) (a) and the switching string Sigma(t) (b), as PNG.

    Args:
        series: One run's `analysis.time_series`.
        path: PNG file to write.
        title: Figure title; default names the run.

    Returns:
        The path written.

    """
    fig = Figure(figsize=(8.0, 6.0))
    ax_v, ax_s = fig.subplots(2, 1, sharex=True, gridspec_kw={'height_ratios': [1, 1]})
    if len(series) and np.isfinite(series.v_dot).any():
        ax_v.plot(series.t, series.v_dot, color=style.SERIES_COLOR, linewidth=0.8)
    else:
        ax_v.text(0.5, 0.5, 'V-dot not defined (no Lyapunov function for this strategy)',
                  ha='center', va='center', transform=ax_v.transAxes)
    ax_v.axhline(0.0, color='0.5', linewidth=0.5)
    ax_v.set_ylabel(r'$\dot V$ [unit of V / s]')
    ax_v.set_title(r'(a) CLF derivative $\dot V(t)$', fontsize=9)
    ax_v.grid(True, linewidth=0.3)
    sigma = np.asarray(series.sigma, dtype=float)
    if sigma.size:
        n = sigma.shape[1]
        ts = series.sigma_t
        half = 0.5 * (float(np.median(np.diff(ts))) if ts.size > 1 else 1.0)
        ax_s.imshow(sigma.T, aspect='auto', interpolation='nearest', cmap='Greys',
                    vmin=0.0, vmax=1.0, origin='upper',
                    extent=(ts[0] - half, ts[-1] + half, n + 0.5, 0.5))
        ticks = np.arange(1, n + 1) if n <= 12 else np.linspace(1, n, 6).round()
        ax_s.set_yticks(ticks)
    else:
        ax_s.text(0.5, 0.5, 'no switching string recorded', ha='center', va='center',
                  transform=ax_s.transAxes)
    ax_s.set_ylabel('robot i')
    ax_s.set_xlabel('t [s]')
    ax_s.set_title(r'(b) switching string $\Sigma(t)$: black = mode 1, white = mode 0',
                   fontsize=9)
    fig.suptitle(title or f'{series.name}: CLF derivative and switching string', fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)


def resample(series: TimeSeries, name: str, grid: np.ndarray) -> np.ndarray:
    """Return a series' field on a time grid (zero-order hold; NaN outside its span).

    Exact when the run was sampled at the grid times (runs of one experiment are).

    Args:
        series: One run's time series.
        name: Field name, e.g. 'kappa'.
        grid: (G,) times since the run start, s.

    """
    values = np.asarray(getattr(series, name), dtype=np.float64)
    out = np.full(grid.shape, np.nan)
    if not len(series):
        return out
    index = np.searchsorted(series.t, grid + 1e-9, side='right') - 1
    inside = (index >= 0) & (grid <= series.t[-1] + 1e-9)
    out[inside] = values[index[inside]]
    return out


def plot_metrics_over_runs(series: Sequence[TimeSeries], path: str | Path, *,
                           chosen: int | None = None, title: str | None = None) -> Path:
    """Draw Fig. 5, kappa, delta and delta~ over time across runs, as PNG.

    Args:
        series: The runs' time series (one group: one strategy and N).
        path: PNG file to write.
        chosen: 0-based index of the run drawn in black (default `default_run_index`).
        title: Figure title.

    Returns:
        The path written.

    Raises:
        ValueError: No series with samples, or `chosen` out of range.

    """
    series = [s for s in series if len(s)]
    if not series:
        raise ValueError('no run with metrics samples to draw')
    chosen = default_run_index(len(series)) if chosen is None else chosen
    if not 0 <= chosen < len(series):
        raise ValueError(f'chosen run index {chosen} out of range 0..{len(series) - 1}')
    grid = max(series, key=lambda s: s.t[-1]).t
    star = [s.delta_star for s in series if math.isfinite(s.delta_star)]
    fig = Figure(figsize=(8.0, 9.0))
    axes = fig.subplots(3, 1, sharex=True)
    ds = star[0] if star else None
    panels = (('kappa', r'(a) cluster metric $\kappa$', 1.0, r'$\kappa = 1$',
               r'$\kappa$ [-]'),
              ('delta', r'(b) dispersion metric $\delta$', ds, r'$\delta^*$', r'$\delta$ [-]'),
              ('delta_tilde', r'(c) modified dispersion metric $\tilde\delta$', ds,
               r'$\delta^*$', r'$\tilde\delta$ [-]'))
    for ax, (name, label, green, green_label, y_label) in zip(axes, panels):
        stack = np.stack([resample(s, name, grid) for s in series])
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', RuntimeWarning)
            mean = np.nanmean(stack, axis=0)
            low = np.nanmin(stack, axis=0)
            high = np.nanmax(stack, axis=0)
        ax.fill_between(grid, low, high, color=style.SPREAD_COLOR, alpha=0.12, linewidth=0)
        ax.plot(grid, low, color=style.SPREAD_COLOR, linewidth=0.8, label='min / max')
        ax.plot(grid, high, color=style.SPREAD_COLOR, linewidth=0.8)
        ax.plot(grid, mean, color=style.SERIES_COLOR, linewidth=1.4,
                label=f'mean of {len(series)} runs')
        if green is not None:
            ax.axhline(green, color=style.REFERENCE_COLOR, linewidth=1.2, label=green_label)
        pick = series[chosen]
        ax.plot(pick.t, getattr(pick, name), color='k', linewidth=1.0,
                label=f'run {chosen + 1} ({pick.name})')
        ax.set_title(label, fontsize=9)
        ax.set_ylabel(y_label)
        ax.grid(True, linewidth=0.3)
        ax.legend(loc='upper right', fontsize=7)
    axes[0].set_ylim(0.0, 1.05)
    axes[-1].set_xlabel('t [s]')
    fig.suptitle(title or 'Performance metrics over time', fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)


class SwarmView:
    """Frames of an animation: the swarm above, kappa and delta~ over time below.

    The swarm panel shows what the live markers show (`swarm_clf_controller.markers`):
    each robot as a disc of radius r in its mode's colour, its heading, the links of the
    kappa graph (closer than 4 r), the pairs closer than 2 r in red, the clf_track target
    and, above it, the status line (`style.status_text`). The strip shows kappa and
    delta~ (log scale) up to the frame's time over their whole course (faded), with
    kappa = 1, delta* and a cursor. The static part is drawn once; each `render` draws
    only the artists that move onto a copy of it (blitting), and the status line with
    Pillow in matplotlib's DejaVu Sans Mono (matplotlib lays text out glyph by glyph,
    which took more time than the rest of a frame).
    """

    def __init__(self, series: TimeSeries, params: SwarmParams,
                 limits: tuple[float, float, float, float], *,
                 window: tuple[float, float],
                 target: Sequence[float] | np.ndarray | None = None,
                 title: str = '', size_px: tuple[int, int] = (480, 600),
                 dpi: int = 80) -> None:
        """Lay out the figure and draw its static part.

        Args:
            series: The run's time series (kappa, delta~, delta*), t in s.
            params: The robot model (r).
            limits: (x_min, x_max, y_min, y_max) the swarm panel holds at least, m; it
                grows one of them so that x and y have one scale.
            window: (start, end) of the strip's time axis, s.
            target: The clf_track target [x, y] in m, or None.
            title: Figure title.
            size_px: (width, height) of a frame in pixels, both even.
            dpi: Dots per inch (text and line sizes scale with it).

        Raises:
            ValueError: An odd or non-positive frame size.

        """
        from matplotlib import font_manager
        from PIL import ImageFont
        width, height = (int(v) for v in size_px)
        if width <= 0 or height <= 0 or width % 2 or height % 2:
            raise ValueError(f'frame size {size_px}: allowed positive, even width and height')
        self.size_px = (width, height)
        self._r = float(params.r)
        self._series = series
        fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
        self._canvas = FigureCanvasAgg(fig)
        self.figure = fig
        ax = fig.add_axes((0.14, 0.40, 0.83, 0.46))
        ax_k = fig.add_axes((0.14, 0.225, 0.83, 0.11))
        ax_d = fig.add_axes((0.14, 0.075, 0.83, 0.13), sharex=ax_k)
        box = ax.get_position()
        ax.set_xlim(*_fit(limits[0], limits[1], limits[3] - limits[2],
                          box.width * width / (box.height * height)))
        ax.set_ylim(*_fit(limits[2], limits[3], limits[1] - limits[0],
                          box.height * height / (box.width * width)))
        ax.set_xlabel('x [m]', fontsize=8, labelpad=1)
        ax.set_ylabel('y [m]', fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(True, linewidth=0.3)
        if target is not None:
            ax.plot([target[0]], [target[1]], marker='X', markersize=9, linestyle='none',
                    color=style.TARGET_COLOR)
        handles = [Line2D([], [], marker='o', linestyle='none', markersize=7,
                          color=style.MODE_COLORS[m], label=style.MODE_LABELS[m])
                   for m in (0, 1)]
        handles += [Line2D([], [], color=style.LINK_COLOR, label='link: d < 4 r'),
                    Line2D([], [], color=style.CLOSE_PAIR_COLOR, linewidth=2,
                           label='overlap: d < 2 r')]
        if target is not None:
            handles.append(Line2D([], [], marker='X', linestyle='none',
                                  color=style.TARGET_COLOR, label='target'))
        fig.legend(handles=handles, loc='upper center', bbox_to_anchor=(0.55, 0.96),
                   ncol=3, fontsize=7, frameon=False, handlelength=1.5, columnspacing=1.0)
        fig.suptitle(title, fontsize=9, y=0.995)
        self._discs = EllipseCollection(
            2 * self._r, 2 * self._r, 0.0, units='xy', offsets=np.zeros((0, 2)),
            offset_transform=ax.transData, linewidths=0.8, animated=True)
        ax.add_collection(self._discs)
        self._links = LineCollection([], colors=style.LINK_COLOR, linewidths=1.0,
                                     animated=True)
        self._close = LineCollection([], colors=style.CLOSE_PAIR_COLOR, linewidths=2.0,
                                     animated=True)
        self._headings = LineCollection([], colors=style.HEADING_COLOR, linewidths=1.2,
                                        animated=True)
        for artist in (self._links, self._close, self._headings):
            ax.add_collection(artist)
        self._lines = []
        self._cursors = []
        strip = ((ax_k, series.kappa, 1.0, r'$\kappa = 1$', r'$\kappa$ [-]'),
                 (ax_d, series.delta_tilde, series.delta_star,
                  rf'$\delta^*$ = {series.delta_star:.3g}', r'$\tilde\delta$ [-]'))
        for axis, values, reference, ref_label, y_label in strip:
            axis.plot(series.t, values, color=style.FADED_COLOR, linewidth=1.0)
            if math.isfinite(reference):
                axis.axhline(reference, color=style.REFERENCE_COLOR, linewidth=1.0,
                             label=ref_label)
                axis.legend(loc='upper right', fontsize=7, frameon=False)
            line, = axis.plot([], [], color=style.SERIES_COLOR, linewidth=1.3, animated=True)
            cursor = axis.axvline(window[0], color='0.4', linewidth=0.8, linestyle='--',
                                  animated=True)
            self._lines.append((line, values))
            self._cursors.append(cursor)
            axis.set_ylabel(y_label, fontsize=8)
            axis.tick_params(labelsize=7)
            axis.grid(True, linewidth=0.3)
        ax_k.set_ylim(0.0, 1.08)
        ax_k.tick_params(labelbottom=False)
        _log_limits(ax_d, series.delta_tilde, series.delta_star)
        ax_d.set_xlim(window[0], max(window[1], window[0] + 1e-3))
        ax_d.set_xlabel('t [s]', fontsize=8, labelpad=1)
        self._animated = [self._discs, self._links, self._close, self._headings,
                          *(line for line, _ in self._lines), *self._cursors]
        font = font_manager.findfont(font_manager.FontProperties(family='DejaVu Sans Mono'))
        self._font = ImageFont.truetype(font, size=round(8 * dpi / 72))
        self._text_xy = (round(box.x0 * width), round((1.0 - box.y1) * height) - 3)
        self._background = None

    def render(self, poses: np.ndarray, modes: np.ndarray | None, sample: int,
               t: float):
        """Draw one frame and return it.

        Args:
            poses: (N, 3) [x, y, theta] of the frame, m, m, rad.
            modes: (N,) bool, True = mode 1, or None when not known (grey).
            sample: Index of the series sample the status line and the strip show
                (-1: none yet).
            t: Time the status line shows, s.

        Returns:
            The frame, a PIL RGB image of `size_px`.

        """
        from PIL import Image, ImageDraw
        if self._background is None:
            self._canvas.draw()
            self._background = self._canvas.copy_from_bbox(self.figure.bbox)
        else:
            self._canvas.restore_region(self._background)
        r = self._r
        xy = poses[:, :2]
        colors = _disc_colors(modes, poses.shape[0])
        self._discs.set_offsets(xy)
        self._discs.set_facecolor([style.rgba(c, 0.6) for c in colors])
        self._discs.set_edgecolor(colors)
        tip = xy + style.HEADING_LENGTH * r * np.column_stack([np.cos(poses[:, 2]),
                                                               np.sin(poses[:, 2])])
        # An (N, 2, 2) array is N segments to matplotlib; its stub asks for a Sequence.
        self._headings.set_segments(np.stack([xy, tip], axis=1))  # type: ignore[arg-type]
        links, close = style.link_pairs(xy, r)
        self._links.set_segments(xy[links])
        self._close.set_segments(xy[close])
        series = self._series
        values = (None, None, None)
        if sample >= 0:
            values = (series.kappa[sample], series.delta_tilde[sample], series.eta[sample])
        for (line, metric), cursor in zip(self._lines, self._cursors):
            line.set_data(series.t[:sample + 1], metric[:sample + 1])
            cursor.set_xdata([t, t])
        for artist in self._animated:
            self.figure.draw_artist(artist)
        image = Image.frombuffer('RGBA', self.size_px, self._canvas.buffer_rgba(), 'raw',
                                 'RGBA', 0, 1).convert('RGB')
        ImageDraw.Draw(image).text(self._text_xy, style.status_text(t, *values),
                                   font=self._font, fill=style.HEADING_COLOR, anchor='ls')
        return image


def _fit(low: float, high: float, other_span: float, ratio: float) -> tuple[float, float]:
    """Widen [low, high] about its middle to at least `other_span` * `ratio`."""
    span = max(high - low, other_span * ratio)
    middle = 0.5 * (low + high)
    return middle - 0.5 * span, middle + 0.5 * span


def _log_limits(axis, values: np.ndarray, reference: float) -> None:
    """Put a log scale on `axis` that holds every positive value and the reference."""
    shown = np.asarray(values, dtype=np.float64)
    shown = shown[np.isfinite(shown) & (shown > 0)]
    if math.isfinite(reference) and reference > 0:
        shown = np.append(shown, reference)
    if not shown.size:
        return
    axis.set_yscale('log')
    axis.set_ylim(shown.min() / 1.5, shown.max() * 1.5)
