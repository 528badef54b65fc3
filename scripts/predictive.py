#!/usr/bin/env python3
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

"""The predictive law beside clf_ca in the Table 2 set-up, and what it costs (``make predictive``).

1. clf_ca and clf_predictive (both with the collision shield) at N = 6, 12 and 20: 100
   runs of 40 s each, T = 0.033 s, initial positions uniform in the 3.2 m x 2.0 m arena,
   seeds 0..99 (as ``make table2``), through the pure core as `swarm_sweep` cells (the
   controller sees the poses through the PoseStamped round trip, so clf_ca's N = 6 row is
   the graph's Table 2 to the last digit). Summary in the ``swarm_analyze`` schema:
   OUT/summary.json, summary.csv, runs.csv.
2. Variants of the descent at N = 6 (start string, flip order, the monotone guard):
   OUT/variants/summary.json, summary.csv, runs.csv.
3. The cost of one decision (law and shield, one run, as the controller node makes it)
   against clf_ca's, for N up to 1000, on a spread and on a packed swarm: medians,
   with the load average (the machine is shared).

Everything goes into OUT/predictive.md with the goals (N = 6: eta <= 5 %, stretch 2 %,
no collision, mean time to kappa = 1 at most 10 % above clf_ca's). Cells are cached in
CACHE/cells/ (a second run reuses them).
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
import platform
import statistics
import sys
import tempfile
import time

import numpy as np
from swarm_analysis.stable_files import write_stable
from swarm_analysis.summary import (RunSummary, summarize, write_runs_csv,
                                    write_summary_csv, write_summary_json)
from swarm_bringup.sweep_grid import Cell
from swarm_bringup.sweep_runners import RECORDED, run_summaries
from swarm_bringup.sweep_schedule import run_sweep
from swarm_core.geometry import transmit_poses
from swarm_core.initial import ARENA_HEIGHT, ARENA_WIDTH, random_poses, random_poses_batch
from swarm_core.laws import finish
from swarm_core.packing import delta_star, lattice_packing
from swarm_core.params import SwarmParams
from swarm_core.predictive import predictive_law
from swarm_core.rollout import rollout_batch
from swarm_core.shield import shield
from swarm_core.strategies import decide

#: Descent variants at N = 6: label -> predictive_law keywords.
VARIANTS = {
    'sign, best, monotone (default)': {},
    'sign, best, not monotone': {'monotone': False},
    'sign, index, monotone': {'order': 'index'},
    'zero, best': {'start': 'zero'},
    'zero, index': {'start': 'zero', 'order': 'index'},
}


def parse_args(argv=None) -> argparse.Namespace:
    """Parse the command line."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--runs', type=int, default=100, help='runs per cell (100)')
    parser.add_argument('--sizes', nargs='+', type=int, default=[6, 12, 20],
                        help='values of N (6 12 20)')
    parser.add_argument('--bench-sizes', nargs='+', type=int,
                        default=[6, 12, 20, 50, 100, 200, 500, 1000],
                        help='N of the cost measurement (6 ... 1000)')
    parser.add_argument('--out', default='docs/predictive', help='output (docs/predictive)')
    parser.add_argument('--cache', default='bags/predictive', help='cell cache (bags/predictive)')
    parser.add_argument('--workers', type=int, default=2,
                        help='local Dask workers for the cells; 0: in this process (2)')
    parser.add_argument('--scheduler', default=None, help='a Dask scheduler address')
    parser.add_argument('--no-variants', action='store_true', help='skip part 2')
    parser.add_argument('--no-bench', action='store_true', help='skip part 3')
    return parser.parse_args(argv)


def run_summary(values: dict) -> RunSummary:
    """Return a RunSummary from its JSON form (null -> NaN)."""
    fields = dict(values)
    for name in ('kappa', 'delta', 'delta_tilde', 'eta', 'delta_star', 'time_to_kappa1',
                 'min_distance'):
        if fields[name] is None:
            fields[name] = math.nan
    fields['warnings'] = tuple(fields['warnings'])
    return RunSummary(**fields)


def write_summary(runs: list[RunSummary], out: Path) -> dict:
    """Write summary.json, summary.csv and runs.csv of the runs to out; return the JSON.

    A committed file whose values the new ones equal up to float rounding (another CPU
    rounds in the 16th digit) is kept as it is: `stable_files.write_stable`.
    """
    summary = summarize(runs)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as folder:
        for name, write in (('summary.json', write_summary_json),
                            ('summary.csv', write_summary_csv), ('runs.csv', write_runs_csv)):
            text = write(summary, Path(folder) / name).read_bytes().decode('utf-8')
            write_stable(out / name, text)
    return summary.as_dict()


def variant_law(options: dict):
    """Return clf_predictive with these predictive_law options, under the shield."""
    def law(poses, params, target):
        res = predictive_law(poses, params, target, **options)
        safe = shield(poses, res.sigma, params, priority=res.g)
        return finish(res.g, res.v, safe.sigma, safe.demoted)
    return law


