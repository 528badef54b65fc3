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

"""Scheduling a sweep's cells: serially in this process, or as tasks on Dask distributed.

Cells run on a LocalCluster of `workers` processes by default (nothing to set up), on a
running cluster given its scheduler's address (its workers need this workspace
installed), or with 0 workers one after the other in this process. Results are the same
bit for bit whichever way (the core is deterministic). Only the cells without a finished
file in the store (`swarm_bringup.sweep_store`) run, the longest first, and each is
written as soon as it is done.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Sequence

from swarm_bringup.sweep_grid import Cell
from swarm_bringup.sweep_runners import run_cell
from swarm_bringup.sweep_store import CellStore

__all__ = ['run_sweep']


def _cost(cell: Cell) -> float:
    """Return a rough relative cost, to start the longest cells first."""
    factor = 4.0 if cell.strategy == 'clf_predictive' else 1.0
    return factor * cell.runs * cell.steps * cell.num_robots ** 2


def run_sweep(cells: Sequence[Cell], out: str | Path, *, workers: int = 2,
              scheduler: str | None = None,
              progress: Callable[[Cell, dict[str, Any], int, int], None] | None = None
              ) -> list[dict[str, Any]]:
    """Run the cells that have no summary file yet, writing each as it finishes.

    Args:
        cells: Cells to run.
        out: Output folder; summaries go to OUT/cells/<key>.json.
        workers: Worker processes of the LocalCluster; 0 runs the cells here, serially.
        scheduler: Address of a Dask scheduler to use instead of a LocalCluster.
        progress: Called as progress(cell, summary, done, total) after each new cell.

    Returns:
        The summary documents of all cells, in the order of `cells`.

    """
    store = CellStore(out)
    store.folder.mkdir(parents=True, exist_ok=True)
    todo = [c for c in cells if not store.finished(c)]
    todo.sort(key=_cost, reverse=True)
    total = len(todo)

    def done(cell: Cell, doc: dict[str, Any], count: int) -> None:
        store.write(cell, doc)
        if progress is not None:
            progress(cell, doc, count, total)

    if todo and scheduler is None and workers == 0:
        for count, cell in enumerate(todo, 1):
            done(cell, run_cell(cell), count)
    elif todo:
        from distributed import as_completed, Client, LocalCluster
        cluster = None
        if scheduler is None:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = Client(cluster)
        else:
            client = Client(scheduler)
        try:
            futures = {client.submit(run_cell, cell, key=f'swarm-cell-{cell.key}',
                                     pure=False): cell for cell in todo}
            for count, future in enumerate(as_completed(futures), 1):
                done(futures[future], future.result(), count)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    return [store.read(c) for c in cells]
