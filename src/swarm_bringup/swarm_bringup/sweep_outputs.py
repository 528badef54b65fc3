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

"""A sweep's outputs: sweep.json, the table (table.md, table.csv) and the plots' data.

``sweep.json`` holds every cell's coordinates and group summary (schema `SWEEP_SCHEMA`);
the table one row per cell; the plots eta and time to kappa = 1 against delay, loss,
noise and T, and collisions against delay (``eta_vs_<axis>.png``,
``collisions_vs_delay.png``), each at the first value of the other axes, drawn by the
one plotting module (`swarm_analysis.sweep_figures`) from the curves computed here.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np
from swarm_analysis import sweep_figures
from swarm_analysis.sweep_figures import SweepCurve
from swarm_bringup.sweep_grid import AXES, cell_at, COMPENSATED, Grid, NUMERIC_AXES
from swarm_bringup.sweep_store import write_atomic

__all__ = ['SWEEP_SCHEMA', 'write_outputs', 'write_plots', 'write_table']


#: Schema of sweep.json.
SWEEP_SCHEMA = 'swarm_clf.sweep/1'


_TABLE_FIELDS = ('label', 'num_robots', 'period', 'pose_delay', 'bit_delay', 'pose_loss',
                 'bit_loss', 'pose_noise', 'runs', 'eta_mean', 'eta_std',
                 'delta_tilde_mean', 'time_to_kappa1_mean', 'runs_kappa1',
                 'collisions_total', 'runs_with_collision', 'min_distance_min', 'wall_time')


def _row(doc: dict[str, Any]) -> dict[str, Any]:
    cell, group = doc['cell'], doc['groups'][0]
    return {'label': cell['label'], 'num_robots': cell['num_robots'],
            'period': cell['period'], 'pose_delay': cell['pose_delay'],
            'bit_delay': cell['bit_delay'], 'pose_loss': cell['pose_loss'],
            'bit_loss': cell['bit_loss'], 'pose_noise': cell['pose_noise'],
            'runs': group['runs'], 'eta_mean': group['eta']['mean'],
            'eta_std': group['eta']['std'], 'delta_tilde_mean': group['delta_tilde']['mean'],
            'time_to_kappa1_mean': group['time_to_kappa1']['mean'],
            'runs_kappa1': group['runs_kappa1'], 'collisions_total': group['collisions_total'],
            'runs_with_collision': group['runs_with_collision'],
            'min_distance_min': group['min_distance']['min'],
            'wall_time': cell.get('wall_time')}


def _cell_text(value: Any, digits: int = 4) -> str:
    if value is None:
        return '-'
    if isinstance(value, float):
        return f'{value:.{digits}g}'
    return str(value)


def write_table(docs: Sequence[dict[str, Any]], out: str | Path) -> tuple[Path, Path]:
    """Write table.csv and table.md: one row per cell; return both paths."""
    out = Path(out)
    rows = [_row(d) for d in docs]
    csv_path = out / 'table.csv'
    with csv_path.open('w', newline='', encoding='utf-8') as f:
        writer = csv.DictWriter(f, fieldnames=list(_TABLE_FIELDS))
        writer.writeheader()
        for row in rows:
            writer.writerow({k: '' if row[k] is None else row[k] for k in _TABLE_FIELDS})
    head = ('strategy', 'N', 'T [s]', 'delay poses/bits', 'loss poses/bits', 'noise [m]',
            'runs', 'eta % (std)', 'delta~', 't(kappa=1) [s]', 'kappa = 1',
            'collisions (runs)', 'min distance [m]')
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    for r in rows:
        lines.append('| ' + ' | '.join((
            r['label'], str(r['num_robots']), _cell_text(r['period']),
            f'{r["pose_delay"]}/{r["bit_delay"]}',
            f'{_cell_text(r["pose_loss"])}/{_cell_text(r["bit_loss"])}',
            _cell_text(r['pose_noise']), str(r['runs']),
            f'{_cell_text(r["eta_mean"])} ({_cell_text(r["eta_std"], 3)})',
            _cell_text(r['delta_tilde_mean']), _cell_text(r['time_to_kappa1_mean']),
            f'{r["runs_kappa1"]}/{r["runs"]}',
            f'{r["collisions_total"]} ({r["runs_with_collision"]})',
            _cell_text(r['min_distance_min']))) + ' |')
    md_path = out / 'table.md'
    md_path.write_text('\n'.join(lines) + '\n', encoding='utf-8')
    return csv_path, md_path


def _series(docs: Sequence[dict[str, Any]], grid: Grid, axis: str
            ) -> dict[str, list[tuple[float, dict[str, Any]]]]:
    """Per strategy label: (axis value, cell summary) at the other axes' first values.

    A compensated strategy is left out where no cell of it differs from the plain
    strategy's (no delay and no loss along the axis: the same cells).
    """
    by_key = {d['cell']['key']: d for d in docs}
    base = {name: tuple(getattr(grid, name))[0] for name in NUMERIC_AXES}
    out: dict[str, list[tuple[float, dict[str, Any]]]] = {}
    for label in grid.strategies:
        points = []
        for value in getattr(grid, axis):
            cell = cell_at(grid, label, {**base, axis: value})
            doc = by_key.get(cell.key)
            if doc is not None:
                points.append((float(value), doc))
        if len(points) > 1 and (not label.endswith(COMPENSATED)
                                or any(p[1]['cell']['compensate'] for p in points)):
            out[label] = points
    return out


def _stat(doc: dict[str, Any], name: str, stat: str) -> float:
    value = doc['groups'][0][name][stat]
    return math.nan if value is None else float(value)


def _quantiles(doc: dict[str, Any], name: str, q: Sequence[float]) -> np.ndarray:
    values = np.array([r[name] for r in doc['runs'] if r[name] is not None], dtype=float)
    return np.quantile(values, q) if values.size else np.full(len(q), np.nan)


def _curves(series: dict[str, list[tuple[float, dict[str, Any]]]]) -> list[SweepCurve]:
    """Return the plotted values of each strategy's cells along an axis."""
    curves = []
    for label, points in series.items():
        groups = [p[1]['groups'][0] for p in points]
        band = np.array([_quantiles(p[1], 'eta', (0.1, 0.9)) for p in points])
        curves.append(SweepCurve(
            label=label, x=np.array([p[0] for p in points]),
            eta_mean=np.array([_stat(p[1], 'eta', 'mean') for p in points]),
            eta_low=band[:, 0], eta_high=band[:, 1],
            time_to_kappa1=np.array([_stat(p[1], 'time_to_kappa1', 'mean') for p in points]),
            reached=[f'{g["runs_kappa1"]}/{g["runs"]}' if g['runs_kappa1'] != g['runs']
                     else '' for g in groups],
            collision_share=np.array([100.0 * g['runs_with_collision'] / g['runs']
                                      for g in groups]),
            collision_events=np.array([g['collisions_total'] / g['runs'] for g in groups])))
    return curves


