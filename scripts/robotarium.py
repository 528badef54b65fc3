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

"""The paper's Robotarium experiment (Section 5.3, Fig. 6) on the Robotarium's simulator.

15 tests, N = 6, 40 s, Table 1 with rps's forward Euler (integrator euler), initial poses
uniform in the Robotarium arena (seeds 0..14, centres r from the edges, pairs d_bar
apart), clf_ca with the collision shield:

- ``graph``: through the lockstep node graph (swarm_bringup.lockstep.run_graph with plant
  robotarium_plant: metrics_node, controller_node, and rps in place of simulator_node),
  no barrier certificate; each run is also checked against the core driving rps directly
  (bit for bit);
- ``graph_shield``: the same with the controller's shield rectangle, bounds = the
  Robotarium arena [-1.6, 1.6] x [-1, 1] m with margin r (as the submission's), also
  checked against the core with those bounds on rps;
- ``graph_barrier``: the graph with rps's unicycle barrier certificate with boundary,
  safety radius 0.12 m (the robot diameter, as rps measures it: it refuses less);
- ``submission``: the Robotarium submission itself (``swarm_robotarium_submission``, the
  shield also keeping the centres r inside the arena), run as the testbed runs it, a
  plain script on rps without ROS.

Writes, per row, summary.csv, runs.csv and summary.json (the schema of docs/table2, plus
rps's error counts) and Fig. 6 (kappa, delta, delta~ over time: mean, min/max, the 7th
test) into docs/robotarium/<row>/, and the table beside the paper's numbers into
docs/robotarium/robotarium.md. Run through ``make robotarium``.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
import csv
import dataclasses
import io
import json
import math
import multiprocessing
import os
from pathlib import Path
import platform
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

PAPER = {'delta': 11.59, 'delta_tilde': 5.51, 'eta': 14.0}  # Section 5.3, 15 tests
ROWS = ('graph', 'graph_shield', 'graph_barrier', 'submission')
GRAPH_ROWS = ROWS[:3]
LABELS = {
    'graph': 'graph on rps, no barrier certificate',
    'graph_shield': 'graph on rps, shield + arena (bounds = arena, margin r)',
    'graph_barrier': 'graph on rps, barrier certificate (with boundary, 0.12 m)',
    'submission': 'submission (core + shield with the arena, rps, no ROS)',
}
SAFETY_RADIUS = 0.12
CHOSEN = 7  # Fig. 6 draws the 7th test in black
_DOMAIN: list[int] = []


def parse_args(argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--tests', type=int, default=15, help='tests per row (15)')
    parser.add_argument('--duration', type=float, default=40.0, help='seconds per test (40)')
    parser.add_argument('--bag-dir', default='bags', help='where the bags go (bags)')
    parser.add_argument('--name', default='robotarium', help='experiment folder (robotarium)')
    parser.add_argument('--out', default='docs/robotarium', help='results (docs/robotarium)')
    parser.add_argument('--workers', type=int, default=os.cpu_count() or 1,
                        help='parallel worker processes (CPU count)')
    return parser.parse_args(argv)


# -- one test through the graph, in a worker process ------------------------------------


def _init_worker() -> None:
    from swarm_ros.domains import hold_process_domain
    _DOMAIN.append(hold_process_domain(keep_caller=False).domain_id)


def _graph_test(job: dict) -> dict:
    """Run one lockstep test through the graph on robotarium_plant; check it on rps."""
    from swarm_bringup.lockstep import run_graph
    from swarm_core.geometry import transmit_poses
    from swarm_core.shield import Bounds
    from swarm_core.strategies import decide
    from swarm_robotarium.rps_plant import RpsPlant
    from swarm_bringup.graph import GraphConfig
    from swarm_core.profiles import GRITSBOT_COLLIDER, profile_params

    # The GRITSbot profile; the axles keep r + the collider's offset inside the arena.
    params = profile_params('gritsbot', integrator='euler')
    margin = params.r + GRITSBOT_COLLIDER.offset
    bounds = job['bounds']
    config = GraphConfig(num_robots=job['n'], strategy='clf_ca', seed=job['seed'],
                         duration=job['duration'], params=params, bag_dir=job['bag_dir'],
                         run_name=job['run_name'], plant='robotarium_plant',
                         barrier_certificate=job['barrier'], safety_radius=SAFETY_RADIUS,
                         bounds=bounds, bounds_margin=margin if bounds else 0.0)
    result = run_graph(config, domain_id=_DOMAIN[0] if _DOMAIN else None, log_level='warn')
    rps = result.plant_info['rps']
    out = {'bag': result.bag_path, 'steps': result.steps, 'wall': result.wall_time,
           'errors': rps['errors'], 'iterations': rps['iterations'],
           'barrier_failures': rps['barrier_failures'],
           'initial_poses': result.plant_info['initial_poses']}
    if job['barrier'] == 'none':
        # The core, seeing what a PoseStamped carries, driving rps directly.
        from swarm_analysis.run_data import read_run
        run = read_run(out['bag'])
        shield_bounds = Bounds(*bounds, margin) if bounds else None
        ref = RpsPlant(np.array(out['initial_poses']), params)
        poses, modes = [ref.poses], []
        for _ in range(out['steps']):
            modes.append(decide('clf_ca', transmit_poses(ref.poses), params,
                                bounds=shield_bounds).sigma)
            ref.apply(modes[-1])
            poses.append(ref.poses)
        poses = np.stack(poses)
        out['equals_core'] = bool(
            np.array_equal(run.poses[:, :, :2], poses[:, :, :2])
            and np.array_equal(run.poses[:, :, 2], transmit_poses(poses)[..., 2])
            and np.array_equal(run.switching.modes[:out['steps']], np.stack(modes))
            and ref.errors.as_dict() == out['errors'])
    return out


def _bag_errors(bag: str) -> dict | None:
    """Return rps's error counts of the last /swarm/simulator_info in a bag, or None."""
    from swarm_analysis.bag_reader import iter_raw_messages, make_typestore
    messages, _ = iter_raw_messages(bag)
    store = make_typestore()
    last = None
    for m in messages:
        if m.topic.endswith('swarm/simulator_info'):
            info = json.loads(store.deserialize_cdr(m.data, m.msgtype).data)
            last = info.get('rps', {}).get('errors', last)
    return last


