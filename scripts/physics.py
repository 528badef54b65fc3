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

"""The Table 2 set-up on the MuJoCo physics (``make physics``): the grid, resumable.

In process, without a ROS graph: each run is the pure core law (`decide`) on the poses
a motion capture gives (late, noisy) and `swarm_mujoco.model.MujocoSwarm` as the plant
(`swarm_mujoco.runs.physics_run`), and the same run on the kinematic plant (the core's
`step`, same motion capture) as its reference.

Cells, for N = 6, 20, 50 with 100, 100 and 50 runs (seeds 0..runs-1): clf_ca with the
ideal shield (margin 0, on the poses as measured) and with the robust one (the poses
brought forward through the bits already sent, as the controller's plant_latency does,
and mujoco_plant's compensated declared bound as the margin) at a latency of 0, 1 and 2
periods and a noise of 0 and 2 mm (10 mrad on theta), and sa at
latency 0 and no noise; each on the physics and on the kinematic plant. All N = 6 cells
first, then N = 20, then N = 50; each physics cell followed by its kinematic one.

The store (--store, docs/physics/runs/): one JSONL file per cell, one line per finished
run (appended and flushed as it finishes). A restart skips the seeds a cell holds; a
truncated last line (a run cut by a kill) is dropped with a warning and run again.
Ctrl-C (SIGINT or SIGTERM, also in the background) stops cleanly: the runs still in
flight finish and are kept (Ctrl-C again abandons them). --report-only writes
docs/physics/ from the store without running: summary.json (schema
swarm_clf.summary/1, one group per cell, with plant, latency, noise_xy, shield,
runs_with_contact, contacts_total, and complete = false for a cell with fewer runs than
asked), summary.csv, physics.md and physics.png.
"""

from __future__ import annotations

import argparse
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
import csv
from dataclasses import asdict, dataclass
import fnmatch
import json
import math
from pathlib import Path
import platform
import signal
import sys
import time
from typing import Any, Iterable

import numpy as np
from swarm_analysis.summary import group_fields, STAT_FIELDS, SUMMARY_SCHEMA
from swarm_core.params import SwarmParams
from swarm_core.strategies import get_strategy
from swarm_mujoco.mismatch import declared_pose_error, mismatch, period_errors
from swarm_mujoco.runs import label, NOISE_THETA_PER_XY, physics_run, robust_margin

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / 'docs' / 'physics'

#: N -> runs of the full grid.
RUNS = {6: 100, 20: 100, 50: 50}
LATENCIES = (0, 1, 2)
NOISES = (0.0, 0.002)
PLANTS = ('mujoco', 'kinematic')
#: The settings a stored run must share with its cell (else the store is another set-up).
SHARED = ('strategy', 'plant', 'num_robots', 'latency', 'noise_xy', 'noise_theta',
          'duration', 'shield')


@dataclass(frozen=True)
class Cell:
    """One cell of the grid: a strategy, shield, latency, noise, plant and N."""

    num_robots: int
    strategy: str
    shield: str
    latency: int
    noise_xy: float
    plant: str
    runs: int

    @property
    def compensate(self) -> bool:
        """Return whether its poses are brought forward (the robust shield's cells)."""
        return self.shield == 'robust'

    @property
    def label(self) -> str:
        """Return the strategy label of its runs (clf_ca, clf_ca_robust+comp, sa)."""
        return label(self.strategy, self.shield, self.compensate)

    @property
    def noise_theta(self) -> float:
        """Return the heading noise bound [rad]."""
        return NOISE_THETA_PER_XY * self.noise_xy

    @property
    def name(self) -> str:
        """Return its store name, e.g. n6_clf_ca_robust+comp_mujoco_lat1_noise2mm."""
        return (f'n{self.num_robots}_{self.label}_{self.plant}_lat{self.latency}_noise'
                f'{self.noise_xy * 1e3:g}mm')

    def reference(self) -> 'Cell':
        """Return the same cell on the other plant."""
        other = 'kinematic' if self.plant == 'mujoco' else 'mujoco'
        return Cell(**{**asdict(self), 'plant': other})