def run_variants(runs: int) -> tuple[list[RunSummary], dict[str, float]]:
    """Run every variant of VARIANTS at N = 6; return the run summaries and wall times."""
    cell = Cell(strategy='clf_predictive', runs=runs)
    params = cell.params()
    poses0 = random_poses_batch(runs, 6, seed=0, width=ARENA_WIDTH, height=ARENA_HEIGHT,
                                params=params)
    out_runs, walls = [], {}
    for label, options in VARIANTS.items():
        tic = time.perf_counter()
        out = rollout_batch(poses0, params, variant_law(options), cell.steps, record_every=1,
                            metrics=RECORDED, observe=transmit_poses)
        walls[label] = time.perf_counter() - tic
        out_runs += run_summaries(out, cell, strategy=f'clf_predictive [{label}]')
        print(f'variant {label}: {walls[label]:.1f} s', flush=True)
    return out_runs, walls


def _states(n: int, params: SwarmParams) -> dict[str, np.ndarray]:
    scale = math.sqrt(max(n, 6) / 6.0)
    spread = random_poses(n, seed=1, width=ARENA_WIDTH * scale, height=ARENA_HEIGHT * scale,
                          params=params)
    rng = np.random.default_rng(2)
    packed = np.column_stack([lattice_packing(n) * params.d_bar * 1.01
                              + rng.normal(0.0, 0.002, (n, 2)),
                              rng.uniform(-math.pi, math.pi, n)])
    return {'spread': spread, 'packed': packed}


def _median_time(fn, repeats: int = 5) -> float:
    fn()
    times = []
    for _ in range(repeats):
        calls = 0
        tic = time.perf_counter()
        while True:
            fn()
            calls += 1
            elapsed = time.perf_counter() - tic
            if elapsed >= 0.1:
                break
        times.append(elapsed / calls)
    return statistics.median(times)


def bench(sizes: list[int]) -> list[dict]:
    """Time one decision of clf_ca and of clf_predictive (with the shield) per N."""
    params = SwarmParams()
    law = variant_law({})
    rows = []
    for n in sizes:
        for name, poses in _states(n, params).items():
            base = _median_time(lambda: decide('clf_ca', poses, params))
            pred = _median_time(lambda: law(poses, params, None))
            rows.append({'n': n, 'state': name, 'clf_ca': base, 'clf_predictive': pred,
                         'ratio': pred / base, 'load': os.getloadavg()[0]})
            print(f'N = {n:5d} {name:6s}: clf_ca {base * 1e3:8.3f} ms, clf_predictive '
                  f'{pred * 1e3:8.3f} ms ({pred / base:5.2f}x), load {os.getloadavg()[0]:.2f}',
                  flush=True)
    return rows


def _fmt(value, digits=2) -> str:
    return '-' if value is None else f'{value:.{digits}f}'


def _group_rows(groups: list[dict]) -> list[str]:
    lines = ['| strategy | N | eta % mean [min, max] | delta~ | delta* | t(kappa=1) [s] | '
             'kappa = 1 | collisions (runs) | min distance [m] |',
             '|---|---|---|---|---|---|---|---|---|']
    for g in groups:
        lines.append(
            f'| {g["strategy"]} | {g["num_robots"]} | {_fmt(g["eta"]["mean"])} '
            f'[{_fmt(g["eta"]["min"])}, {_fmt(g["eta"]["max"])}] | '
            f'{_fmt(g["delta_tilde"]["mean"])} | '
            f'{_fmt(delta_star(g["num_robots"]), 3)} | '
            f'{_fmt(g["time_to_kappa1"]["mean"])} | {g["runs_kappa1"]}/{g["runs"]} | '
            f'{g["collisions_total"]} ({g["runs_with_collision"]}) | '
            f'{_fmt(g["min_distance"]["min"], 4)} |')
    return lines