# -- one test of the submission, as a plain script -------------------------------------


def _submission_test(job: dict) -> dict:
    from swarm_robotarium.submission import (MAIN_SCRIPT, submission_params, submission_poses,
                                             write_submission)

    params = submission_params()
    poses0 = submission_poses(job['n'], seed=job['seed'], params=params)
    with tempfile.TemporaryDirectory() as folder:
        write_submission(folder, poses0, duration=job['duration'], show_figure=False)
        start = time.perf_counter()
        run = subprocess.run([sys.executable, '-I', MAIN_SCRIPT, '--record', 'run.npz'],
                             cwd=folder, capture_output=True, text=True, check=True)
        wall = time.perf_counter() - start
        record = np.load(Path(folder) / 'run.npz')
        poses, modes = record['poses'], record['modes']
    return {'poses': poses, 'modes': modes, 'stdout': run.stdout, 'wall': wall,
            'errors': _printed_errors(run.stdout), 'clean': 'No errors in your simulation!'
            in run.stdout}


def _printed_errors(text: str) -> dict:
    import re
    found = {}
    for kind, words in (('boundary', 'robots were outside the boundaries'),
                        ('collision', 'where robots collided'),
                        ('actuator', 'where the actuator limits were exceeded')):
        match = re.search(r'Simulation had (\d+) iteration\(s\) ' + re.escape(words), text)
        found[kind] = int(match.group(1)) if match else 0
    return found


def _series(name: str, poses: np.ndarray, modes: np.ndarray, params):
    """Return a TimeSeries of a run known by its poses (K, N, 3) at 0, T, 2 T, ..."""
    from swarm_analysis.analysis import TimeSeries
    from swarm_core.metrics import compute_metrics
    m = compute_metrics(poses, params)
    k = poses.shape[0]
    stamps = np.arange(k, dtype=np.int64) * int(round(params.T * 1e9))
    return TimeSeries(
        name, stamps, stamps * 1e-9, np.asarray(m.kappa, float), np.asarray(m.delta, float),
        np.asarray(m.delta_tilde, float), np.asarray(m.eta, float), np.full(k, np.nan),
        np.full(k, np.nan), np.asarray(m.min_distance, float),
        np.asarray(m.collisions, np.int64), float(m.delta_star), stamps[:-1],
        stamps[:-1] * 1e-9, modes, 'recomputed')


def _submission_summary(name: str, path: str, seed: int, series, poses, params):
    from swarm_analysis.analysis import collision_events, time_to_kappa1
    from swarm_analysis.summary import RunSummary
    events, steps = collision_events(poses, params.r)
    return RunSummary(
        path=path, name=name, strategy='clf_ca', num_robots=poses.shape[1], seed=seed,
        steps=len(series), duration=float(series.t[-1]), kappa=float(series.kappa[-1]),
        delta=float(series.delta[-1]), delta_tilde=float(series.delta_tilde[-1]),
        eta=float(series.eta[-1]), delta_star=series.delta_star,
        time_to_kappa1=time_to_kappa1(series), collisions=events, collision_steps=steps,
        min_distance=float(np.min(series.min_distance)), metrics_checked=0,
        metrics_mismatches=0, complete=True, warnings=())


# -- writing ------------------------------------------------------------------------------