def grid(runs: dict[int, int] = RUNS, only_n: Iterable[int] | None = None,
         pattern: str | None = None) -> list[Cell]:
    """Return the cells in their run order (see the module docstring)."""
    cells = []
    for n, count in runs.items():
        if only_n and n not in only_n:
            continue
        conditions = [('clf_ca', shield, lat, noise) for lat in LATENCIES
                      for noise in NOISES for shield in ('ideal', 'robust')]
        conditions.append(('sa', 'ideal', 0, 0.0))
        for strategy, shield, lat, noise in conditions:
            for plant in PLANTS:
                cell = Cell(n, strategy, shield, lat, noise, plant, count)
                if pattern is None or fnmatch.fnmatchcase(cell.name, pattern):
                    cells.append(cell)
    return cells


# -- the store --------------------------------------------------------------------------


def read_cell(store: Path, cell: Cell, duration: float,
              warn: list[str] | None = None) -> dict[int, dict[str, Any]]:
    """Return a cell's stored runs by seed (warnings appended to `warn`).

    A line that does not parse is skipped with a warning (a truncated last line: the run
    was cut). A stored run of other settings than the cell's (another duration, ...)
    stops with SystemExit: that store holds another set-up.
    """
    path = store / f'{cell.name}.jsonl'
    out: dict[int, dict[str, Any]] = {}
    if not path.exists():
        return out
    lines = path.read_text(encoding='utf-8').split('\n')
    expected = {'strategy': cell.label, 'plant': cell.plant, 'num_robots': cell.num_robots,
                'latency': cell.latency, 'noise_xy': cell.noise_xy,
                'noise_theta': cell.noise_theta, 'duration': None, 'shield': cell.shield}
    for number, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
            seed = int(record['seed'])
        except (ValueError, KeyError, TypeError):
            last = number == len(lines) or (number == len(lines) - 1 and not lines[-1])
            what = 'truncated last line' if last else 'unreadable line'
            message = f'{path}:{number}: {what} skipped (its run is run again)'
            print(f'warning: {message}', file=sys.stderr)
            if warn is not None:
                warn.append(message)
            continue
        for key in SHARED:
            want = expected[key]
            got = record.get(key)
            if key == 'duration':
                same = got is not None and math.isclose(
                    got, round(duration / SwarmParams().T) * SwarmParams().T,
                    rel_tol=1e-9)
            else:
                same = got == want or (isinstance(want, float) and got is not None
                                       and math.isclose(got, want, rel_tol=1e-12))
            if not same:
                raise SystemExit(f'{path}:{number}: a run with {key} = {got!r}, not '
                                 f'{want if key != "duration" else duration!r}: this store '
                                 'holds another set-up (use another --store)')
        out[seed] = record
    return out


def repair(store: Path, cell: Cell) -> None:
    """Cut a cell's file after its last complete line (before appending to it)."""
    path = store / f'{cell.name}.jsonl'
    if not path.exists():
        return
    data = path.read_bytes()
    if data and not data.endswith(b'\n'):
        print(f'warning: {path}: truncated last line dropped (its run is run again)',
              file=sys.stderr)
        path.write_bytes(data[:data.rfind(b'\n') + 1])


def append(store: Path, cell: Cell, record: dict[str, Any]) -> None:
    """Append one finished run to its cell's file, flushed."""
    store.mkdir(parents=True, exist_ok=True)
    with (store / f'{cell.name}.jsonl').open('a', encoding='utf-8') as f:
        f.write(json.dumps(record, allow_nan=False) + '\n')
        f.flush()


# -- running ----------------------------------------------------------------------------


