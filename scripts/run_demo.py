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

"""The main job: the swarm through the real node graph, three processes, in lockstep.

Starts metrics_node, controller_node and simulator_node as a user would (their installed
executables, each with its YAML file from config/), waits for the simulated duration,
closes the bag, and prints its analysis. Run through `make demo` (which builds first).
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

from ament_index_python.packages import get_package_prefix, get_package_share_directory
from swarm_clf_controller.lockstep import LOCKSTEP_POSE_TIMEOUT

NODES = (  # start order: the recorder and the controller listen before the simulator talks
    ('swarm_clf_controller', 'metrics_node', 'metrics.yaml'),
    ('swarm_clf_controller', 'controller_node', 'controller.yaml'),
    ('swarm_kinematic_sim', 'simulator_node', 'simulator.yaml'),
)


def parse_args(argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--num-robots', type=int, default=6, help='N (default 6)')
    parser.add_argument('--duration', type=float, default=40.0,
                        help='simulated seconds (default 40, as in the paper)')
    parser.add_argument('--strategy', default='clf_ca',
                        choices=('clf', 'clf_ca', 'clf_track', 'sa'),
                        help='controller strategy (default clf_ca)')
    parser.add_argument('--seed', type=int, default=1, help='initial-pose seed (default 1)')
    parser.add_argument('--run-name', default='demo', help='bag folder name (default demo)')
    parser.add_argument('--bag-dir', default='bags', help='folder of bags (default bags)')
    parser.add_argument('--timeout', type=float, default=600.0,
                        help='wall seconds before giving up (default 600)')
    return parser.parse_args(argv)


def command(pkg: str, exe: str, yaml: str, extra: dict) -> list[str]:
    path = Path(get_package_prefix(pkg)) / 'lib' / pkg / exe
    params = Path(get_package_share_directory(pkg)) / 'config' / yaml
    cmd = [str(path), '--ros-args', '--params-file', str(params)]
    for key, value in extra.items():
        cmd += ['-p', f'{key}:={value}']
    return cmd


def main(argv=None) -> int:
    args = parse_args(argv)
    bag = Path(args.bag_dir) / args.run_name
    if bag.exists():
        print(f'replacing the previous bag {bag}')
        shutil.rmtree(bag)
    common = {'num_robots': args.num_robots}
    extra = {
        'metrics_node': dict(common, strategy=args.strategy, bag_dir=args.bag_dir,
                             pose_timeout=LOCKSTEP_POSE_TIMEOUT,
                             run_name=args.run_name, stop_after=args.duration),
        'controller_node': dict(common, strategy=args.strategy,
                                pose_timeout=LOCKSTEP_POSE_TIMEOUT),
        'simulator_node': dict(common, seed=args.seed, duration=args.duration,
                               timing_mode='lockstep', min_subscribers=2),
    }
    procs = {}
    start = time.monotonic()
    try:
        for pkg, exe, yaml in NODES:
            cmd = command(pkg, exe, yaml, extra[exe])
            print('$ ' + ' '.join(cmd), flush=True)
            procs[exe] = subprocess.Popen(cmd)
        for exe in ('simulator_node', 'metrics_node'):
            remaining = args.timeout - (time.monotonic() - start)
            code = procs[exe].wait(timeout=max(1.0, remaining))
            if code != 0:
                print(f'{exe} exited with code {code}', file=sys.stderr)
                return 1
    except subprocess.TimeoutExpired:
        print(f'the graph did not finish within {args.timeout} s', file=sys.stderr)
        return 1
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        for proc in procs.values():
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
    wall = time.monotonic() - start
    print(f'\ngraph finished: {args.duration} s simulated in {wall:.1f} s wall '
          f'({args.duration / wall:.1f} x real time); bag: {bag}\n', flush=True)
    from swarm_clf_controller.analyze_cli import main as analyze
    return analyze([str(bag), '--figures', '--out', f'{bag}_analysis'])


if __name__ == '__main__':
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    sys.exit(main())