def _write_row(out: Path, summaries, series, errors: list[dict], label: str,
               extra: dict) -> dict:
    """Write one row's summary files (table2 schema plus rps's counts) and Fig. 6.

    A committed file whose values the new ones equal up to float rounding (another CPU
    rounds in the 16th digit) is kept as it is: `stable_files.write_stable`.
    """
    from swarm_analysis import figures
    from swarm_analysis.stable_files import write_stable
    from swarm_analysis.summary import (group_fields, run_fields, summarize,
                                        write_timeseries_csv)
    summary = summarize(summaries)
    out.mkdir(parents=True, exist_ok=True)
    document = summary.as_dict()
    kinds = ('boundary', 'collision', 'actuator')
    for run, counts in zip(document['runs'], errors):
        run['rps_errors'] = counts
    for group in document['groups']:
        group['rps_errors_total'] = {k: sum(e[k] for e in errors) for k in kinds}
        group['runs_with_rps_errors'] = sum(any(e.values()) for e in errors)
        group.update(extra)
    write_stable(out / 'summary.json', json.dumps(document, indent=2, allow_nan=False) + '\n')
    rows = [g.as_row() for g in summary.groups]
    fields = group_fields() + ['rps_boundary', 'rps_collision', 'rps_actuator',
                               'runs_with_rps_errors']
    with io.StringIO(newline='') as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        for row, group in zip(rows, document['groups']):
            row.update({f'rps_{k}': group['rps_errors_total'][k] for k in kinds},
                       runs_with_rps_errors=group['runs_with_rps_errors'])
            writer.writerow({k: _csv(row[k]) for k in fields})
        write_stable(out / 'summary.csv', f.getvalue())
    with io.StringIO(newline='') as f:
        fields = run_fields() + [f'rps_{k}' for k in kinds]
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        for run, counts in zip(summary.runs, errors):
            row = dataclasses.asdict(run)
            row['warnings'] = len(run.warnings)
            row.update({f'rps_{k}': counts[k] for k in kinds})
            writer.writerow({k: _csv(row[k]) for k in fields})
        write_stable(out / 'runs.csv', f.getvalue())
    chosen = min(CHOSEN, len(series)) - 1
    figures.plot_metrics_over_runs(
        series, out / 'fig6_metrics.png', chosen=chosen,
        title=f'Fig. 6: {label}, {len(series)} tests (black: test {chosen + 1})')
    name = f'timeseries_test_{chosen + 1}.csv'
    with tempfile.TemporaryDirectory() as folder:
        text = write_timeseries_csv(series[chosen], Path(folder) / name).read_bytes()
    write_stable(out / name, text.decode('utf-8'))
    return document['groups'][0]


def _csv(value):
    if isinstance(value, float):
        return '' if not math.isfinite(value) else repr(value)
    return value


def _fmt(value, digits=2) -> str:
    return '-' if value is None else f'{value:.{digits}f}'


def report(groups: dict, tests: int, duration: float, wall: float, command: str,
           checks: str) -> str:
    lines = [
        '| run | delta | delta~ | eta % | kappa = 1 | t(kappa = 1) [s] | collisions '
        '(runs) | rps boundary / collision / actuator (runs with any) |',
        '|---|---|---|---|---|---|---|---|',
        f'| paper, Robotarium testbed, 15 tests | {PAPER["delta"]} | {PAPER["delta_tilde"]} '
        f'| {PAPER["eta"]:.0f} | - | - | - | - |',
    ]
    for row in ROWS:
        g = groups.get(row)
        if g is None:
            continue
        e = g['rps_errors_total']
        lines.append(
            f'| {LABELS[row]} | {_fmt(g["delta"]["mean"])} [{_fmt(g["delta"]["min"])}, '
            f'{_fmt(g["delta"]["max"])}] | {_fmt(g["delta_tilde"]["mean"])} | '
            f'{_fmt(g["eta"]["mean"], 1)} | {g["runs_kappa1"]}/{g["runs"]} | '
            f'{_fmt(g["time_to_kappa1"]["mean"], 1)} | {g["collisions_total"]} '
            f'({g["runs_with_collision"]}) | {e["boundary"]} / {e["collision"]} / '
            f'{e["actuator"]} ({g["runs_with_rps_errors"]}) |')
    machine = f'{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}'
    lines += ['', f'Mean (with [min, max]) of the final values over {tests} tests of '
              f'{duration:g} s, N = 6, seeds 0..{tests - 1}, initial poses uniform in the '
              'Robotarium arena; '
              'collisions: pairs starting to overlap (centres closer than 2 r); rps counts '
              'robot-iterations outside the arena, pair-iterations at or below the robot '
              'diameter and iterations beyond a wheel limit. ' + checks
              + f' Command: `{command}`; wall time {wall:.0f} s on {machine}, load average '
              f'{", ".join(f"{x:.2f}" for x in os.getloadavg())} at the end.']
    return '\n'.join(lines)


