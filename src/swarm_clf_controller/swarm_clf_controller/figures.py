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

"""The paper's Figures 3-5 from recorded runs, as PNG files (matplotlib, Agg; no rclpy).

- Fig. 3 `plot_final_configuration`: the robots at the final time, as discs of radius
  r with their heading, the dashed fictitious disc of radius d_bar / 2, and the centroid.
- Fig. 4 `plot_vdot_sigma`: V-dot(t) (a) and the switching string Sigma(t) (b), a raster
  of N rows (black = mode 1).
- Fig. 5 `plot_metrics_over_runs`: kappa, delta and delta~ over time across runs: the
  mean (blue), the min/max band (red), delta* and kappa = 1 (green) and one chosen run
  (black; by default the middle one, the 50th of 100).

Figures are drawn on `matplotlib.figure.Figure` objects with the Agg canvas, so no
display and no global pyplot state is involved.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence
import warnings

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle
import numpy as np
from swarm_clf_controller.analysis import run_params, TimeSeries
from swarm_clf_controller.bag_io import RunData
from swarm_core.params import SwarmParams

__all__ = [
    'default_run_index',
    'plot_final_configuration',
    'plot_metrics_over_runs',
    'plot_vdot_sigma',
    'resample',
]

_DPI = 120


def default_run_index(count: int) -> int:
    """Return the 0-based index of the default chosen run: the 50th of 100, the middle one.

    Args:
        count: Number of runs (>= 1).

    """
    return max(0, (count + 1) // 2 - 1)


def _save(fig: Figure, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=_DPI, format='png')
    return path


def plot_final_configuration(run: RunData, path: str | Path, *,
                             params: SwarmParams | None = None,
                             title: str | None = None) -> Path:
    """Draw Fig. 3, the robots at the last complete pose set, and save it as PNG.

    Args:
        run: A run from `bag_io.read_run` with at least one complete pose set.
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
    fig = Figure(figsize=(6.0, 6.0))
    ax = fig.add_subplot()
    r, r_bar = params.r, params.d_bar / 2.0
    for i, (x, y, theta) in enumerate(poses):
        ax.add_patch(Circle((x, y), r_bar, fill=False, linestyle='--', linewidth=0.6,
                            edgecolor='0.6'))
        ax.add_patch(Circle((x, y), r, facecolor='tab:blue', alpha=0.35,
                            edgecolor='tab:blue', linewidth=1.0))
        ax.plot([x, x + r * math.cos(theta)], [y, y + r * math.sin(theta)], color='k',
                linewidth=1.2)
        if len(poses) <= 30:
            ax.annotate(str(i + 1), (x, y), ha='center', va='center', fontsize=7)
    centroid = poses[:, :2].mean(axis=0)
    ax.plot(*centroid, marker='+', color='tab:red', markersize=12, markeredgewidth=2,
            linestyle='none', label='centroid')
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
    return _save(fig, path)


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
        ax_v.plot(series.t, series.v_dot, color='tab:blue', linewidth=0.8)
    else:
        ax_v.text(0.5, 0.5, 'V-dot not defined (no Lyapunov function for this strategy)',
                  ha='center', va='center', transform=ax_v.transAxes)
    ax_v.axhline(0.0, color='0.5', linewidth=0.5)
    ax_v.set_ylabel(r'$\dot V$')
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
    return _save(fig, path)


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
    panels = (('kappa', r'(a) cluster metric $\kappa$', 1.0, r'$\kappa = 1$'),
              ('delta', r'(b) dispersion metric $\delta$', ds, r'$\delta^*$'),
              ('delta_tilde', r'(c) modified dispersion metric $\tilde\delta$', ds,
               r'$\delta^*$'))
    for ax, (name, label, green, green_label) in zip(axes, panels):
        stack = np.stack([resample(s, name, grid) for s in series])
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', RuntimeWarning)
            mean = np.nanmean(stack, axis=0)
            low = np.nanmin(stack, axis=0)
            high = np.nanmax(stack, axis=0)
        ax.fill_between(grid, low, high, color='tab:red', alpha=0.12, linewidth=0)
        ax.plot(grid, low, color='tab:red', linewidth=0.8, label='min / max')
        ax.plot(grid, high, color='tab:red', linewidth=0.8)
        ax.plot(grid, mean, color='tab:blue', linewidth=1.4,
                label=f'mean of {len(series)} runs')
        if green is not None:
            ax.axhline(green, color='tab:green', linewidth=1.2, label=green_label)
        pick = series[chosen]
        ax.plot(pick.t, getattr(pick, name), color='k', linewidth=1.0,
                label=f'run {chosen + 1} ({pick.name})')
        ax.set_title(label, fontsize=9)
        ax.grid(True, linewidth=0.3)
        ax.legend(loc='upper right', fontsize=7)
    axes[0].set_ylim(0.0, 1.05)
    axes[-1].set_xlabel('t [s]')
    fig.suptitle(title or 'Performance metrics over time', fontsize=10)
    fig.tight_layout()
    return _save(fig, path)
