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

"""Figures of a sweep: eta, time to kappa = 1 and collisions along one axis (Agg; no rclpy).

- `plot_sweep_axis`: final eta (mean and the 10-90 % band, symmetric log scale) with
  delta* (eta = 0) and the paper's eta, above the mean time to kappa = 1 of the runs that
  reach it, against one sweep axis (one `SweepCurve` per strategy).
- `plot_collisions`: the runs with a collision [%] above the collision events per run.

Drawn in the style of `swarm_analysis.figures` (`swarm_core.style`, the Agg canvas, no
global pyplot state) and saved with its `figures.save_figure`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import NamedTuple, Sequence

from matplotlib.figure import Figure
import numpy as np
from swarm_analysis.figures import save_figure
from swarm_core import style

__all__ = [
    'SweepCurve',
    'plot_collisions',
    'plot_sweep_axis',
]


class SweepCurve(NamedTuple):
    """One strategy's values along a sweep axis (the arrays share the axis values `x`).

    Attributes:
        label: The strategy as the legend shows it.
        x: Axis values.
        eta_mean: Mean final eta [%].
        eta_low: 10th percentile of the final eta [%].
        eta_high: 90th percentile of the final eta [%].
        time_to_kappa1: Mean time to kappa = 1 of the runs that reach it [s].
        reached: Text at each point where not every run reached kappa = 1 ('' elsewhere).
        collision_share: Runs with a collision [%].
        collision_events: Collision events (a pair starting to overlap) per run.

    """

    label: str
    x: np.ndarray
    eta_mean: np.ndarray
    eta_low: np.ndarray
    eta_high: np.ndarray
    time_to_kappa1: np.ndarray
    reached: Sequence[str]
    collision_share: np.ndarray
    collision_events: np.ndarray


def plot_sweep_axis(curves: Sequence[SweepCurve], path: str | Path, *, xlabel: str,
                    title: str, subtitle: str, paper_eta: float | None = None) -> Path:
    """Draw eta and time to kappa = 1 against one sweep axis, as PNG.

    (a) final eta [%]: mean, and the band from the 10th to the 90th percentile (symmetric
    log scale), with delta* (eta = 0) and, if given, the paper's eta; (b) mean time to
    kappa = 1 [s] of the runs that reach it.

    Args:
        curves: One per strategy.
        path: PNG file to write.
        xlabel: Axis label with its unit.
        title: Figure title.
        subtitle: What the runs are (N, runs, duration), for the panel titles.
        paper_eta: The paper's Table 2 eta [%] to draw, or None.

    Returns:
        The path written.

    """
    fig = Figure(figsize=(7.0, 6.5))
    ax_eta, ax_time = fig.subplots(2, 1, sharex=True)
    lowest = 0.0
    for curve in curves:
        line, = ax_eta.plot(curve.x, curve.eta_mean, marker='o', markersize=3,
                            linewidth=1.2, label=curve.label)
        ax_eta.fill_between(curve.x, curve.eta_low, curve.eta_high, color=line.get_color(),
                            alpha=0.12, linewidth=0)
        lowest = min(lowest, float(np.nanmin(curve.eta_low)))
        ax_time.plot(curve.x, curve.time_to_kappa1, marker='o', markersize=3, linewidth=1.2,
                     label=curve.label, color=line.get_color())
        for xi, ti, text in zip(curve.x, curve.time_to_kappa1, curve.reached):
            if text and math.isfinite(ti):
                ax_time.annotate(text, (xi, ti), fontsize=6, textcoords='offset points',
                                 xytext=(2, 3), color=line.get_color())
    if paper_eta is not None:
        ax_eta.axhline(paper_eta, color='tab:gray', linestyle='--', linewidth=0.9,
                       label="paper's Table 2 (CLF, T = 0.033 s)")
    ax_eta.axhline(0.0, color=style.REFERENCE_COLOR, linewidth=1.2,
                   label=r'$\delta^*$ ($\eta$ = 0)')
    ax_eta.set_yscale('symlog', linthresh=1.0)
    ax_eta.set_ylim(bottom=1.1 * lowest)
    ax_eta.set_ylabel(r'final $\eta$ [%]')
    ax_eta.set_title(rf'(a) dispersion error $\eta$, {subtitle}: mean, 10-90 % band',
                     fontsize=9)
    ax_time.set_ylabel(r'time to $\kappa$ = 1 [s] (mean)')
    ax_time.set_title(r'(b) time to $\kappa$ = 1 (runs that reach it; count where '
                      'not all do)', fontsize=9)
    ax_time.set_xlabel(xlabel)
    for ax in (ax_eta, ax_time):
        ax.grid(True, linewidth=0.3)
        ax.legend(loc='best', fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_collisions(curves: Sequence[SweepCurve], path: str | Path, *, xlabel: str,
                    subtitle: str) -> Path:
    """Draw the runs with a collision [%] and the collision events per run, as PNG.

    Args:
        curves: One per strategy (their collision arrays).
        path: PNG file to write.
        xlabel: Axis label with its unit (e.g. the delay [samples]).
        subtitle: What the runs are, for the panel titles.

    Returns:
        The path written.

    """
    fig = Figure(figsize=(7.0, 6.0))
    ax_runs, ax_events = fig.subplots(2, 1, sharex=True)
    for curve in curves:
        line, = ax_runs.plot(curve.x, curve.collision_share, marker='o', markersize=3,
                             linewidth=1.2, label=curve.label)
        ax_events.plot(curve.x, curve.collision_events, marker='o', markersize=3,
                       linewidth=1.2, label=curve.label, color=line.get_color())
    ax_runs.set_ylabel('runs with a collision [%]')
    ax_runs.set_title(f'(a) runs in which two bodies overlapped (closer than 2 r), '
                      f'{subtitle}', fontsize=9)
    ax_events.set_yscale('symlog', linthresh=1.0)
    ax_events.set_ylim(bottom=0.0)
    ax_events.set_ylabel('collision events per run')
    ax_events.set_title('(b) collision events (a pair starting to overlap) per run',
                        fontsize=9)
    ax_events.set_xlabel(xlabel)
    for ax in (ax_runs, ax_events):
        ax.grid(True, linewidth=0.3)
        ax.legend(loc='best', fontsize=7)
    fig.suptitle(f'Sweep: collisions against the {xlabel.split(" [")[0]}', fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)