def main(argv=None) -> int:
    args = parse_args(argv)
    from swarm_core.profiles import profile_params
    params = profile_params('gritsbot', integrator='euler')
    start = time.perf_counter()
    load_start = os.getloadavg()
    width = len(str(args.tests - 1))
    jobs = {}
    from swarm_robotarium.rps_plant import ARENA
    arena = tuple(ARENA[:4])
    for row, barrier, bounds in (('graph', 'none', None), ('graph_shield', 'none', arena),
                                 ('graph_barrier', 'unicycle_with_boundary', None)):
        folder = Path(args.bag_dir) / args.name / row
        if folder.exists():
            shutil.rmtree(folder)
        folder.mkdir(parents=True)
        jobs[row] = [{'n': 6, 'seed': k, 'duration': args.duration, 'bag_dir': str(folder),
                      'run_name': f'test_{k + 1:0{width}d}', 'barrier': barrier,
                      'bounds': bounds}
                     for k in range(args.tests)]
    ctx = multiprocessing.get_context('spawn')
    results: dict[str, list] = {}
    with ProcessPoolExecutor(max_workers=max(1, args.workers), mp_context=ctx,
                             initializer=_init_worker) as pool:
        futures = {row: [pool.submit(_graph_test, job) for job in row_jobs]
                   for row, row_jobs in jobs.items()}
        futures['submission'] = [
            pool.submit(_submission_test, {'n': 6, 'seed': k, 'duration': args.duration})
            for k in range(args.tests)]
        for row in ROWS:
            results[row] = []
            for k, future in enumerate(futures[row]):
                results[row].append(future.result())
                print(f'{row} test {k + 1}/{args.tests} done', file=sys.stderr, flush=True)
    runs_wall = time.perf_counter() - start
    from swarm_analysis.analysis import time_series
    from swarm_analysis.run_data import read_run
    from swarm_analysis.summary import summarize_run
    out = Path(args.out)
    groups = {}
    notes = []
    for row in GRAPH_ROWS:
        summaries, series, errors = [], [], []
        mismatched = 0
        for result in results[row]:
            run = read_run(result['bag'])
            ts = time_series(run)
            summaries.append(summarize_run(run, series=ts))
            series.append(ts)
            recorded = _bag_errors(result['bag'])
            mismatched += recorded != result['errors']
            errors.append(result['errors'])
        extra = {'rps_reports_in_bags_equal_plant': mismatched == 0,
                 'barrier_failures': sum(r['barrier_failures'] for r in results[row])}
        if row in ('graph', 'graph_shield'):
            extra['runs_equal_to_core_on_rps'] = sum(r['equals_core'] for r in results[row])
        if mismatched:
            notes.append(f'{mismatched} bags of {row} lack the final rps report.')
        groups[row] = _write_row(out / row, summaries, series, errors, LABELS[row], extra)
    equal = {row: groups[row]['runs_equal_to_core_on_rps'] for row in ('graph', 'graph_shield')}
    notes.insert(0, 'The graph equals the core (with the same bounds) driving rps directly, '
                 f'bit for bit, in {equal["graph"]}/{args.tests} tests without and '
                 f'{equal["graph_shield"]}/{args.tests} with the shield rectangle.')
    summaries, series, errors = [], [], []
    clean = 0
    for k, result in enumerate(results['submission']):
        name = f'test_{k + 1:0{width}d}'
        ts = _series(name, result['poses'], result['modes'], params)
        series.append(ts)
        summaries.append(_submission_summary(name, f'submission/{name}', k, ts,
                                             result['poses'], params))
        errors.append(result['errors'])
        clean += result['clean']
    notes.append(f'rps printed "No errors in your simulation!" for {clean}/{args.tests} '
                 'submissions.')
    groups['submission'] = _write_row(out / 'submission', summaries, series, errors,
                                      LABELS['submission'], {'runs_without_rps_errors': clean})
    wall = time.perf_counter() - start
    command = 'make robotarium' if argv is None and len(sys.argv) == 1 else \
        'python scripts/robotarium.py ' + ' '.join(sys.argv[1:])
    text = report(groups, args.tests, args.duration, wall, command, ' '.join(notes))
    (out / 'robotarium.md').write_text(text + '\n')
    print(f'\nThe Robotarium experiment ({args.tests} tests per row; runs {runs_wall:.0f} s, '
          f'total {wall:.0f} s; load average {load_start[0]:.2f} at the start, '
          f'{os.getloadavg()[0]:.2f} at the end):\n')
    print(text)
    print(f'\nwritten: {out}/robotarium.md and, per row, summary.csv, runs.csv, '
          'summary.json, fig6_metrics.png')
    return 0


if __name__ == '__main__':
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    sys.exit(main())