def _ignore_sigint() -> None:
    """Let the workers finish their run on Ctrl-C; the main process stops the grid."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def task(cell: Cell, seed: int, duration: float) -> dict[str, Any]:
    """Run one run of a cell (in a worker)."""
    return physics_run(cell.num_robots, seed, cell.strategy, cell.shield, cell.latency,
                       cell.noise_xy, cell.noise_theta, duration=duration, plant=cell.plant,
                       compensate=cell.compensate)


def run_grid(cells: list[Cell], store: Path, duration: float, workers: int) -> bool:
    """Run every run the store lacks; return False if stopped by Ctrl-C."""
    todo: list[tuple[Cell, int]] = []
    for cell in cells:
        repair(store, cell)
        stored = read_cell(store, cell, duration)
        todo += [(cell, seed) for seed in range(cell.runs) if seed not in stored]
    total = len(todo)
    print(f'{total} runs to do in {len(cells)} cells ({workers} workers; store {store})',
          file=sys.stderr)
    start = time.monotonic()
    finished = 0

    def note(cell: Cell, seed: int, record: dict[str, Any]) -> None:
        nonlocal finished
        append(store, cell, record)
        finished += 1
        elapsed = time.monotonic() - start
        eta = elapsed / finished * (total - finished)
        print(f'[{finished}/{total}] {cell.name} seed {seed}: {record["wall_s"]:.1f} s, '
              f'delta~ {record["delta_tilde"]:.3f}, contacts {record["contacts"]}, '
              f'elapsed {elapsed / 60:.1f} min, left ~{eta / 60:.0f} min', file=sys.stderr,
              flush=True)

    if workers <= 0:
        try:
            for cell, seed in todo:
                note(cell, seed, task(cell, seed, duration))
        except KeyboardInterrupt:
            print('stopped: the finished runs are kept', file=sys.stderr)
            return False
        return True
    executor = ProcessPoolExecutor(max_workers=workers, initializer=_ignore_sigint)
    pending = iter(todo)
    running: dict[Future, tuple[Cell, int]] = {}

    def fill() -> None:
        while len(running) < workers:
            item = next(pending, None)
            if item is None:
                return
            running[executor.submit(task, item[0], item[1], duration)] = item

    def collect(futures: Iterable[Future]) -> None:
        for future in futures:
            cell, seed = running.pop(future)
            if future.cancelled():
                continue
            error = future.exception()
            if error is not None:
                print(f'error: {cell.name} seed {seed}: {type(error).__name__}: {error}',
                      file=sys.stderr)
                continue
            note(cell, seed, future.result())

    stopped = False
    try:
        fill()
        while running:
            done, _ = wait(list(running), return_when=FIRST_COMPLETED)
            collect(done)
            fill()
    except KeyboardInterrupt:
        stopped = True
        for future in list(running):
            if future.cancel():
                running.pop(future)
        print(f'stopping: {len(running)} runs in flight finish and are kept (Ctrl-C '
              'again abandons them)', file=sys.stderr)
        try:
            while running:
                done, _ = wait(list(running), return_when=FIRST_COMPLETED)
                collect(done)
        except KeyboardInterrupt:
            # The executor has no public way to stop its workers mid-run.
            for process in list(getattr(executor, '_processes', {}).values()):
                process.terminate()
            print(f'abandoned {len(running)} runs in flight', file=sys.stderr)
    finally:
        executor.shutdown(wait=not stopped, cancel_futures=True)
    return not stopped


# -- the report -------------------------------------------------------------------------


def _stats(values: Iterable[Any]) -> dict[str, float | None]:
    """Mean, min, max and population std of the finite values (None if none)."""
    arr = np.array([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if not arr.size:
        return {'mean': None, 'min': None, 'max': None, 'std': None}
    return {'mean': float(arr.mean()), 'min': float(arr.min()), 'max': float(arr.max()),
            'std': float(arr.std())}


def group(cell: Cell, runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Return the summary group of one cell (Table 2 schema plus the physics' fields)."""
    out: dict[str, Any] = {'strategy': cell.label, 'num_robots': cell.num_robots,
                           'runs': len(runs), 'incomplete_runs': 0}
    for name in STAT_FIELDS:
        out[name] = _stats(r[name] for r in runs)
    physics = cell.plant == 'mujoco'
    wanted = sum(r['wanted'] for r in runs)
    margin = robust_margin(SwarmParams(), cell.latency, cell.noise_xy, cell.noise_theta,
                           cell.compensate)[0] if cell.shield == 'robust' else 0.0
    out.update(
        runs_kappa1=sum(r['time_to_kappa1'] is not None for r in runs),
        collisions_total=sum(r['collisions'] for r in runs),
        runs_with_collision=sum(r['collisions'] > 0 for r in runs),
        metrics_mismatches=0,
        plant=cell.plant, latency=cell.latency, noise_xy=cell.noise_xy,
        noise_theta=cell.noise_theta, shield_margin=margin,
        shield=cell.shield if get_strategy(cell.strategy).shielded else 'own stop',
        runs_with_contact=sum(r['contacts'] > 0 for r in runs) if physics else None,
        contacts_total=sum(r['contacts'] for r in runs) if physics else None,
        min_distance_over_r=min((r['min_distance_over_r'] for r in runs), default=None),
        demoted_fraction=sum(r['demoted'] for r in runs) / wanted if wanted else None,
        wall_s=_stats(r['wall_s'] for r in runs),
        runs_asked=cell.runs, complete=len(runs) >= cell.runs, cell=cell.name)
    return out


