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

"""``swarm_sweep``: a grid of studies, strategies x N x T x delay x loss x noise x seeds.

A *cell* is one point of the grid: a strategy (``clf_ca+comp`` is clf_ca with the
delay-compensating prediction of `swarm_core.links.Compensator`), N, the period T, the
link settings (delay and loss on the poses, the bits or both, pose noise) and the runs
over seeds ``seed .. seed + runs - 1`` (initial poses as `swarm_experiment` draws them:
uniform in the arena, d_bar apart; the links' random streams use the same seed per run).
Each cell is run by a *runner* (`RUNNERS`; ``core``: the pure core's batched rollout,
`swarm_core.rollout.rollout_batch`, with the links) and gives one summary in the schema
of ``swarm_analyze`` (`swarm_analysis.analysis`, ``swarm_clf.summary/1``) plus the
cell's coordinates under ``"cell"``, written atomically (compact JSON) to
``OUT/cells/<cell key>.json`` as soon as the cell is done. A second run with the same
grid skips every cell whose file exists, so an interrupted sweep resumes where it
stopped. Then one table (``table.md``, ``table.csv``), every cell in ``sweep.json`` and
the plots: eta and time to kappa = 1 against delay, loss, noise and T, and collisions
against delay (``eta_vs_<axis>.png``, ``collisions_vs_delay.png``), each at the first
value of the other axes.

Designs: ``grid`` is the full product of the axes; ``star`` runs, for each strategy, the
first value of every axis and then each axis's other values alone (far fewer cells,
what the plots show). A compensated cell without delay or loss is the plain cell (the
prediction changes nothing there), so it is run once.

Cells run on Dask distributed: a LocalCluster of ``--workers`` processes by default
(nothing to set up), ``--scheduler ADDRESS`` for a running cluster (its workers need
this workspace installed), ``--workers 0`` in this process. Results are the same bit
for bit whichever way (the core is deterministic). The runner is the one boundary
between a cell and how it is simulated: a runner is a module-level function
``f(cell) -> list[RunSummary]`` in `RUNNERS`, so it can be shipped to a worker.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import itertools
import json
import math
import os
from pathlib import Path
import sys
import time
from typing import Any, Callable, Sequence

import numpy as np
from swarm_analysis import figures
from swarm_analysis.analysis import RunSummary, summarize, SUMMARY_SCHEMA
from swarm_analysis.figures import SweepCurve
from swarm_core.geometry import transmit_poses
from swarm_core.initial import ARENA_HEIGHT, ARENA_WIDTH, random_poses_batch
from swarm_core.links import LinkConfig
from swarm_core.metrics import delta_star
from swarm_core.params import SwarmClfError, SwarmParams
from swarm_core.rollout import BatchTrajectory, rollout_batch
from swarm_core.strategies import STRATEGIES, validate_strategy

__all__ = [
    'COMPENSATED',
    'Cell',
    'Grid',
    'RECORDED',
    'RUNNERS',
    'SWEEP_SCHEMA',
    'build_cells',
    'cell_summary',
    'main',
    'run_cell',
    'run_cell_core',
    'run_cell_graph',
    'run_summaries',
    'run_sweep',
    'strategy_names',
]

SWEEP_SCHEMA = 'swarm_clf.sweep/1'

#: Suffix of a strategy name that turns on the delay-compensating prediction.
COMPENSATED = '+comp'

#: Directions a delay or a loss rate applies to.
DIRECTIONS = ('both', 'poses', 'bits')

#: What `rollout_batch` records for a cell's summary (every step).
RECORDED = ('kappa', 'delta', 'delta_tilde', 'eta', 'min_distance', 'collisions',
            'collision_onsets')

_KAPPA_ONE = 1.0 - 1e-12


def strategy_names() -> tuple[str, ...]:
    """Return every strategy name a cell accepts (without the compensation suffix)."""
    return tuple(STRATEGIES)


def _fmt_number(value: float) -> str:
    return f'{value:g}'


@dataclasses.dataclass(frozen=True)
class Cell:
    """One point of the grid with its runs (see the module docstring).

    Attributes:
        strategy: A name of `strategy_names` (the law; its shield as the controller's).
        compensate: The delay-compensating prediction (label ``<strategy>+comp``).
        num_robots: N.
        period: Sampling period T, s.
        pose_delay, bit_delay: Link delays, samples.
        pose_loss, bit_loss: Loss probabilities per message.
        pose_noise: Std of the measured x and y, m.
        heading_noise: Std of the measured theta, rad.
        duration: Simulated time per run, s (steps = floor(duration / T)).
        seed: Seed of the first run; run k uses seed + k (poses and links).
        runs: Number of runs.
        arena: (width, height) of the initial positions, m.
        runner: Name of the runner in `RUNNERS`.

    """

    strategy: str
    compensate: bool = False
    num_robots: int = 6
    period: float = 0.033
    pose_delay: int = 0
    bit_delay: int = 0
    pose_loss: float = 0.0
    bit_loss: float = 0.0
    pose_noise: float = 0.0
    heading_noise: float = 0.0
    duration: float = 40.0
    seed: int = 0
    runs: int = 100
    arena: tuple[float, float] = (ARENA_WIDTH, ARENA_HEIGHT)
    runner: str = 'core'

    def __post_init__(self) -> None:
        """Validate the cell (the link settings through LinkConfig).

        Raises:
            SwarmClfError: Naming what is wrong.

        """
        validate_strategy(self.strategy)
        if self.runner not in RUNNERS:
            raise SwarmClfError('runner', self.runner, 'one of ' + ', '.join(RUNNERS))
        if self.num_robots < 2:
            raise SwarmClfError('num_robots', self.num_robots, 'N >= 2')
        if self.runs < 1:
            raise SwarmClfError('runs', self.runs, 'runs >= 1')
        if not (self.duration > 0 and self.period > 0
                and math.floor(self.duration / self.period + 1e-9) >= 1):
            raise SwarmClfError('duration/period', (self.duration, self.period),
                                'period > 0 and duration >= period')
        object.__setattr__(self, 'arena', tuple(float(a) for a in self.arena))
        self.links()
        self.params()

    @property
    def label(self) -> str:
        """Return the strategy as the tables show it (``clf_ca+comp`` when compensated)."""
        return self.strategy + (COMPENSATED if self.compensate else '')

    @property
    def steps(self) -> int:
        """Return the number of periods per run."""
        return int(math.floor(self.duration / self.period + 1e-9))

    def params(self) -> SwarmParams:
        """Return the robot parameters (Table 1 with this period)."""
        return SwarmParams(T=self.period)

    def links(self) -> LinkConfig:
        """Return the link settings of run 0 (run k: seed + k)."""
        return LinkConfig(pose_delay=self.pose_delay, bit_delay=self.bit_delay,
                          pose_loss=self.pose_loss, bit_loss=self.bit_loss,
                          pose_noise=self.pose_noise, heading_noise=self.heading_noise,
                          compensate=self.compensate, seed=self.seed)

    def canonical(self) -> Cell:
        """Return the cell that runs the same: compensation off where it changes nothing."""
        if self.compensate and not (self.pose_delay or self.bit_delay or self.pose_loss):
            return dataclasses.replace(self, compensate=False)
        return self

    @property
    def key(self) -> str:
        """Return a file-name-safe key naming every setting of the cell."""
        parts = [self.label.replace('+', '-'), f'n{self.num_robots}',
                 f'T{_fmt_number(self.period)}', f'pd{self.pose_delay}',
                 f'bd{self.bit_delay}', f'pl{_fmt_number(self.pose_loss)}',
                 f'bl{_fmt_number(self.bit_loss)}', f'pn{_fmt_number(self.pose_noise)}',
                 f'hn{_fmt_number(self.heading_noise)}', f'd{_fmt_number(self.duration)}',
                 f's{self.seed}x{self.runs}',
                 f'a{_fmt_number(self.arena[0])}x{_fmt_number(self.arena[1])}']
        if self.runner != 'core':
            parts.append(self.runner)
        return '_'.join(parts)

    def to_dict(self) -> dict[str, Any]:
        """Return the cell as a JSON-ready dict (with its label and key)."""
        out = dataclasses.asdict(self)
        out['arena'] = list(self.arena)
        out['label'] = self.label
        out['key'] = self.key
        return out

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> Cell:
        """Build a cell from `to_dict` output."""
        fields = {f.name for f in dataclasses.fields(cls)}
        kwargs = {k: v for k, v in values.items() if k in fields}
        kwargs['arena'] = tuple(kwargs.get('arena', (ARENA_WIDTH, ARENA_HEIGHT)))
        return cls(**kwargs)


# -- runners ----------------------------------------------------------------------------


def run_summaries(out: BatchTrajectory, cell: Cell,
                  strategy: str | None = None) -> list[RunSummary]:
    """Return one RunSummary per run of a batched rollout recorded every step.

    Args:
        out: `rollout_batch` output with `record_every=1` and at least the metrics of
            `RECORDED` (kappa, delta, delta_tilde, eta, min_distance, collisions,
            collision_onsets).
        cell: The cell the runs belong to.
        strategy: The runs' strategy label (default `cell.label`).

    Returns:
        Summaries in the schema of `swarm_analysis.analysis.RunSummary` (times
        from the run start, k T; collisions: pairs starting to overlap).

    """
    m = out.metrics
    # Sample times as the graph stamps them (k T in integer nanoseconds) and the analysis
    # reads them back, so the numbers equal the graph's to the last digit.
    times = (out.record_steps * int(round(cell.period * 1e9))) * 1e-9
    star = delta_star(cell.num_robots)
    runs = []
    for b in range(out.final_poses.shape[0]):
        hits = np.nonzero(m['kappa'][:, b] >= _KAPPA_ONE)[0]
        seed = cell.seed + b
        runs.append(RunSummary(
            path=f'{cell.runner}/{cell.label}/seed_{seed}', name=f'seed_{seed}',
            strategy=cell.label if strategy is None else strategy,
            num_robots=cell.num_robots, seed=seed, steps=int(len(times)),
            duration=float(times[-1] - times[0]),
            kappa=float(m['kappa'][-1, b]), delta=float(m['delta'][-1, b]),
            delta_tilde=float(m['delta_tilde'][-1, b]), eta=float(m['eta'][-1, b]),
            delta_star=star,
            time_to_kappa1=float(times[hits[0]]) if hits.size else math.nan,
            collisions=int(m['collision_onsets'][:, b].sum()),
            collision_steps=int((m['collisions'][:, b] > 0).sum()),
            min_distance=float(m['min_distance'][:, b].min()),
            metrics_checked=0, metrics_mismatches=0, complete=True, warnings=()))
    return runs


def run_cell_core(cell: Cell) -> list[RunSummary]:
    """Run a cell through the pure core: one batched rollout of all its runs.

    The controller sees the poses as a PoseStamped carries them
    (`swarm_core.geometry.transmit_poses`), so an ideal-link cell reproduces the runs of
    the lockstep graph bit for bit.

    Returns:
        One RunSummary per run, in seed order.

    """
    params = cell.params()
    poses0 = random_poses_batch(cell.runs, cell.num_robots, seed=cell.seed,
                                width=cell.arena[0], height=cell.arena[1], params=params)
    links = cell.links()
    out = rollout_batch(poses0, params, cell.strategy, cell.steps, record_every=1,
                        metrics=RECORDED, observe=transmit_poses,
                        links=None if links.ideal else links)
    return run_summaries(out, cell)


def run_cell_graph(cell: Cell) -> list[RunSummary]:
    """Run a cell through the ROS node graph in lockstep, one run after the other.

    Each run is `swarm_bringup.lockstep.run_graph` with the cell's links in the
    controller node (`GraphConfig.links`, run k: link seed + k), recorded to a bag in a
    temporary folder and summarised from it (`analysis.summarize_run`), on a ROS domain
    this process holds for itself (`swarm_ros.domains`), so the workers of a Dask
    cluster do not mix. Noise-free cells equal the core runner bit for bit (the graph's
    links are the core's, tests in test/test_graph_inprocess.py).

    Returns:
        One RunSummary per run, in seed order.

    """
    import shutil
    import tempfile

    from swarm_bringup.lockstep import run_graph
    from swarm_analysis.analysis import summarize_run
    from swarm_analysis.bag_io import read_run
    from swarm_ros.domains import hold_process_domain
    from swarm_ros.wiring import GraphConfig

    hold_process_domain()
    params = cell.params()
    links = cell.links()
    folder = tempfile.mkdtemp(prefix='swarm_sweep_')
    runs = []
    try:
        for k in range(cell.runs):
            seed = cell.seed + k
            config = GraphConfig(
                num_robots=cell.num_robots, strategy=cell.strategy, seed=seed,
                duration=cell.steps * cell.period, params=params, arena=tuple(cell.arena),
                transport='batched', bag_dir=folder, run_name=f'seed_{seed}',
                links=None if links.ideal else links.replace(seed=links.seed + k))
            result = run_graph(config, log_level='error')
            summary = summarize_run(read_run(result.bag_path))
            runs.append(dataclasses.replace(
                summary, strategy=cell.label, path=f'graph/{cell.label}/seed_{seed}',
                name=f'seed_{seed}'))
            shutil.rmtree(result.bag_path, ignore_errors=True)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return runs


#: name -> runner f(cell) -> list[RunSummary]; module-level functions, so Dask can ship
#: them to a worker: the pure core's batched rollout, or the ROS graph in lockstep.
RUNNERS: dict[str, Callable[[Cell], list[RunSummary]]] = {
    'core': run_cell_core, 'graph': run_cell_graph}


def cell_summary(cell: Cell, runs: Sequence[RunSummary]) -> dict[str, Any]:
    """Return the cell's summary document: the ``swarm_clf.summary/1`` schema + "cell"."""
    doc = summarize(list(runs)).as_dict()
    doc['cell'] = cell.to_dict()
    return doc


def run_cell(cell: Cell) -> dict[str, Any]:
    """Run one cell with its runner and return its summary document (what a task does)."""
    start = time.perf_counter()
    doc = cell_summary(cell, RUNNERS[cell.runner](cell))
    doc['cell']['wall_time'] = time.perf_counter() - start
    return doc


# -- the grid ---------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Grid:
    """The axes of a sweep (see the module docstring); the first value is the baseline.

    Attributes:
        strategies: Strategy labels (``<name>`` or ``<name>+comp``).
        num_robots: Values of N.
        periods: Values of T, s.
        delays: Delays, samples, applied to `delay_on`.
        losses: Loss probabilities, applied to `loss_on`.
        noises: Pose noise std on x and y, m.
        delay_on: 'both', 'poses' or 'bits'.
        loss_on: 'both', 'poses' or 'bits'.
        heading_noise: Std of the measured theta, rad (every cell).
        design: 'grid' (full product) or 'star' (one axis at a time).
        duration, seed, runs, arena, runner: As in `Cell`.

    """

    strategies: tuple[str, ...] = ('clf_ca', 'clf_predictive')
    num_robots: tuple[int, ...] = (6,)
    periods: tuple[float, ...] = (0.033,)
    delays: tuple[int, ...] = (0,)
    losses: tuple[float, ...] = (0.0,)
    noises: tuple[float, ...] = (0.0,)
    delay_on: str = 'both'
    loss_on: str = 'both'
    heading_noise: float = 0.0
    design: str = 'grid'
    duration: float = 40.0
    seed: int = 0
    runs: int = 100
    arena: tuple[float, float] = (ARENA_WIDTH, ARENA_HEIGHT)
    runner: str = 'core'

    def to_dict(self) -> dict[str, Any]:
        """Return the grid as a JSON-ready dict."""
        out = dataclasses.asdict(self)
        return {k: list(v) if isinstance(v, tuple) else v for k, v in out.items()}


#: Axes of a Grid that the plots put on the x axis: (file name part, axis label).
AXES = {'delays': ('delay', 'delay [samples]'), 'losses': ('loss', 'loss probability'),
        'noises': ('noise', 'pose noise std [m]'), 'periods': ('T', 'T [s]')}
_NUMERIC_AXES = ('num_robots', 'periods', 'delays', 'losses', 'noises')


def _parse_label(label: str) -> tuple[str, bool]:
    if label.endswith(COMPENSATED):
        return label[:-len(COMPENSATED)], True
    return label, False


def _cell_at(grid: Grid, label: str, values: dict[str, Any]) -> Cell:
    strategy, compensate = _parse_label(label)
    delay, loss = values['delays'], values['losses']
    if grid.delay_on not in DIRECTIONS:
        raise SwarmClfError('delay_on', grid.delay_on, 'one of ' + ', '.join(DIRECTIONS))
    if grid.loss_on not in DIRECTIONS:
        raise SwarmClfError('loss_on', grid.loss_on, 'one of ' + ', '.join(DIRECTIONS))
    return Cell(strategy=strategy, compensate=compensate, num_robots=values['num_robots'],
                period=values['periods'],
                pose_delay=delay if grid.delay_on in ('both', 'poses') else 0,
                bit_delay=delay if grid.delay_on in ('both', 'bits') else 0,
                pose_loss=loss if grid.loss_on in ('both', 'poses') else 0.0,
                bit_loss=loss if grid.loss_on in ('both', 'bits') else 0.0,
                pose_noise=values['noises'], heading_noise=grid.heading_noise,
                duration=grid.duration, seed=grid.seed, runs=grid.runs, arena=grid.arena,
                runner=grid.runner).canonical()


def _points(grid: Grid) -> list[dict[str, Any]]:
    axes = {name: tuple(getattr(grid, name)) for name in _NUMERIC_AXES}
    for name, values in axes.items():
        if not values:
            raise SwarmClfError(name, values, 'at least one value')
    if grid.design == 'grid':
        return [dict(zip(axes, combo)) for combo in itertools.product(*axes.values())]
    if grid.design != 'star':
        raise SwarmClfError('design', grid.design, 'grid or star')
    base = {name: values[0] for name, values in axes.items()}
    points = [base]
    for name, values in axes.items():
        points += [{**base, name: v} for v in values[1:]]
    return points


def build_cells(grid: Grid) -> list[Cell]:
    """Return the distinct cells of a grid, in grid order.

    Raises:
        SwarmClfError: For an empty axis, an unknown design, direction or strategy, or
            an invalid setting (named).

    """
    if not grid.strategies:
        raise SwarmClfError('strategies', grid.strategies, 'at least one strategy')
    cells: dict[str, Cell] = {}
    for label in grid.strategies:
        for point in _points(grid):
            cell = _cell_at(grid, label, point)
            cells.setdefault(cell.key, cell)
    return list(cells.values())


def _cost(cell: Cell) -> float:
    """Return a rough relative cost, to start the longest cells first."""
    factor = 4.0 if cell.strategy == 'clf_predictive' else 1.0
    return factor * cell.runs * cell.steps * cell.num_robots ** 2


# -- running ----------------------------------------------------------------------------


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f'.{path.name}.{os.getpid()}.tmp')
    tmp.write_text(text, encoding='utf-8')
    os.replace(tmp, path)


def _cell_path(out: Path, cell: Cell) -> Path:
    return out / 'cells' / f'{cell.key}.json'


def _finished(path: Path, cell: Cell) -> bool:
    try:
        doc = json.loads(path.read_text(encoding='utf-8'))
    except (OSError, ValueError):
        return False
    stored = dict(doc.get('cell', {}))
    stored.pop('wall_time', None)
    return doc.get('schema') == SUMMARY_SCHEMA and stored == cell.to_dict()


def run_sweep(cells: Sequence[Cell], out: str | Path, *, workers: int = 2,
              scheduler: str | None = None,
              progress: Callable[[Cell, dict[str, Any], int, int], None] | None = None
              ) -> list[dict[str, Any]]:
    """Run the cells that have no summary file yet, writing each as it finishes.

    Args:
        cells: Cells to run.
        out: Output folder; summaries go to OUT/cells/<key>.json.
        workers: Worker processes of the LocalCluster; 0 runs the cells here, serially.
        scheduler: Address of a Dask scheduler to use instead of a LocalCluster.
        progress: Called as progress(cell, summary, done, total) after each new cell.

    Returns:
        The summary documents of all cells, in the order of `cells`.

    """
    out = Path(out)
    (out / 'cells').mkdir(parents=True, exist_ok=True)
    todo = [c for c in cells if not _finished(_cell_path(out, c), c)]
    todo.sort(key=_cost, reverse=True)
    total = len(todo)

    def done(cell: Cell, doc: dict[str, Any], count: int) -> None:
        _write_atomic(_cell_path(out, cell),
                      json.dumps(doc, separators=(',', ':'), allow_nan=False) + '\n')
        if progress is not None:
            progress(cell, doc, count, total)

    if todo and scheduler is None and workers == 0:
        for count, cell in enumerate(todo, 1):
            done(cell, run_cell(cell), count)
    elif todo:
        from distributed import as_completed, Client, LocalCluster
        cluster = None
        if scheduler is None:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = Client(cluster)
        else:
            client = Client(scheduler)
        try:
            futures = {client.submit(run_cell, cell, key=f'swarm-cell-{cell.key}',
                                     pure=False): cell for cell in todo}
            for count, future in enumerate(as_completed(futures), 1):
                done(futures[future], future.result(), count)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    return [json.loads(_cell_path(out, c).read_text(encoding='utf-8')) for c in cells]


# -- table and plots --------------------------------------------------------------------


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
    base = {name: tuple(getattr(grid, name))[0] for name in _NUMERIC_AXES}
    out: dict[str, list[tuple[float, dict[str, Any]]]] = {}
    for label in grid.strategies:
        points = []
        for value in getattr(grid, axis):
            cell = _cell_at(grid, label, {**base, axis: value})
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
    the one plotting module (`swarm_analysis.figures`).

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
        written.append(figures.plot_sweep_axis(
            _curves(series), out / f'eta_vs_{part}.png',
            xlabel=xlabel + ('' if on is None else f' (on {on})'),
            title=f'Sweep: {xlabel.split(" [")[0]}', subtitle=subtitle, paper_eta=paper))
    series = _series(docs, grid, 'delays')
    if series:
        written.append(figures.plot_collisions(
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
    _write_atomic(path, json.dumps(sweep, indent=2, allow_nan=False) + '\n')
    paths = [path, *write_table(docs, out)]
    if plots:
        paths += write_plots(docs, grid, out)
    return paths


# -- command line -----------------------------------------------------------------------


def _arena(text: str) -> tuple[float, float]:
    try:
        width, height = (float(v) for v in text.lower().split('x'))
    except ValueError:
        raise argparse.ArgumentTypeError(f'arena {text!r}: use WIDTHxHEIGHT in m, e.g. 3.2x2.0')
    return width, height


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``swarm_sweep``."""
    parser = argparse.ArgumentParser(
        prog='swarm_sweep', description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog='example: swarm_sweep --strategies clf_ca clf_ca+comp --delays 0 1 2 4 '
               '--runs 50 --out sweeps/delay')
    parser.add_argument('--strategies', nargs='+', default=['clf_ca', 'clf_predictive'],
                        help='strategies, <name> or <name>+comp (compensated); names: '
                             + ', '.join(strategy_names()) + ' (clf_ca clf_predictive)')
    parser.add_argument('--num-robots', '-n', nargs='+', type=int, default=[6],
                        help='values of N (6)')
    parser.add_argument('--periods', nargs='+', type=float, default=[0.033],
                        help='values of T, s (0.033)')
    parser.add_argument('--delays', nargs='+', type=int, default=[0],
                        help='link delays, samples (0)')
    parser.add_argument('--delay-on', choices=DIRECTIONS, default='both',
                        help='which direction the delay applies to (both)')
    parser.add_argument('--losses', nargs='+', type=float, default=[0.0],
                        help='loss probabilities per message (0)')
    parser.add_argument('--loss-on', choices=DIRECTIONS, default='both',
                        help='which direction the loss applies to (both)')
    parser.add_argument('--noises', nargs='+', type=float, default=[0.0],
                        help='pose noise std on x and y, m (0)')
    parser.add_argument('--heading-noise', type=float, default=0.0,
                        help='pose noise std on theta in every cell, rad (0)')
    parser.add_argument('--design', choices=('grid', 'star'), default='grid',
                        help='grid: every combination; star: the first values, then one '
                             'axis at a time (grid)')
    parser.add_argument('--runs', type=int, default=100, help='runs (seeds) per cell (100)')
    parser.add_argument('--seed', type=int, default=0, help='seed of run 0; run k: seed + k')
    parser.add_argument('--duration', type=float, default=40.0, help='seconds per run (40)')
    parser.add_argument('--arena', type=_arena, default=(ARENA_WIDTH, ARENA_HEIGHT),
                        metavar='WxH', help='initial positions uniform in it, m (3.2x2.0)')
    parser.add_argument('--runner', choices=tuple(RUNNERS), default='core',
                        help='how a cell is simulated (core: batched rollout)')
    parser.add_argument('--out', default='sweep', help='output folder (sweep)')
    parser.add_argument('--workers', type=int, default=2,
                        help='processes of the local Dask cluster; 0: run here (2)')
    parser.add_argument('--scheduler', default=None,
                        help='address of a Dask scheduler (tcp://host:8786) instead of a '
                             'local cluster')
    parser.add_argument('--no-plots', action='store_true', help='skip the plots')
    parser.add_argument('-q', '--quiet', action='store_true', help='no progress lines')
    return parser


def grid_from_args(args: argparse.Namespace) -> Grid:
    """Return the Grid of parsed ``swarm_sweep`` arguments."""
    return Grid(strategies=tuple(args.strategies), num_robots=tuple(args.num_robots),
                periods=tuple(args.periods), delays=tuple(args.delays),
                losses=tuple(args.losses), noises=tuple(args.noises),
                delay_on=args.delay_on, loss_on=args.loss_on,
                heading_noise=args.heading_noise, design=args.design,
                duration=args.duration, seed=args.seed, runs=args.runs,
                arena=tuple(args.arena), runner=args.runner)


def _progress(cell: Cell, doc: dict[str, Any], count: int, total: int) -> None:
    group = doc['groups'][0]
    eta = group['eta']['mean']
    print(f'[{count}/{total}] {cell.key}: eta {eta if eta is None else round(eta, 2)} %, '
          f'kappa = 1 in {group["runs_kappa1"]}/{group["runs"]}, collisions '
          f'{group["collisions_total"]} ({doc["cell"]["wall_time"]:.1f} s)', flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``swarm_sweep``."""
    args = build_parser().parse_args(argv)
    start = time.perf_counter()
    try:
        grid = grid_from_args(args)
        cells = build_cells(grid)
        if args.workers < 0:
            raise SwarmClfError('workers', args.workers, '0 (here) or more processes')
    except SwarmClfError as exc:
        print(f'swarm_sweep: {exc}', file=sys.stderr)
        return 2
    out = Path(args.out)
    pending = sum(not _finished(_cell_path(out, c), c) for c in cells)
    print(f'{len(cells)} cells ({len(cells) - pending} already done) -> {out}; load '
          f'average {os.getloadavg()[0]:.2f}', flush=True)
    docs = run_sweep(cells, out, workers=args.workers, scheduler=args.scheduler,
                     progress=None if args.quiet else _progress)
    paths = write_outputs(docs, grid, out, plots=not args.no_plots)
    print(Path(out / 'table.md').read_text(encoding='utf-8'))
    print(f'{len(cells)} cells in {time.perf_counter() - start:.1f} s wall; written: '
          + ', '.join(str(p) for p in paths))
    return 0


if __name__ == '__main__':
    sys.exit(main())
