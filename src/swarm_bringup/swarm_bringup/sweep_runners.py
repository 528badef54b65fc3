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

"""The runners of a sweep: a cell's runs through the pure core or the ROS graph.

A runner is the one boundary between a cell and how it is simulated: a module-level
function ``f(cell) -> list[RunSummary]`` in `RUNNERS`, so it can be shipped to a Dask
worker. ``core`` is the pure core's batched rollout (`swarm_core.rollout.rollout_batch`)
with the links; ``graph`` is the ROS node graph in lockstep. `run_cell` runs a cell with
its runner and gives one summary in the schema of ``swarm_analyze``
(`swarm_analysis.summary`, ``swarm_clf.summary/1``) plus the cell's coordinates under
``"cell"``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any, Callable, Sequence, TYPE_CHECKING

import numpy as np
from swarm_analysis.summary import RunSummary, summarize
from swarm_core.geometry import transmit_poses
from swarm_core.initial import random_poses_batch
from swarm_core.packing import delta_star
from swarm_core.rollout import BatchTrajectory, rollout_batch

if TYPE_CHECKING:  # the grid imports RUNNERS from here
    from swarm_bringup.sweep_grid import Cell

__all__ = [
    'RECORDED',
    'RUNNERS',
    'cell_summary',
    'run_cell',
    'run_cell_core',
    'run_cell_graph',
    'run_summaries',
]


#: What `rollout_batch` records for a cell's summary (every step).
RECORDED = ('kappa', 'delta', 'delta_tilde', 'eta', 'min_distance', 'collisions',
            'collision_onsets')

_KAPPA_ONE = 1.0 - 1e-12


def run_summaries(out: BatchTrajectory, cell: Cell,
                  strategy: str | None = None) -> list[RunSummary]:
    """Return one RunSummary per run of a batched rollout recorded every step.

    Args:
        out: `rollout_batch` output with `record_every=1` and at least the metrics of
            `RECORDED` (kappa, delta, delta_tilde, eta, min_distance, collisions,
            collision_onsets).
        cell: The cell the runs belong to.
        strategy: The runs' strategy label (default `cell.label`).

    Returns:
        Summaries in the schema of `swarm_analysis.summary.RunSummary` (times
        from the run start, k T; collisions: pairs starting to overlap).

    """
    m = out.metrics
    # Sample times as the graph stamps them (k T in integer nanoseconds) and the analysis
    # reads them back, so the numbers equal the graph's to the last digit.
    times = (out.record_steps * int(round(cell.period * 1e9))) * 1e-9
    star = delta_star(cell.num_robots)
    runs = []
    for b in range(out.final_poses.shape[0]):
        hits = np.nonzero(m['kappa'][:, b] >= _KAPPA_ONE)[0]
        seed = cell.seed + b
        runs.append(RunSummary(
            path=f'{cell.runner}/{cell.label}/seed_{seed}', name=f'seed_{seed}',
            strategy=cell.label if strategy is None else strategy,
            num_robots=cell.num_robots, seed=seed, steps=int(len(times)),
            duration=float(times[-1] - times[0]),
            kappa=float(m['kappa'][-1, b]), delta=float(m['delta'][-1, b]),
            delta_tilde=float(m['delta_tilde'][-1, b]), eta=float(m['eta'][-1, b]),
            delta_star=star,
            time_to_kappa1=float(times[hits[0]]) if hits.size else math.nan,
            collisions=int(m['collision_onsets'][:, b].sum()),
            collision_steps=int((m['collisions'][:, b] > 0).sum()),
            min_distance=float(m['min_distance'][:, b].min()),
            metrics_checked=0, metrics_mismatches=0, complete=True, warnings=()))
    return runs


def run_cell_core(cell: Cell) -> list[RunSummary]:
    """Run a cell through the pure core: one batched rollout of all its runs.

    The controller sees the poses as a PoseStamped carries them
    (`swarm_core.geometry.transmit_poses`), so an ideal-link cell reproduces the runs of
    the lockstep graph bit for bit.

    Returns:
        One RunSummary per run, in seed order.

    """
    params = cell.params()
    poses0 = random_poses_batch(cell.runs, cell.num_robots, seed=cell.seed,
                                width=cell.arena[0], height=cell.arena[1], params=params)
    links = cell.links()
    out = rollout_batch(poses0, params, cell.strategy, cell.steps, record_every=1,
                        metrics=RECORDED, observe=transmit_poses,
                        links=None if links.ideal else links)
    return run_summaries(out, cell)


def run_cell_graph(cell: Cell) -> list[RunSummary]:
    """Run a cell through the ROS node graph in lockstep, one run after the other.

    Each run is `swarm_bringup.lockstep.run_graph` with the cell's links in the
    controller node (`GraphConfig.links`, run k: link seed + k), recorded to a bag in a
    temporary folder and summarised from it (`summary.summarize_run`), on a ROS domain
    this process holds for itself (`swarm_ros.domains`), so the workers of a Dask
    cluster do not mix. Noise-free cells equal the core runner bit for bit (the graph's
    links are the core's, tests in test/test_graph_inprocess.py).

    Returns:
        One RunSummary per run, in seed order.

    """
    import shutil
    import tempfile

    from swarm_bringup.lockstep import run_graph
    from swarm_analysis.summary import summarize_run
    from swarm_analysis.run_data import read_run
    from swarm_ros.domains import hold_process_domain
    from swarm_bringup.graph import GraphConfig

    hold_process_domain()
    params = cell.params()
    links = cell.links()
    folder = tempfile.mkdtemp(prefix='swarm_sweep_')
    runs = []
    try:
        for k in range(cell.runs):
            seed = cell.seed + k
            config = GraphConfig(
                num_robots=cell.num_robots, strategy=cell.strategy, seed=seed,
                duration=cell.steps * cell.period, params=params, arena=cell.arena,
                transport='batched', bag_dir=folder, run_name=f'seed_{seed}',
                links=None if links.ideal else links.replace(seed=links.seed + k))
            result = run_graph(config, log_level='error')
            if result.bag_path is None:  # pragma: no cover - the run records to bag_dir
                raise RuntimeError(f'{config.run_name}: the run recorded no bag')
            summary = summarize_run(read_run(result.bag_path))
            runs.append(dataclasses.replace(
                summary, strategy=cell.label, path=f'graph/{cell.label}/seed_{seed}',
                name=f'seed_{seed}'))
            shutil.rmtree(result.bag_path, ignore_errors=True)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return runs


#: name -> runner f(cell) -> list[RunSummary]; module-level functions, so Dask can ship
#: them to a worker: the pure core's batched rollout, or the ROS graph in lockstep.
RUNNERS: dict[str, Callable[[Cell], list[RunSummary]]] = {
    'core': run_cell_core, 'graph': run_cell_graph}


def cell_summary(cell: Cell, runs: Sequence[RunSummary]) -> dict[str, Any]:
    """Return the cell's summary document: the ``swarm_clf.summary/1`` schema + "cell"."""
    doc = summarize(list(runs)).as_dict()
    doc['cell'] = cell.to_dict()
    return doc


def run_cell(cell: Cell) -> dict[str, Any]:
    """Run one cell with its runner and return its summary document (what a task does)."""
    start = time.perf_counter()
    doc = cell_summary(cell, RUNNERS[cell.runner](cell))
    doc['cell']['wall_time'] = time.perf_counter() - start
    return doc