EXTRA_FIELDS = ('plant', 'latency', 'noise_xy', 'noise_theta', 'shield', 'shield_margin',
                'runs_with_contact', 'contacts_total', 'min_distance_over_r',
                'demoted_fraction', 'wall_s_mean', 'runs_asked', 'complete', 'cell')


def write_csv(groups: list[dict[str, Any]], path: Path) -> None:
    """Write summary.csv: the Table 2 columns, then the physics' ones."""
    fields = group_fields() + list(EXTRA_FIELDS)
    with path.open('w', newline='', encoding='utf-8') as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        for g in groups:
            row = {k: g[k] for k in fields if k in g}
            for name in STAT_FIELDS:
                for stat in ('mean', 'min', 'max', 'std'):
                    row[f'{name}_{stat}'] = g[name][stat]
            row['wall_s_mean'] = g['wall_s']['mean']
            writer.writerow({k: ('' if v is None else repr(v) if isinstance(v, float)
                                 else v) for k, v in row.items()})


def mismatch_table(periods: int) -> list[dict[str, Any]]:
    """Return the physics' model mismatch and the declared bound per latency and noise."""
    params = SwarmParams()
    rows = []
    for latency in LATENCIES:
        for noise in NOISES:
            table = mismatch(period_errors(params, periods=periods, latency=latency,
                                           noise_xy=noise,
                                           noise_theta=NOISE_THETA_PER_XY * noise))
            row = {'latency': latency, 'noise_xy': noise,
                   'noise_theta': NOISE_THETA_PER_XY * noise, 'periods': periods,
                   'position': table['all']['position'], 'heading': table['all']['heading'],
                   'declared': declared_pose_error(params, latency, noise,
                                                   NOISE_THETA_PER_XY * noise)}
            margin, compensated = robust_margin(params, latency, noise,
                                                NOISE_THETA_PER_XY * noise, True)
            row['declared_compensated'] = margin if compensated else None
            rows.append(row)
    return rows


def _f(value: Any, digits: int = 4) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return '-'
    return f'{value:.{digits}g}'


def _diff(a: Any, b: Any) -> str:
    return '-' if a is None or b is None else f'{a - b:+.3g}'


def _n(g: dict[str, Any] | None, key: str) -> str:
    """Return a count of a group, '-' for a group without runs."""
    return '-' if not g or not g['runs'] or g[key] is None else str(g[key])


def _relative(a: Any, b: Any) -> str:
    return '-' if a is None or b is None or b == 0 else f'{(a - b) / b * 100.0:+.2g}'


