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

"""``swarm_experiment``: K runs through the lockstep node graph, one bag per run.

Each run is the real graph (the plant, controller_node, metrics_node on one executor, see
:mod:`swarm_bringup.lockstep`), so a study here is what a user would get by running the
nodes by hand, only faster. The plant is any installed one (entry points
``swarm_clf.plants``): simulator_node, robotarium_plant (the Robotarium's simulator rps,
optionally with one of its barrier certificates) or another package's. Runs go to
``<bag_dir>/<name>/run_<k>/``; run k uses seed ``seed + k`` and every bag records its
seed and parameters. Worker processes run in parallel, each on a ROS domain that no
other process on the machine uses (held by the worker for its lifetime, see
:mod:`swarm_ros.domains`). The analysis of the whole
set (summary table, CSV, JSON and the paper's figures) follows.
"""

from __future__ import annotations

import argparse
from concurrent.futures import as_completed, ProcessPoolExecutor
import multiprocessing
import os
from pathlib import Path
import shutil
import sys
import time
from typing import Sequence

from swarm_bringup.cli_types import arena
from swarm_bringup.graph import GraphConfig, node_parameters
from swarm_core.params import SwarmClfError, SwarmParams
from swarm_core.profiles import PROFILE_NAMES, profile_params
from swarm_core.strategies import STRATEGIES
from swarm_ros.domains import hold_process_domain
from swarm_ros.plant_registry import find_plant, plant_argument, plants

_WORKER_DOMAIN: list[int] = []


def _init_worker() -> None:
    # A domain of the worker's own, never the parent's (inherited in ROS_DOMAIN_ID).
    lease = hold_process_domain(keep_caller=False)
    if lease is not None:  # always, without keep_caller
        _WORKER_DOMAIN.append(lease.domain_id)


def _one_run(config: GraphConfig) -> tuple[str | None, int, float, dict]:
    from swarm_bringup.lockstep import run_graph
    result = run_graph(config, domain_id=_WORKER_DOMAIN[0] if _WORKER_DOMAIN else None,
                       log_level='warn')
    m = result.final_metrics
    final = {}
    if m is not None:
        final = {'kappa': m.kappa, 'delta': m.delta, 'delta_tilde': m.delta_tilde,
                 'collisions': m.collisions}
    return result.bag_path, result.steps, result.wall_time, final


