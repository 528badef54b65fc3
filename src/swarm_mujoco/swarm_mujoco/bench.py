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

"""Speed of the physics, and its model mismatch: ``python -m swarm_mujoco.bench``.

The speed is the median over repeats of the wall time of `periods` periods of N robots
under random modes, as physics steps per second, as a multiple of real time, and as a
ratio to the kinematic model's `step` on the same inputs in the same run. The mismatch is
`swarm_mujoco.mismatch`'s table [mm, mrad]. The last line printed is JSON.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from typing import Any

import numpy as np
from swarm_core.dynamics import step
from swarm_core.initial import random_poses
from swarm_core.params import SwarmParams
from swarm_mujoco.mismatch import mismatch, period_errors
from swarm_mujoco.model import MujocoSwarm


def speed(n: int, periods: int, repeats: int, seed: int = 1) -> dict[str, Any]:
    """Return the median wall times of the physics and the kinematic model, and ratios."""
    params = SwarmParams()
    start = random_poses(n, seed=seed, params=params)
    modes = np.random.default_rng(seed).random((periods, n)) < 0.5
    physics, kinematic = [], []
    substeps = 0
    for _ in range(repeats):
        swarm = MujocoSwarm(start, params)
        substeps = swarm.substeps
        t = time.perf_counter()
        for k in range(periods):
            swarm.apply(modes[k])
        physics.append(time.perf_counter() - t)
        poses = start
        t = time.perf_counter()
        for k in range(periods):
            poses = step(poses, modes[k], params)
        kinematic.append(time.perf_counter() - t)
    wall = statistics.median(physics)
    return {'num_robots': n, 'periods': periods, 'repeats': repeats,
            'physics_s': wall, 'kinematic_s': statistics.median(kinematic),
            'physics_steps_per_s': periods * substeps / wall,
            'times_real_time': periods * params.T / wall,
            'ratio_to_kinematic': wall / statistics.median(kinematic)}


def main(argv: list[str] | None = None) -> int:
    """Print the speed at each N and the mismatch table; the last line is JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--num-robots', type=int, nargs='+', default=[6])
    parser.add_argument('--periods', type=int, default=300)
    parser.add_argument('--repeats', type=int, default=5)
    parser.add_argument('--mismatch-periods', type=int, default=300)
    args = parser.parse_args(argv)
    out: dict[str, Any] = {'speed': [speed(n, args.periods, args.repeats)
                                     for n in args.num_robots]}
    for row in out['speed']:
        print(f'N = {row["num_robots"]}: {row["physics_steps_per_s"]:.0f} physics steps/s, '
              f'{row["times_real_time"]:.2f} x real time, '
              f'{row["ratio_to_kinematic"]:.0f} x the kinematic step\'s wall time')
    out['mismatch'] = {}
    # Noise: 2 mm on x and y, 10 mrad on theta (a motion-capture system's order).
    for latency, noise in ((0, 0.0), (1, 0.0), (2, 0.0), (0, 0.002), (2, 0.002)):
        table = mismatch(period_errors(SwarmParams(), periods=args.mismatch_periods,
                                       latency=latency, noise_xy=noise,
                                       noise_theta=5.0 * noise))
        out['mismatch'][f'latency {latency}, noise {noise}'] = table
        print(f'latency {latency} periods, noise {noise * 1e3:g} mm and '
              f'{5.0 * noise * 1e3:g} mrad')
        print('  group        position mean/p99/max [mm]   heading mean/p99/max [mrad]')
        for name, row in table.items():
            p, h = row['position'], row['heading']
            print(f'  {name:<12} {p["mean"] * 1e3:7.3f} {p["p99"] * 1e3:7.3f} '
                  f'{p["max"] * 1e3:7.3f}        {h["mean"] * 1e3:7.2f} '
                  f'{h["p99"] * 1e3:7.2f} {h["max"] * 1e3:7.2f}')
    print(json.dumps(out))
    return 0


if __name__ == '__main__':
    sys.exit(main())