def markdown(groups: list[dict[str, Any]], mism: list[dict[str, Any]], status: str,
             warnings: list[str]) -> str:
    """Return physics.md."""
    by = {g['cell']: g for g in groups}
    lines = [
        '# Table 2 on the MuJoCo physics (`make physics`)', '',
        'Written by `scripts/physics.py` from its store (`docs/physics/runs/`, one JSONL '
        'file per cell); do not edit by hand.', '',
        'Each run is in process, without a ROS graph: the pure core law '
        '(`swarm_core.strategies.decide`, with the shield) on the poses a motion capture '
        'gives (`swarm_mujoco.mocap.Mocap`: `latency` periods late, uniform noise within '
        '+-noise on x and y and +-5 noise rad/m on theta, then as a PoseStamped carries '
        'them), and `swarm_mujoco.model.MujocoSwarm` as the plant '
        '(`swarm_mujoco.runs.physics_run`). The kinematic reference is the same loop '
        "with the core's `step` as the plant. Table 2 set-up: T = 0.033 s, 40 s, "
        'initial poses `random_poses(N, seed, 3.2 m x 2.0 m)`, seeds 0..runs-1. Ideal '
        'shield (clf_ca): margin 0, on the poses as measured; robust (clf_ca_robust+comp): '
        "the poses brought forward through the bits already sent (as the controller's "
        "`plant_latency` does, `swarm_core.latency.PlantLatency`), margin = mujoco_plant's "
        'compensated declared pose error (`swarm_mujoco.mismatch.declared_pose_error(..., '
        'compensated=True)`) of the latency and noise. '
        'Collisions: pairs starting to be closer than 2 r (as swarm_analyze counts '
        'them); contacts: MuJoCo body contacts between robot discs (onsets). '
        'metrics_mismatches is 0 by construction: the metrics are computed once from the '
        'true poses, nothing is recorded to check them against.', '',
        'What the robust shield assumes: over each period every true centre stays within '
        "the margin of the kinematic model's path from the pose brought forward (the "
        'compensated bound: latency + 1 periods of the model error measured at the '
        "default physical constants, the heading errors' turn of the later chords, plus "
        'the noise bound), and every bit sent arrives. It guarantees nothing for '
        'unbounded noise, a latency beyond the declared one, other physical constants, or '
        'once bodies touch. sa has no shield: its own stop keeps bodies from overlapping '
        '(2 r) on the poses as measured.', '',
        f'**Status: {status}.**', '']
    for n in sorted({g['num_robots'] for g in groups}):
        if not any(g['runs'] for g in groups if g['num_robots'] == n):
            lines += [f'## N = {n}', '', 'No run stored yet.', '']
            continue
        lines += [f'## N = {n}', '',
                  '| strategy | latency | noise [mm] | runs phys / kin | delta phys / kin '
                  '| delta~ phys / kin | delta~ phys - kin [%] | eta [%] phys / kin '
                  '| kappa = 1 phys / kin '
                  '| min d / r phys | collisions phys / kin | runs with contact |',
                  '| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |']
        for g in groups:
            if g['num_robots'] != n or g['plant'] != 'mujoco':
                continue
            k = by.get(g['cell'].replace('_mujoco_', '_kinematic_'))
            k = k if k and k['runs'] else None
            if not g['runs'] and not k:
                continue
            lines.append(
                f'| {g["strategy"]} | {g["latency"]} | {g["noise_xy"] * 1e3:g} '
                f'| {g["runs"]} / {k["runs"] if k else 0} '
                f'| {_f(g["delta"]["mean"])} / {_f(k["delta"]["mean"]) if k else "-"} '
                f'| {_f(g["delta_tilde"]["mean"])} / '
                f'{_f(k["delta_tilde"]["mean"]) if k else "-"} '
                f'| {_relative(g["delta_tilde"]["mean"], k and k["delta_tilde"]["mean"])} '
                f'| {_f(g["eta"]["mean"])} / {_f(k["eta"]["mean"]) if k else "-"} '
                f'| {_n(g, "runs_kappa1")} / {_n(k, "runs_kappa1")} '
                f'| {_f(g["min_distance_over_r"])} '
                f'| {_n(g, "collisions_total")} / {_n(k, "collisions_total")} '
                f'| {_n(g, "runs_with_contact")} |')
        lines += ['', f'What the robust margin costs at N = {n} (robust minus ideal, '
                  'physics, means over the runs):', '',
                  '| latency | noise [mm] | margin [mm] | delta~ | eta [%] '
                  '| t(kappa = 1) [s] | demoted share ideal / robust '
                  '| runs with contact ideal / robust |',
                  '| --- | --- | --- | --- | --- | --- | --- | --- |']
        for lat in LATENCIES:
            for noise in NOISES:
                tag = f'lat{lat}_noise{noise * 1e3:g}mm'
                i = by.get(f'n{n}_clf_ca_mujoco_{tag}')
                r = by.get(f'n{n}_{label("clf_ca", "robust", True)}_mujoco_{tag}')
                if not i or not r or not (i['runs'] or r['runs']):
                    continue
                lines.append(
                    f'| {lat} | {noise * 1e3:g} | {r["shield_margin"] * 1e3:.3g} '
                    f'| {_diff(r["delta_tilde"]["mean"], i["delta_tilde"]["mean"])} '
                    f'| {_diff(r["eta"]["mean"], i["eta"]["mean"])} '
                    f'| {_diff(r["time_to_kappa1"]["mean"], i["time_to_kappa1"]["mean"])} '
                    f'| {_f(i["demoted_fraction"], 3)} / {_f(r["demoted_fraction"], 3)} '
                    f'| {_n(i, "runs_with_contact")} / {_n(r, "runs_with_contact")} |')
        lines.append('')
    lines += ['## Model mismatch and the declared bound', '',
              'One period of physics against the kinematic model from the pose as measured '
              '(`swarm_mujoco.mismatch.period_errors`, 4 robots apart, random modes, '
              f'{mism[0]["periods"] if mism else 0} periods), all modes; the declared bound '
              "is the robust shield's margin.", '',
              '| latency | noise [mm / mrad] | position mean / p99 / max [mm] '
              '| heading mean / p99 / max [mrad] | declared bound [mm] '
              '| compensated bound [mm] |',
              '| --- | --- | --- | --- | --- | --- |']
    for row in mism:
        p, h = row['position'], row['heading']
        comp = row['declared_compensated']
        lines.append(
            f'| {row["latency"]} | {row["noise_xy"] * 1e3:g} / '
            f'{row["noise_theta"] * 1e3:g} | {p["mean"] * 1e3:.3f} / {p["p99"] * 1e3:.3f} '
            f'/ {p["max"] * 1e3:.3f} | {h["mean"] * 1e3:.2f} / {h["p99"] * 1e3:.2f} / '
            f'{h["max"] * 1e3:.2f} | {row["declared"] * 1e3:.3f} '
            f'| {"-" if comp is None else f"{comp * 1e3:.3f}"} |')
    lines += ['', '![delta~ and runs with contact per cell](physics.png)', '']
    if warnings:
        lines += ['Store warnings:', ''] + [f'- {w}' for w in warnings] + ['']
    return '\n'.join(lines)


