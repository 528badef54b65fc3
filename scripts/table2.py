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

"""The paper's experiment (Table 2, Fig. 3-5) through the lockstep node graph.

N = 6, 100 runs of 40 s, T = 0.033 s, initial positions uniform in the Robotarium arena
(3.2 m x 2.0 m), for clf_ca (with the collision shield, the default), for sa, and for
clf_ca without the shield (the paper's exact law), with the same seeds 0..99 for all. Then the
summary and the figures (into docs/table2/), and our table beside the paper's
(printed, and written to docs/table2/table2.md). Run through ``make table2``.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import platform
import sys
import time

from swarm_analysis.analyze_cli import main as analyze
from swarm_bringup.experiment import run_experiment

PAPER = {  # Table 2 of the paper: average metrics over 100 simulations
    'sa': {'delta': 197.4, 'delta_tilde': None, 'eta': None},
    'clf_ca': {'delta': 12.2, 'delta_tilde': 5.8, 'eta': 20.08},
}


def parse_args(argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--runs', type=int, default=100, help='runs per strategy (100)')
    parser.add_argument('--duration', type=float, default=40.0, help='seconds per run (40)')
    parser.add_argument('--bag-dir', default='bags', help='where the bags go (bags)')
    parser.add_argument('--name', default='table2', help='experiment folder (table2)')
    parser.add_argument('--out', default='docs/table2', help='summary and figures (docs/table2)')
    parser.add_argument('--workers', type=int, default=os.cpu_count() or 1,
                        help='parallel worker processes (CPU count)')
    parser.add_argument('--accept-incomplete', action='store_true',
                        help='keep incomplete bags (missed steps, lost chunks) in the '
                             'groups; without it swarm_analyze refuses them and this '
                             'script exits non-zero')
    return parser.parse_args(argv)


def fmt(value) -> str:
    return '-' if value is None else f'{value:.2f}'


def report(summary: dict, paper_law: dict, runs: int, wall: float, command: str) -> str:
    groups = {g['strategy']: g for g in summary['groups']}
    rows = [('sa', 'sa', groups.get('sa')),
            ('clf_ca', 'clf_ca (shield)', groups.get('clf_ca')),
            ('clf_ca', "clf_ca (paper's law)",
             next((g for g in paper_law['groups'] if g['strategy'] == 'clf_ca'), None))]
    lines = [
        '| strategy | delta (paper) | delta (ours) | delta~ (paper) | delta~ (ours) | '
        'eta % (paper) | eta % (ours) | kappa = 1 | collisions (runs) |',
        '|---|---|---|---|---|---|---|---|---|',
    ]
    for strategy, label, g in rows:
        if g is None:
            continue
        paper = PAPER[strategy]
        lines.append(
            f'| {label} | {fmt(paper["delta"])} | {fmt(g["delta"]["mean"])} '
            f'[{fmt(g["delta"]["min"])}, {fmt(g["delta"]["max"])}] | '
            f'{fmt(paper["delta_tilde"])} | {fmt(g["delta_tilde"]["mean"])} | '
            f'{fmt(paper["eta"])} | {fmt(g["eta"]["mean"])} | '
            f'{g["runs_kappa1"]}/{g["runs"]} | {g["collisions_total"]} '
            f'({g["runs_with_collision"]}) |')
    machine = f'{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}'
    lines += ['', f'Mean (with [min, max]) of the final values over {runs} runs of each '
              f'strategy, through the lockstep node graph, seeds 0..{runs - 1} for every '
              "row. clf_ca (shield) is the default controller; clf_ca (paper's law) the "
              f'same runs with shield = false. Command: `{command}`; wall time '
              f'{wall:.0f} s on {machine}.']
    return '\n'.join(lines)


def main(argv=None) -> int:
    args = parse_args(argv)
    start = time.perf_counter()
    for strategy in ('clf_ca', 'sa'):
        run_experiment(name=f'{args.name}/{strategy}', runs=args.runs, strategy=strategy,
                       duration=args.duration, seed=0, bag_dir=args.bag_dir,
                       workers=args.workers, overwrite=True)
    run_experiment(name=f'{args.name}_paper_law/clf_ca', runs=args.runs, strategy='clf_ca',
                   shield=False, duration=args.duration, seed=0, bag_dir=args.bag_dir,
                   workers=args.workers, overwrite=True)
    runs_wall = time.perf_counter() - start
    out = Path(args.out)
    accept = ['--accept-incomplete'] if args.accept_incomplete else []
    code = analyze([str(Path(args.bag_dir) / args.name), '--out', str(out), '--figures',
                    '--run-index', str(min(50, args.runs)), '-q', *accept])
    if code != 0:
        return code
    code = analyze([str(Path(args.bag_dir) / f'{args.name}_paper_law'), '--out',
                    str(out / 'paper_law'), '-q', *accept])
    if code != 0:
        return code
    wall = time.perf_counter() - start
    summary = json.loads((out / 'summary.json').read_text())
    paper_law = json.loads((out / 'paper_law' / 'summary.json').read_text())
    command = 'make table2' if argv is None and len(sys.argv) == 1 else \
        'python scripts/table2.py ' + ' '.join(sys.argv[1:])
    text = report(summary, paper_law, args.runs, wall, command)
    (out / 'table2.md').write_text(text + '\n')
    print(f'\nTable 2 ({args.runs} runs per strategy; runs {runs_wall:.0f} s, '
          f'total {wall:.0f} s):\n')
    print(text)
    print(f'\nwritten: {out}/table2.md, summary.csv, runs.csv, summary.json, fig*.png')
    return 0


if __name__ == '__main__':
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    sys.exit(main())
