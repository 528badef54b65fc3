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

"""Safety on the MuJoCo physics: body contacts with the shield off, ideal or robust.

Runs `runs` Table 2 runs (seeds seed..seed+runs-1, arena 3.2 m x 2.0 m, 40 s) in
process, without a ROS graph: the pure core law on the poses a motion capture gives
(--latency periods late, uniform noise within --noise m on x and y and 5 rad/m times it
on theta) and `swarm_mujoco.model.MujocoSwarm` as the plant
(`swarm_mujoco.runs.physics_run`; --plant kinematic: the core's `step`). --shield off is
the paper's exact law, ideal the exact shield (margin 0) on the poses as measured, robust
the poses brought forward through the bits already sent (the controller's plant_latency)
and the shield with mujoco_plant's compensated declared pose error as its margin, as the
robust cells of `make physics`. A progress bar goes to stderr; the last
line on stdout is one JSON object: ``runs``, ``runs_with_contact`` (runs with a physical
contact between robot discs; null on the kinematic plant), ``min_distance_over_r`` (the
least centre distance over all runs and steps, in units of r), ``mean_delta_tilde`` and
``mean_eta`` [%] (final values), ``time_to_kappa1`` [s] (the mean over the runs that
reach kappa = 1, null if none does), then ``runs_with_collision`` (some pair closer
than 2 r), ``wall_s_per_run`` and the settings.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from swarm_core.strategies import STRATEGIES
from swarm_mujoco.runs import NOISE_THETA_PER_XY, physics_run, PLANTS, SHIELDS


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """Parse the command line."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--num-robots', type=int, default=6, help='robots per run N (6)')
    parser.add_argument('--runs', type=int, default=10, help='number of runs (10)')
    parser.add_argument('--seed', type=int, default=0, help='seed of run 0 (0)')
    parser.add_argument('--latency', type=int, default=0,
                        help='periods by which the poses are late (0)')
    parser.add_argument('--noise', type=float, default=0.0,
                        help=f'bound of the uniform noise on x and y, m (0); on theta '
                        f'{NOISE_THETA_PER_XY:g} rad/m times it')
    parser.add_argument('--shield', choices=SHIELDS, default='robust',
                        help='off, ideal (margin 0) or robust (poses brought forward, the '
                        'compensated declared bound) (robust)')
    parser.add_argument('--strategy', default='clf_ca', choices=STRATEGIES,
                        help='strategy (clf_ca)')
    parser.add_argument('--duration', type=float, default=40.0, help='s per run (40)')
    parser.add_argument('--plant', choices=PLANTS, default='mujoco', help='plant (mujoco)')
    return parser.parse_args(argv)


def progress(done: int, total: int, contacts: int, started: float) -> None:
    """Draw the progress bar on stderr."""
    width = 30
    filled = int(round(width * done / total)) if total else width
    elapsed = time.monotonic() - started
    left = elapsed / done * (total - done) if done else 0.0
    sys.stderr.write(f'\r[{"#" * filled}{"." * (width - filled)}] {done}/{total} runs, '
                     f'{contacts} with contact, {elapsed:.0f} s, ~{left:.0f} s left ')
    if done == total:
        sys.stderr.write('\n')
    sys.stderr.flush()


def main(argv: list[str] | None = None) -> int:
    """Run the runs; print the JSON line."""
    args = parse_args(argv)
    if args.runs < 1:
        raise SystemExit('--runs must be >= 1')
    started = time.monotonic()
    records = []
    contacts = 0
    progress(0, args.runs, 0, started)
    for seed in range(args.seed, args.seed + args.runs):
        record = physics_run(args.num_robots, seed, args.strategy, args.shield, args.latency,
                             args.noise, duration=args.duration, plant=args.plant,
                             compensate=args.shield == 'robust')
        records.append(record)
        contacts += bool(record['contacts'])
        progress(len(records), args.runs, contacts, started)
    reached = [r['time_to_kappa1'] for r in records if r['time_to_kappa1'] is not None]
    physics = args.plant == 'mujoco'
    out = {
        'runs': len(records),
        'runs_with_contact': sum(r['contacts'] > 0 for r in records) if physics else None,
        'min_distance_over_r': min(r['min_distance_over_r'] for r in records),
        'mean_delta_tilde': sum(r['delta_tilde'] for r in records) / len(records),
        'mean_eta': sum(r['eta'] for r in records) / len(records),
        'time_to_kappa1': sum(reached) / len(reached) if reached else None,
        'runs_with_collision': sum(r['collisions'] > 0 for r in records),
        'wall_s_per_run': sum(r['wall_s'] for r in records) / len(records),
        'strategy': records[0]['strategy'], 'shield': args.shield,
        'shield_margin': records[0]['shield_margin'], 'plant': args.plant,
        'num_robots': args.num_robots, 'seed': args.seed, 'latency': args.latency,
        'noise_xy': args.noise, 'noise_theta': records[0]['noise_theta'],
        'duration': records[0]['duration'],
    }
    print(json.dumps(out))
    return 0


if __name__ == '__main__':
    sys.exit(main())
