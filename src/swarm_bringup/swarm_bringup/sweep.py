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
of ``swarm_analyze`` (`swarm_analysis.summary`, ``swarm_clf.summary/1``) plus the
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

The parts: `swarm_bringup.sweep_grid` (Grid, Cell, the designs), `sweep_runners`
(RUNNERS, run_cell), `sweep_schedule` (serial or on Dask), `sweep_store` (the resumable
cell files) and `sweep_outputs` (table, sweep.json, plots); this module is the command
line.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import sys
import time
from typing import Any, Sequence

from swarm_bringup.cli_types import arena
from swarm_bringup.sweep_grid import build_cells, Cell, DIRECTIONS, Grid, strategy_names
from swarm_bringup.sweep_outputs import write_outputs
from swarm_bringup.sweep_runners import RUNNERS
from swarm_bringup.sweep_schedule import run_sweep
from swarm_bringup.sweep_store import CellStore
from swarm_core.initial import ARENA_HEIGHT, ARENA_WIDTH
from swarm_core.params import SwarmClfError

__all__ = ['build_parser', 'grid_from_args', 'main']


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
    parser.add_argument('--arena', type=arena, default=(ARENA_WIDTH, ARENA_HEIGHT),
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
    store = CellStore(out)
    pending = sum(not store.finished(c) for c in cells)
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
