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

"""The main job: the swarm through the real node graph, four processes, in lockstep.

Starts metrics_node, controller_node, markers_node and the plant as a user would: their
installed executables with the parameter file share/swarm_ros/config/swarm.yaml, and the
run's values from `swarm_bringup.graph.node_parameters` as ``-p`` arguments. The plant is
simulator_node, or any installed plant (``--plant``, ``make demo PLANT=...``: the entry
points ``swarm_clf.plants``, e.g. robotarium_plant, with its integrator). Waits
for the simulated duration, closes the bag (with /swarm/markers in it), and prints its
analysis, with the figures and an animation of the run in ``<bag>_analysis/``. The
simulator starts once the controller and the recorder are matched by name; the recorder
exits once its bag holds every step of the run (status 1 if it missed any). If the graph
does not finish within a wall time scaled with the run, every node is stopped and says
what it waited for. Run through `make demo` (which builds first).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import time

from swarm_bringup.graph import GraphConfig, node_command, node_parameters, run_timeout
from swarm_core.initial import arena_for
from swarm_core.params import SwarmClfError
from swarm_core.profiles import PROFILE_NAMES, profile_params
from swarm_core.strategies import STRATEGIES
from swarm_ros.plant_registry import find_plant, plant_argument, plants
from swarm_ros.topics import TRANSPORTS

#: Start order: the recorder and the controller listen before the plant talks (the plant
#: also waits for both by name before step 0).
LISTENERS = ('metrics_node', 'controller_node', 'markers_node')


def parse_args(argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--num-robots', type=int, default=6, help='N (default 6)')
    parser.add_argument('--duration', type=float, default=40.0,
                        help='simulated seconds (default 40, as in the paper)')
    parser.add_argument('--strategy', default='clf_ca', choices=STRATEGIES,
                        help='controller strategy (default clf_ca)')
    parser.add_argument('--seed', type=int, default=1, help='initial-pose seed (default 1)')
    parser.add_argument('--transport', default='per_robot', choices=TRANSPORTS,
                        help='per_robot topics (default), batched frames, or both')
    parser.add_argument('--run-name', default='demo', help='bag folder name (default demo)')
    parser.add_argument('--bag-dir', default='bags', help='folder of bags (default bags)')
    parser.add_argument('--plant', default='simulator_node', type=plant_argument,
                        choices=list(plants()),
                        help='the plant, an installed one, by name or short name '
                        '(mujoco: mujoco_plant; default simulator_node)')
    parser.add_argument('--profile', default=PROFILE_NAMES[0], choices=PROFILE_NAMES,
                        help='robot profile of swarm_core.profiles (default table1)')
    parser.add_argument('--timeout', type=float, default=None,
                        help='wall seconds before giving up (default: scaled with the '
                        'duration and N, swarm_bringup.graph.run_timeout)')
    return parser.parse_args(argv)


def stop(procs: dict[str, subprocess.Popen]) -> None:
    """SIGINT every node still running (each says where it stood), then wait for it."""
    for proc in procs.values():
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
    for exe, proc in procs.items():
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            print(f'{exe} did not stop within 15 s of SIGINT: killed', file=sys.stderr)
            proc.kill()
            proc.wait()


def run_graph(procs: dict[str, subprocess.Popen], timeout: float, plant: str) -> int:
    """Wait until the plant and the recorder finish; return 0, or 1 naming what failed."""
    # The nodes whose end is the run's end: the plant after its last step, the recorder
    # once its bag holds it.
    finishers = (plant, 'metrics_node')
    start = time.monotonic()
    while True:
        for exe, proc in procs.items():
            code = proc.poll()
            if code is not None and (code != 0 or exe not in finishers):
                if exe in finishers and code == 1:
                    print(f'{exe} finished with status 1 (see its last lines above)',
                          file=sys.stderr)
                else:
                    print(f'{exe} exited with status {code} before the run ended',
                          file=sys.stderr)
                return 1
        if all(procs[exe].poll() == 0 for exe in finishers):
            return 0
        if time.monotonic() - start > timeout:
            waiting = [exe for exe in finishers if procs[exe].poll() is None]
            print(f'the graph did not finish within {timeout:.0f} s: {", ".join(waiting)} '
                  'still running; stopping every node (each says what it waited for)',
                  file=sys.stderr, flush=True)
            return 1
        time.sleep(0.1)


def main(argv=None) -> int:
    args = parse_args(argv)
    bag = Path(args.bag_dir) / args.run_name
    if bag.exists():
        print(f'replacing the previous bag {bag}')
        shutil.rmtree(bag)
    try:
        values = node_parameters(GraphConfig(
            num_robots=args.num_robots, strategy=args.strategy, seed=args.seed,
            duration=args.duration, bag_dir=args.bag_dir, run_name=args.run_name,
            transport=args.transport, arena=arena_for(args.num_robots), plant=args.plant,
            params=profile_params(args.profile,
                                  integrator=find_plant(args.plant).integrator)))
    except SwarmClfError as exc:
        print(f'run_demo: {exc}', file=sys.stderr)
        return 2
    timeout = args.timeout or run_timeout(args.duration, args.num_robots)
    procs: dict[str, subprocess.Popen] = {}
    start = time.monotonic()
    try:
        for exe in (*LISTENERS, args.plant):
            cmd = node_command(exe, values[exe])
            print('$ ' + ' '.join(cmd), flush=True)
            procs[exe] = subprocess.Popen(cmd)
        code = run_graph(procs, timeout, args.plant)
    finally:
        stop(procs)
    wall = time.monotonic() - start
    if code != 0:
        print(f'\ngraph failed after {wall:.1f} s wall; bag (if any): {bag}', file=sys.stderr)
        return code
    print(f'\ngraph finished: {args.duration} s simulated in {wall:.1f} s wall '
          f'({args.duration / wall:.1f} x real time); bag: {bag}\n', flush=True)
    from swarm_analysis.analyze_cli import main as analyze
    return analyze([str(bag), '--figures', '--animate', '--out', f'{bag}_analysis'])


if __name__ == '__main__':
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    sys.exit(main())