def report(main_doc: dict, variants_doc: dict | None, walls: dict, cost: list[dict],
           args: argparse.Namespace, wall: float, load: tuple) -> str:
    """Return predictive.md."""
    groups = main_doc['groups']
    by = {(g['strategy'], g['num_robots']): g for g in groups}
    lines = ['# The predictive one-bit law beside clf_ca', '',
             f'{args.runs} runs of 40 s per row, T = 0.033 s, uniform initial positions in '
             'the 3.2 m x 2.0 m arena, seeds 0..'
             f'{args.runs - 1} (the Table 2 set-up), both laws with the collision shield, '
             'through the pure core (the controller sees the poses through the PoseStamped '
             "round trip; clf_ca's N = 6 row equals `make table2`'s to the last digit). "
             'Final values at t = 40 s.', '']
    lines += _group_rows(sorted(groups, key=lambda g: (g['num_robots'], g['strategy'])))
    ca, pr = by.get(('clf_ca', 6)), by.get(('clf_predictive', 6))
    if ca and pr:
        eta = pr['eta']['mean']
        ratio = pr['time_to_kappa1']['mean'] / ca['time_to_kappa1']['mean']
        lines += ['', '## Goals at N = 6', '',
                  '| goal | clf_predictive | clf_ca | met |', '|---|---|---|---|',
                  f'| eta <= 5 % | {eta:.2f} % | {ca["eta"]["mean"]:.2f} % | '
                  f'{"yes" if eta <= 5.0 else "no"} |',
                  f'| eta <= 2 % (stretch) | {eta:.2f} % | | '
                  f'{"yes" if eta <= 2.0 else "no"} |',
                  f'| no collision | {pr["collisions_total"]} events in '
                  f'{pr["runs_with_collision"]} runs, min distance '
                  f'{pr["min_distance"]["min"]:.4f} m | {ca["collisions_total"]} | '
                  f'{"yes" if pr["collisions_total"] == 0 else "no"} |',
                  '| mean time to kappa = 1 <= 1.10 x that of clf_ca | '
                  f'{pr["time_to_kappa1"]["mean"]:.2f} s ({ratio:.3f} x, '
                  f'{pr["runs_kappa1"]}/{pr["runs"]} runs) | '
                  f'{ca["time_to_kappa1"]["mean"]:.2f} s | {"yes" if ratio <= 1.10 else "no"} |']
    if variants_doc is not None:
        lines += ['', '## Variants of the descent at N = 6', '',
                  'Start string (sign rule of clf_ca or all mode 0), flip order (best '
                  'improvement or index sweeps) and the monotone guard (never a string that '
                  'predicts V_{k+1} > V_k); same runs and seeds, each with the shield. Wall '
                  f'time of the {args.runs} batched runs in this process.', '',
                  '| variant | eta % mean [min, max] | median eta % | t(kappa=1) [s] | '
                  'kappa = 1 | collisions | wall [s] |', '|---|---|---|---|---|---|---|']
        medians = {}
        for r in variants_doc['runs']:
            medians.setdefault(r['strategy'], []).append(r['eta'])
        for g in variants_doc['groups']:
            label = g['strategy'].split('[', 1)[1].rstrip(']')
            lines.append(
                f'| {label} | {_fmt(g["eta"]["mean"])} [{_fmt(g["eta"]["min"])}, '
                f'{_fmt(g["eta"]["max"])}] | {statistics.median(medians[g["strategy"]]):.2f} | '
                f'{_fmt(g["time_to_kappa1"]["mean"])} | {g["runs_kappa1"]}/{g["runs"]} | '
                f'{g["collisions_total"]} | {walls.get(label, float("nan")):.1f} |')
    if cost:
        lines += ['', '## Cost of one decision', '',
                  'Law plus collision shield for one run, as the controller node decides; '
                  'median over 5 repeats (each >= 0.1 s of calls), measured in this run. '
                  '"spread": uniform in an arena scaled by sqrt(N / 6); "packed": the '
                  'optimal lattice at 1.01 d_bar with 2 mm noise (most pairs interact). Load '
                  'average at each line (2 cores, shared).', '',
                  '| N | state | clf_ca [ms] | clf_predictive [ms] | ratio | load |',
                  '|---|---|---|---|---|---|']
        for row in cost:
            lines.append(f'| {row["n"]} | {row["state"]} | {row["clf_ca"] * 1e3:.3f} | '
                         f'{row["clf_predictive"] * 1e3:.3f} | {row["ratio"]:.2f} | '
                         f'{row["load"]:.2f} |')
    machine = f'{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}'
    command = 'make predictive' if len(sys.argv) == 1 else \
        'python scripts/predictive.py ' + ' '.join(sys.argv[1:])
    lines += ['', f'Command: `{command}`; wall time {wall:.0f} s on {machine}; load average '
              f'at the start {load[0]:.2f}, {load[1]:.2f}, {load[2]:.2f}.']
    return '\n'.join(lines) + '\n'


def main(argv=None) -> int:
    """Run parts 1-3 and write the report; return the exit code."""
    args = parse_args(argv)
    start = time.perf_counter()
    load = os.getloadavg()
    print(f'load average {load}', flush=True)
    cells = [Cell(strategy=s, num_robots=n, runs=args.runs)
             for n in args.sizes for s in ('clf_ca', 'clf_predictive')]

    def progress(cell, doc, count, total):
        g = doc['groups'][0]
        print(f'[{count}/{total}] {cell.label} N = {cell.num_robots}: eta '
              f'{g["eta"]["mean"]:.2f} %, {doc["cell"]["wall_time"]:.1f} s', flush=True)

    docs = run_sweep(cells, args.cache, workers=args.workers, scheduler=args.scheduler,
                     progress=progress)
    out = Path(args.out)
    main_doc = write_summary([run_summary(r) for d in docs for r in d['runs']], out)
    variants_doc, walls = None, {}
    if not args.no_variants:
        runs, walls = run_variants(args.runs)
        variants_doc = write_summary(runs, out / 'variants')
    cost = [] if args.no_bench else bench(args.bench_sizes)
    text = report(main_doc, variants_doc, walls, cost, args, time.perf_counter() - start,
                  load)
    (out / 'predictive.md').write_text(text, encoding='utf-8')
    print('\n' + text)
    print(f'written: {out}/predictive.md, summary.json, summary.csv, runs.csv'
          + ('' if variants_doc is None else ', variants/'))
    return 0


if __name__ == '__main__':
    sys.exit(main())