def figure(groups: list[dict[str, Any]], path: Path) -> None:
    """Draw delta~ (mean, std) and runs with contact per cell: ideal/robust, phys/kin."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    ns = sorted({g['num_robots'] for g in groups})
    fig, axes = plt.subplots(2, max(1, len(ns)), figsize=(5.0 * max(1, len(ns)), 7.0),
                             squeeze=False)
    conditions = [(lat, noise) for lat in LATENCIES for noise in NOISES]
    ticks = [f'L{lat}\n{noise * 1e3:g} mm' for lat, noise in conditions] + ['sa']
    robust = label('clf_ca', 'robust', True)
    series = [('clf_ca', 'mujoco', 'ideal, physics'), (robust, 'mujoco', 'robust, physics'),
              ('clf_ca', 'kinematic', 'ideal, kinematic'),
              (robust, 'kinematic', 'robust, kinematic')]
    by = {(g['num_robots'], g['strategy'], g['plant'], g['latency'], g['noise_xy']): g
          for g in groups}
    width = 0.2
    for col, n in enumerate(ns):
        top, bottom = axes[0][col], axes[1][col]
        for s, (strategy, plant, name) in enumerate(series):
            xs, ys, es, cs = [], [], [], []
            for i, (lat, noise) in enumerate(conditions):
                g = by.get((n, strategy, plant, lat, noise))
                if not g or not g['runs']:
                    continue
                xs.append(i + (s - 1.5) * width)
                ys.append(g['delta_tilde']['mean'])
                es.append(g['delta_tilde']['std'])
                cs.append(g['runs_with_contact'] or 0)
            if not xs:
                continue
            top.errorbar(xs, ys, yerr=es, fmt='o', label=name, capsize=2)
            if plant == 'mujoco':
                bottom.bar(xs, cs, width=width, label=name)
        for j, plant in enumerate(PLANTS):
            g = by.get((n, 'sa', plant, 0, 0.0))
            if g and g['runs']:
                x = len(conditions) + (j - 0.5) * width
                top.errorbar([x], [g['delta_tilde']['mean']],
                             yerr=[g['delta_tilde']['std']], fmt='s', capsize=2,
                             color='grey', label=f'sa, {plant}')
                if plant == 'mujoco':
                    bottom.bar([x], [g['runs_with_contact'] or 0], width=width,
                               color='grey')
        top.set_yscale('log')
        top.set_title(f'N = {n}')
        top.set_ylabel('final delta~ (mean, std)')
        bottom.set_ylabel('runs with a body contact (physics)')
        bottom.set_ylim(0, max([1.0, *bottom.get_ylim()[1:]]))
        for ax in (top, bottom):
            ax.set_xlim(-0.5, len(ticks) - 0.5)
            ax.set_xticks(range(len(ticks)))
            ax.set_xticklabels(ticks, fontsize=8)
        for ax in (top, bottom):
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def report(cells: list[Cell], store: Path, out: Path, duration: float,
           mismatch_periods: int) -> dict[str, Any]:
    """Write summary.json, summary.csv, physics.md and physics.png from the store."""
    warnings: list[str] = []
    groups = []
    for cell in cells:
        runs = read_cell(store, cell, duration, warnings)
        groups.append(group(cell, [runs[s] for s in sorted(runs)]))
    complete = sum(g['complete'] for g in groups)
    done = sum(min(g['runs'], g['runs_asked']) for g in groups)
    asked = sum(g['runs_asked'] for g in groups)
    status = f'{complete} cells of {len(groups)} complete ({done} of {asked} runs)'
    mism = mismatch_table(mismatch_periods)
    out.mkdir(parents=True, exist_ok=True)
    summary = {'schema': SUMMARY_SCHEMA, 'groups': groups, 'runs': [],
               'errors': warnings, 'refused': [], 'status': status,
               'store': str(store), 'duration': duration, 'mismatch': mism,
               'machine': platform.machine()}
    (out / 'summary.json').write_text(json.dumps(summary, indent=2, allow_nan=False)
                                      + '\n', encoding='utf-8')
    write_csv(groups, out / 'summary.csv')
    (out / 'physics.md').write_text(markdown(groups, mism, status, warnings),
                                    encoding='utf-8')
    figure(groups, out / 'physics.png')
    print(status, file=sys.stderr)
    return summary


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """Parse the command line."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--only-n', type=int, nargs='+', choices=sorted(RUNS),
                        help='only these N (all)')
    parser.add_argument('--runs', type=int, help='runs per cell at every N (100, 100, 50)')
    parser.add_argument('--runs-scale', type=float, default=1.0,
                        help='factor on the runs per cell (1)')
    parser.add_argument('--cells', help='only the cells whose name matches this glob, '
                        'e.g. "n6_clf_ca_*_lat1_*"')
    parser.add_argument('--duration', type=float, default=40.0, help='s per run (40)')
    parser.add_argument('--workers', type=int, default=2,
                        help='worker processes (2; 0: in this process)')
    parser.add_argument('--store', type=Path, default=OUT / 'runs',
                        help='the run store (docs/physics/runs)')
    parser.add_argument('--out', type=Path, default=OUT, help='the report (docs/physics)')
    parser.add_argument('--report-only', action='store_true',
                        help='write the report from the store without running')
    parser.add_argument('--no-report', action='store_true', help='run, write no report')
    parser.add_argument('--mismatch-periods', type=int, default=300,
                        help='periods of the mismatch table (300)')
    return parser.parse_args(argv)


def _interrupt(signum: int, frame: Any) -> None:
    """Stop as Ctrl-C does (SIGTERM, or SIGINT where a background shell ignored it)."""
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    """Run the grid (what the store lacks), then write the report."""
    args = parse_args(argv)
    runs = {n: max(1, int(round((args.runs if args.runs else count) * args.runs_scale)))
            for n, count in RUNS.items()}
    cells = grid(runs, args.only_n, args.cells)
    if not cells:
        raise SystemExit(f'no cell matches {args.cells!r}')
    finished = True
    if not args.report_only:
        # A job started in the background (`make physics &`, nohup) inherits SIGINT
        # ignored: SIGINT and SIGTERM both stop it as Ctrl-C does, keeping the runs done.
        before = {sig: signal.signal(sig, _interrupt)
                  for sig in (signal.SIGINT, signal.SIGTERM)}
        try:
            finished = run_grid(cells, args.store, args.duration, args.workers)
        finally:
            for sig, handler in before.items():
                signal.signal(sig, handler)
    if not args.no_report:
        report(cells, args.store, args.out, args.duration, args.mismatch_periods)
    return 0 if finished else 130


if __name__ == '__main__':
    sys.exit(main())
