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

"""Record the committed reference bag: one paper run (N = 6, 40 s, clf_ca, seed 1).

The run goes through the lockstep node graph (simulator_node, controller_node and
metrics_node in one process, `swarm_bringup.lockstep.run_graph`), and
metrics_node records it to ``<bag-dir>/<run-name>/`` (rosbag2, MCAP). The tests in
test/test_reference_bag.py read, analyse and replay that bag. An existing bag is kept
unless --overwrite is given. Run from the repository root after sourcing tools/env.sh.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import shutil
import sys
from typing import Sequence

DEFAULT_BAG_DIR = 'bags/reference'
DEFAULT_RUN_NAME = 'clf_ca_n6_seed1'


def build_parser() -> argparse.ArgumentParser:
    """Return the command-line parser."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog='example:\n  python scripts/make_reference_bag.py --overwrite')
    parser.add_argument('--bag-dir', default=DEFAULT_BAG_DIR,
                        help=f'folder of the bag (default {DEFAULT_BAG_DIR})')
    parser.add_argument('--run-name', default=DEFAULT_RUN_NAME,
                        help=f'bag folder name (default {DEFAULT_RUN_NAME})')
    parser.add_argument('--overwrite', action='store_true',
                        help='replace an existing bag of that name')
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Record the reference bag; return the exit status."""
    args = build_parser().parse_args(argv)
    bag = Path(args.bag_dir) / args.run_name
    if bag.exists() or bag.is_symlink():
        if not args.overwrite:
            print(f'{bag} exists; not overwritten (give --overwrite to replace it)',
                  file=sys.stderr)
            return 1
        if bag.is_dir() and not bag.is_symlink():
            shutil.rmtree(bag)
        else:
            bag.unlink()
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    from swarm_bringup.lockstep import run_graph
    from swarm_bringup.graph import GraphConfig
    result = run_graph(GraphConfig(num_robots=6, duration=40.0, strategy='clf_ca', seed=1,
                                   bag_dir=args.bag_dir, run_name=args.run_name),
                       log_level='warn')
    final = result.final_metrics
    size = sum(p.stat().st_size for p in bag.rglob('*') if p.is_file())
    print(f'{result.bag_path}: {result.steps} steps in {result.wall_time:.1f} s wall, '
          f'{size / 1e6:.2f} MB; final kappa {final.kappa:g}, delta {final.delta:.3f}, '
          f'delta~ {final.delta_tilde:.3f}, eta {final.eta:.2f} %, '
          f'collisions {final.collisions}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
