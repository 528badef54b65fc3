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

"""Monte Carlo of Table 2 through the pure core alone (no ROS): CLF with CA versus SA.

Runs B simulations of a given duration (default: 100 runs of 40 s, N = 6, T = 0.033 s,
so 1212 steps), batched, from uniform random initial positions in the 3.2 m x 2.0 m
Robotarium arena (every pair at least d_bar apart, uniform headings; run j uses seed
seed + j, the same initial conditions for every strategy). Prints the mean final
delta, delta~, eta and kappa of each strategy, the collisions and minimum distances,
the paper's values, and the wall time.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
import sys
import time

import numpy as np

try:
    import swarm_core  # noqa: F401
except ImportError:  # not installed/sourced: use the sources of this checkout
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'src' / 'swarm_core'))

from swarm_core.geometry import transmit_poses  # noqa: E402
from swarm_core.initial import ARENA_HEIGHT, ARENA_WIDTH  # noqa: E402
from swarm_core.initial import random_poses_batch  # noqa: E402
from swarm_core.metrics import compute_metrics  # noqa: E402
from swarm_core.params import SwarmClfError, SwarmParams  # noqa: E402
from swarm_core.rollout import rollout_batch  # noqa: E402
from swarm_core.strategies import STRATEGIES  # noqa: E402

#: Table 2 of the paper (mean over 100 simulations of 40 s, N = 6).
PAPER = {'sa': {'delta': 197.4}, 'clf_ca': {'delta': 12.2, 'delta_tilde': 5.8, 'eta': 20.08}}


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """Parse the command line."""
    parser = argparse.ArgumentParser(
        description="Monte Carlo of the paper's Table 2 through the pure core (no ROS).")
    parser.add_argument('--runs', type=int, default=100, help='number of runs B (100)')
    parser.add_argument('--duration', type=float, default=40.0,
                        help='simulated time per run, s (40); steps = floor(duration / T)')
    parser.add_argument('--num-robots', type=int, default=6, help='robots per run N (6)')
    parser.add_argument('--seed', type=int, default=0, help='seed of run 0 (0)')
    parser.add_argument('--strategies', nargs='+', default=['clf_ca', 'sa'],
                        choices=STRATEGIES, help='strategies to run (clf_ca sa)')
    parser.add_argument('--integrator', default='exact', choices=('exact', 'euler'),
                        help='integration of each period (exact)')
    parser.add_argument('--min-spacing', type=float, default=None,
                        help='minimum initial pair distance, m (default d_bar = 2.9 r)')
    parser.add_argument('--width', type=float, default=ARENA_WIDTH,
                        help=f'arena width, m ({ARENA_WIDTH})')
    parser.add_argument('--height', type=float, default=ARENA_HEIGHT,
                        help=f'arena height, m ({ARENA_HEIGHT})')
    parser.add_argument('--transmit', action='store_true',
                        help='let the controller see poses through the PoseStamped round trip')
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    """Run the Monte Carlo and print the summary; return the exit code."""
    args = parse_args(argv)
    try:
        params = SwarmParams(integrator=args.integrator)
        steps = int(math.floor(args.duration / params.T + 1e-9))
        if args.runs < 1 or steps < 1:
            raise SwarmClfError('runs/duration', (args.runs, args.duration),
                                'runs >= 1 and duration >= T')
        poses0 = random_poses_batch(args.runs, args.num_robots, seed=args.seed,
                                    width=args.width, height=args.height,
                                    min_spacing=args.min_spacing, params=params)
    except SwarmClfError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
    spacing = params.d_bar if args.min_spacing is None else args.min_spacing
    print(f'{args.runs} runs x {steps} steps (T = {params.T} s, {steps * params.T:.3f} s), '
          f'N = {args.num_robots}, integrator {params.integrator}, arena {args.width} m x '
          f'{args.height} m, min initial spacing {spacing:.4f} m, seeds {args.seed}..'
          f'{args.seed + args.runs - 1}' + (', transmitted poses' if args.transmit else ''))
    start = compute_metrics(poses0, params)
    print(f'initial: mean delta {np.mean(start.delta):.1f}, mean kappa '
          f'{np.mean(start.kappa):.3f}; delta*({args.num_robots}) = {start.delta_star:.4f}')
    total = time.perf_counter()
    for strategy in args.strategies:
        tic = time.perf_counter()
        out = rollout_batch(poses0, params, strategy, steps,
                            observe=transmit_poses if args.transmit else None,
                            record_every=1, metrics=('min_distance', 'collisions'))
        wall = time.perf_counter() - tic
        final = compute_metrics(out.final_poses, params)
        collided = out.metrics['collisions'].max(axis=0) > 0
        paper = PAPER.get(strategy, {}) if (args.num_robots, steps) == (6, 1212) else {}
        ref = {name: f' (paper {paper[name]})' if name in paper else ''
               for name in ('delta', 'delta_tilde', 'eta')}
        print(f'\n[{strategy}] wall time {wall:.2f} s')
        print(f'  mean final delta       {np.mean(final.delta):8.2f}{ref["delta"]}'
              f'   [min {np.min(final.delta):.2f}, max {np.max(final.delta):.2f}]')
        print(f'  mean final delta~      {np.mean(final.delta_tilde):8.2f}'
              f'{ref["delta_tilde"]}')
        print(f'  mean final eta         {np.mean(final.eta):8.2f} %{ref["eta"]}')
        print(f'  mean final kappa       {np.mean(final.kappa):8.3f}'
              f'   (runs with kappa = 1: {int(np.sum(final.kappa == 1.0))}/{args.runs})')
        print(f'  final collisions       {np.mean(final.collisions):8.3f} pairs per run '
              f'(< 2r at t = end)')
        print(f'  runs with a collision  {int(collided.sum()):5d}/{args.runs} (any step)')
        print(f'  min distance           {np.min(out.metrics["min_distance"]):8.4f} m over all '
              f'runs and steps (2r = {2 * params.r:.3f} m, d_min = {params.d_min:.4f} m); '
              f'mean final {np.mean(final.min_distance):.4f} m')
    print(f'\ntotal wall time {time.perf_counter() - total:.2f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
