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

"""Tests of swarm_sweep: cells, resumption, the summary schema, Dask against serial."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from swarm_analysis.summary import RunSummary, summarize, SUMMARY_SCHEMA
from swarm_bringup import sweep
from swarm_bringup.sweep_grid import build_cells, Cell, Grid
from swarm_bringup.sweep_outputs import SWEEP_SCHEMA
from swarm_bringup.sweep_runners import run_cell
from swarm_bringup.sweep_schedule import run_sweep
from swarm_core.geometry import transmit_poses
from swarm_core.initial import random_poses_batch
from swarm_core.links import LinkConfig
from swarm_core.metrics import compute_metrics
from swarm_core.params import SwarmClfError
from swarm_core.rollout import rollout_batch

SMALL = Grid(strategies=('clf_ca', 'clf_ca+comp', 'clf_predictive'), delays=(0, 2),
             losses=(0.0, 0.2), noises=(0.0, 0.003), design='star', runs=3, duration=2.0)


def dataclass_replace(grid, **changes):
    """Return the grid with some axes changed."""
    return dataclasses.replace(grid, **changes)


def _without_wall_time(doc):
    doc = json.loads(json.dumps(doc))
    doc['cell'].pop('wall_time')
    return doc


def test_grid_and_star_designs():
    grid = Grid(strategies=('clf_ca', 'clf_ca+comp'), num_robots=(6, 8), periods=(0.033,),
                delays=(0, 1, 2), losses=(0.0, 0.1), noises=(0.0,), runs=2)
    cells = build_cells(grid)
    # clf_ca: 2 x 3 x 2 = 12; compensated: the 2 N x (3 x 2 - 1) cells with a delay or a
    # loss (without either the prediction changes nothing: the plain cell, run once).
    assert len(cells) == 12 + 10
    assert len({c.key for c in cells}) == len(cells)
    star = build_cells(dataclass_replace(grid, design='star'))
    # Per strategy: the baseline, N = 8, delays 1 and 2, loss 0.1.
    assert len(star) == 5 + 3
    comp = [c for c in star if c.compensate]
    assert {(c.pose_delay, c.bit_delay, c.pose_loss, c.bit_loss) for c in comp} == \
        {(1, 1, 0.0, 0.0), (2, 2, 0.0, 0.0), (0, 0, 0.1, 0.1)}
    bits = build_cells(dataclass_replace(grid, delay_on='bits', loss_on='poses',
                                         design='star'))
    assert {(c.pose_delay, c.bit_delay) for c in bits} == {(0, 0), (0, 1), (0, 2)}
    assert {(c.pose_loss, c.bit_loss) for c in bits} == {(0.0, 0.0), (0.1, 0.0)}


@pytest.mark.parametrize('changes,name', [
    ({'strategies': ('nope',)}, 'strategy'), ({'design': 'cube'}, 'design'),
    ({'delays': (-1,)}, 'delay'), ({'losses': (1.5,)}, 'loss'),
    ({'noises': ()}, 'noises'), ({'delay_on': 'up'}, 'delay_on'),
    ({'runs': 0}, 'runs'), ({'periods': (0.0,)}, 'period')])
def test_bad_grids_are_refused_with_a_name(changes, name):
    with pytest.raises(SwarmClfError, match=name):
        build_cells(dataclass_replace(SMALL, **changes))


def test_a_cell_summary_is_in_the_analysis_schema_and_matches_the_rollout():
    cell = Cell(strategy='clf_ca', pose_delay=1, bit_loss=0.1, runs=3, duration=3.0, seed=4)
    doc = run_cell(cell)
    assert doc['schema'] == SUMMARY_SCHEMA and doc['errors'] == []
    runs = [RunSummary(**{**r, 'warnings': tuple(r['warnings']),
                          'time_to_kappa1': r['time_to_kappa1'] or float('nan')})
            for r in doc['runs']]
    assert summarize(runs).as_dict()['groups'] == doc['groups']
    assert doc['groups'][0]['strategy'] == 'clf_ca' and doc['groups'][0]['runs'] == 3
    assert Cell.from_dict(doc['cell']) == cell
    # The final values are the rollout's, run k with seed 4 + k (poses and links).
    poses0 = random_poses_batch(3, 6, seed=4, params=cell.params())
    out = rollout_batch(poses0, cell.params(), 'clf_ca', cell.steps, observe=transmit_poses,
                        links=LinkConfig(pose_delay=1, bit_loss=0.1, seed=4))
    final = compute_metrics(out.final_poses, cell.params())
    np.testing.assert_array_equal([r['delta'] for r in doc['runs']], final.delta)
    assert [r['seed'] for r in doc['runs']] == [4, 5, 6]
    assert all(r['steps'] == cell.steps + 1 for r in doc['runs'])


def test_resumes_without_redoing_finished_cells(tmp_path):
    cells = build_cells(SMALL)
    seen = []

    def stop_after_two(cell, doc, count, total):
        seen.append(cell.key)
        if count == 2:
            raise KeyboardInterrupt  # the sweep is interrupted here

    with pytest.raises(KeyboardInterrupt):
        run_sweep(cells, tmp_path, workers=0, progress=stop_after_two)
    files = sorted((tmp_path / 'cells').glob('*.json'))
    assert sorted(f.stem for f in files) == sorted(seen)  # each written as it finished
    assert not list((tmp_path / 'cells').glob('.*'))  # and no temporary file left
    cut, intact = files
    cut.write_text(cut.read_text()[:50])  # a damaged file does not count as finished
    intact_text = intact.read_text()
    redone = []
    docs = run_sweep(cells, tmp_path, workers=0,
                     progress=lambda cell, doc, count, total: redone.append(cell.key))
    assert sorted(redone) == sorted(c.key for c in cells if c.key != intact.stem)
    assert intact.read_text() == intact_text
    assert [d['cell']['key'] for d in docs] == [c.key for c in cells]
    again = []
    run_sweep(cells, tmp_path, workers=0, progress=lambda *a: again.append(a))
    assert again == []


def test_a_local_dask_cluster_of_two_workers_equals_a_serial_run(tmp_path):
    cells = build_cells(SMALL)
    serial = run_sweep(cells, tmp_path / 'serial', workers=0)
    dask = run_sweep(cells, tmp_path / 'dask', workers=2)
    # Per strategy the baseline, delay 2, loss 0.2, noise 0.003; compensated: 2 of them.
    assert len(serial) == len(cells) == 4 + 4 + 2
    for a, b in zip(serial, dask):
        assert _without_wall_time(a) == _without_wall_time(b)
    # The link settings matter: some cells differ from the baseline.
    etas = {d['cell']['key']: d['groups'][0]['eta']['mean'] for d in serial}
    assert len(set(etas.values())) > len(cells) // 2


def test_command_line_writes_cells_table_and_plots(tmp_path, capsys):
    out = tmp_path / 'sweep'
    code = sweep.main(['--strategies', 'clf_ca', 'clf_ca+comp', '--delays', '0', '1',
                       '--losses', '0', '0.3', '--noises', '0', '0.002', '--periods',
                       '0.033', '0.02', '--design', 'star', '--runs', '2', '--duration',
                       '1.5', '--workers', '0', '--out', str(out), '-q'])
    assert code == 0
    table = (out / 'table.md').read_text()
    assert table.count('\n') == 2 + len(list((out / 'cells').glob('*.json')))
    for name in ('eta_vs_delay', 'eta_vs_loss', 'eta_vs_noise', 'eta_vs_T',
                 'collisions_vs_delay'):
        assert (out / f'{name}.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    doc = json.loads((out / 'sweep.json').read_text())
    assert doc['schema'] == SWEEP_SCHEMA and len(doc['cells']) == 5 + 2
    assert sweep.main(['--strategies', 'bogus', '--out', str(out)]) == 2
    assert 'strategy' in capsys.readouterr().err


def test_the_graph_runner_equals_the_core_runner_where_links_matter():
    common = {'strategy': 'clf_ca', 'pose_delay': 1, 'bit_loss': 0.1, 'runs': 2,
              'duration': 2.0, 'seed': 4}
    core = run_cell(Cell(**common))
    graph = run_cell(Cell(**common, runner='graph'))
    assert graph['errors'] == [] and len(graph['runs']) == 2
    for a, b in zip(core['runs'], graph['runs']):
        assert b['complete'] and b['seed'] == a['seed'] and b['steps'] == a['steps']
        for name in ('kappa', 'delta', 'delta_tilde', 'eta', 'min_distance', 'collisions'):
            assert b[name] == a[name], name
    assert graph['cell']['runner'] == 'graph'