def write_plots(docs: Sequence[dict[str, Any]], grid: Grid, out: str | Path) -> list[Path]:
    """Write the sweep's plots (PNG) for every axis with more than one value.

    eta_vs_<axis>.png: final eta [%] (mean, 10-90 % band) and the mean time to kappa = 1
    against the axis; collisions_vs_delay.png: runs with a collision [%] and collision
    events per run against the delay. Each at the first value of the other axes, drawn by
    the one plotting module (`swarm_analysis.sweep_figures`).

    Returns:
        The paths written.

    """
    out = Path(out)
    written = []
    base_n = tuple(grid.num_robots)[0]
    subtitle = f'N = {base_n}, {grid.runs} runs, {grid.duration:g} s'
    paper = 20.08 if base_n == 6 and grid.duration == 40.0 else None
    for axis, (part, xlabel) in AXES.items():
        series = _series(docs, grid, axis)
        if not series:
            continue
        on = {'delays': grid.delay_on, 'losses': grid.loss_on}.get(axis)
        written.append(sweep_figures.plot_sweep_axis(
            _curves(series), out / f'eta_vs_{part}.png',
            xlabel=xlabel + ('' if on is None else f' (on {on})'),
            title=f'Sweep: {xlabel.split(" [")[0]}', subtitle=subtitle, paper_eta=paper))
    series = _series(docs, grid, 'delays')
    if series:
        written.append(sweep_figures.plot_collisions(
            _curves(series), out / 'collisions_vs_delay.png',
            xlabel=AXES['delays'][1] + f' (on {grid.delay_on})', subtitle=subtitle))
    return written


def write_outputs(docs: Sequence[dict[str, Any]], grid: Grid, out: str | Path, *,
                  plots: bool = True) -> list[Path]:
    """Write sweep.json, the table and (optionally) the plots; return the paths."""
    out = Path(out)
    sweep = {'schema': SWEEP_SCHEMA, 'grid': grid.to_dict(),
             'cells': [{'cell': d['cell'], 'group': d['groups'][0]} for d in docs]}
    path = out / 'sweep.json'
    write_atomic(path, json.dumps(sweep, indent=2, allow_nan=False) + '\n')
    paths = [path, *write_table(docs, out)]
    if plots:
        paths += write_plots(docs, grid, out)
    return paths