def run_experiment(*, name: str, runs: int, strategy: str = 'clf_ca', shield: bool = True,
                   num_robots: int = 6,
                   duration: float = 40.0, seed: int = 0, params: SwarmParams | None = None,
                   arena: tuple[float, float] = (3.2, 2.0), bag_dir: str = 'bags',
                   workers: int = 2, overwrite: bool = False,
                   progress: bool = True, plant: str = 'simulator_node',
                   barrier_certificate: str = 'none') -> list[str]:
    """Run `runs` lockstep runs through the graph; return their bag paths in run order.

    Each worker process holds a ROS domain that no other process uses while it lives.
    `plant` is an installed plant (`swarm_ros.plant_registry.plants`);
    `barrier_certificate` is for a plant that has them (robotarium_plant: one of
    swarm_robotarium.specs.BARRIER_CERTIFICATES), 'none' with any.

    Raises:
        SwarmClfError: a bad option (names it), or an existing experiment folder without
            `overwrite`.

    """
    params = params or SwarmParams()
    if runs < 1:
        raise SwarmClfError('runs', runs, '1 <= runs')
    if strategy not in STRATEGIES:
        raise SwarmClfError('strategy', strategy, 'one of ' + ', '.join(STRATEGIES))
    if workers < 1:
        raise SwarmClfError('workers', workers, '1 <= workers')
    folder = Path(bag_dir) / name
    node_parameters(GraphConfig(plant=plant, barrier_certificate=barrier_certificate,
                                arena=arena))  # A bad plant or combination fails here.
    if folder.exists():
        if not overwrite:
            raise SwarmClfError(f'{folder} already exists: choose another --name or pass '
                                '--overwrite to replace it')
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    width = len(str(runs - 1))
    jobs = [GraphConfig(num_robots=num_robots, duration=duration, strategy=strategy,
                        shield=shield, seed=seed + k, params=params, bag_dir=str(folder),
                        run_name=f'run_{k:0{width}d}', arena=arena, plant=plant,
                        barrier_certificate=barrier_certificate)
            for k in range(runs)]
    workers = min(workers, runs)
    ctx = multiprocessing.get_context('spawn')
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=runs, unit='run', desc=f'{name} ({strategy}, N={num_robots})',
                   file=sys.stderr)
    paths: dict[int, str] = {}
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                             initializer=_init_worker) as pool:
        futures = {pool.submit(_one_run, job): k for k, job in enumerate(jobs)}
        for future in as_completed(futures):
            path, _steps, _wall, final = future.result()
            if path is None:  # pragma: no cover - every job records to folder
                raise RuntimeError(f'run {futures[future]}: no bag recorded')
            paths[futures[future]] = path
            if bar is not None:
                bar.update(1)
                if final:
                    bar.set_postfix(delta=f'{final["delta"]:.1f}', kappa=f'{final["kappa"]:.2f}')
    if bar is not None:
        bar.close()
    return [paths[k] for k in range(runs)]


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``swarm_experiment``."""
    parser = argparse.ArgumentParser(
        prog='swarm_experiment', description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog='example: swarm_experiment --name sa_n6 --strategy sa --runs 100')
    parser.add_argument('--name', required=True,
                        help='experiment name: bags go to BAG_DIR/NAME/run_<k>/')
    parser.add_argument('--runs', type=int, default=100, help='number of runs K (100)')
    parser.add_argument('--strategy', choices=STRATEGIES, default='clf_ca',
                        help='controller strategy (clf_ca)')
    parser.add_argument('--shield', choices=('on', 'off'), default='on',
                        help="the controller's collision shield for clf_ca and clf_track "
                             "(on); off: the paper's exact law")
    parser.add_argument('--num-robots', '-n', type=int, default=6, help='N (6)')
    parser.add_argument('--duration', type=float, default=40.0,
                        help='simulated seconds per run (40, as in the paper)')
    parser.add_argument('--seed', type=int, default=0, help='seed of run 0; run k: seed + k')
    parser.add_argument('--arena', type=arena, default=(3.2, 2.0), metavar='WxH',
                        help='initial positions uniform in this rectangle [m] (3.2x2.0, '
                             'the Robotarium arena)')
    parser.add_argument('--profile', choices=PROFILE_NAMES, default=PROFILE_NAMES[0],
                        help='robot model, a profile of swarm_core.profiles (its parameter '
                             "file config/<profile>.yaml): table1, the paper's; gritsbot, "
                             "the Robotarium's robot within its simulator V2's wheel speed "
                             'limit (table1)')
    parser.add_argument('--integrator', choices=('exact', 'euler'), default=None,
                        help="integration of one period T (the plant's: exact; euler "
                             'with robotarium_plant, as rps integrates)')
    found = plants()
    parser.add_argument('--plant', choices=list(found), default='simulator_node',
                        type=plant_argument,
                        help='the plant, one of the installed ones: '
                             + '; '.join(f'{name}: {plant.description}'
                                         for name, plant in found.items())
                             + ' (simulator_node)')
    parser.add_argument('--barrier', default='none',
                        help="a plant's barrier certificate, for one that has them "
                             "(robotarium_plant: rps's, safety radius 0.12 m) (none)")
    parser.add_argument('--bag-dir', default='bags', help='folder of experiments (bags)')
    parser.add_argument('--workers', type=int, default=os.cpu_count() or 1,
                        help='parallel worker processes, each on a ROS domain that no '
                             'other process uses (default: CPU count)')
    parser.add_argument('--overwrite', action='store_true',
                        help='replace an existing experiment folder')
    parser.add_argument('--no-analysis', action='store_true',
                        help='skip the summary and figures at the end')
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``swarm_experiment``."""
    args = build_parser().parse_args(argv)
    start = time.perf_counter()
    try:
        integrator = args.integrator or find_plant(args.plant).integrator
        params = profile_params(args.profile, integrator=integrator)
        run_experiment(name=args.name, runs=args.runs, strategy=args.strategy,
                       shield=args.shield == 'on', num_robots=args.num_robots,
                       duration=args.duration, seed=args.seed, params=params,
                       arena=args.arena, bag_dir=args.bag_dir, workers=args.workers,
                       overwrite=args.overwrite, plant=args.plant,
                       barrier_certificate=args.barrier)
    except SwarmClfError as exc:
        print(f'swarm_experiment: {exc}', file=sys.stderr)
        return 2
    except RuntimeError as exc:  # a run that did not finish: what each node waited for
        print(f'swarm_experiment: {exc}', file=sys.stderr)
        return 1
    wall = time.perf_counter() - start
    folder = Path(args.bag_dir) / args.name
    print(f'{args.runs} runs of {args.duration} s in {wall:.1f} s wall -> {folder}')
    if args.no_analysis:
        return 0
    from swarm_analysis.analyze_cli import main as analyze
    return analyze([str(folder), '--figures', '--out', f'{folder}_analysis'])


if __name__ == '__main__':
    sys.exit(main())
