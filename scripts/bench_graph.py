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

"""Benchmark of the lockstep node graph in one process: EventsExecutor vs SingleThreaded.

Runs the real graph (simulator_node, controller_node and metrics_node in one process,
each run in an rclpy Context of its own, see ``swarm_bringup.lockstep.run_graph``)
for a few simulated seconds of clf_ca at each swarm size, with and without a bag, on:

- the project's executor, ``swarm_ros.executors.make_executor``
  (rclpy's EventsExecutor);
- BASELINE: rclpy's SingleThreadedExecutor, measured in the same run on the same inputs
  (``swarm_bringup.lockstep.make_executor`` is replaced for those runs).

Reports medians over repeats of: the wall time of a run (start-up included), the start-up
alone (until the simulator's first step), steps per wall second after start-up, simulated
seconds per wall second over the whole run, the process CPU time per run, and, from the
bag (``run_data.read_run``), the controller's decision time (median of
SwitchingString.compute_time), next to a bare ``decide()`` of the core at the same N.
The order of the two executors alternates between repeats. Bags go to a temporary folder
that is deleted at the end. --transport picks the graph's transport (per_robot, the
default, or batched, or both; one per run of the benchmark).

In the same run, the transport's limit (``transport_limit.measure_all``: two and three
bare rclpy processes exchanging one PoseArray of N poses and one ModeFrame per step in
lockstep, no work done) at each size (--limit-sizes), and the ratio of each lockstep
figure (steps per second after start-up) to it. With --json the last line of stdout is
one JSON object of every figure. Discovery is kept on this machine
(ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST), on a ROS domain that no other process on the
machine uses, held for the whole benchmark (``swarm_ros.domains``), unless they are set.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import gc
import importlib.metadata
import math
import os
from pathlib import Path
import platform
import shutil
import statistics
import sys
import tempfile
import time
from typing import Any, Callable, Iterator

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

import numpy as np  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
import rclpy.utilities  # noqa: E402
from swarm_analysis.run_data import read_run  # noqa: E402
from swarm_bringup import lockstep  # noqa: E402
from swarm_bringup.graph import GraphConfig  # noqa: E402
from swarm_core.initial import random_poses  # noqa: E402
from swarm_core.params import SwarmParams  # noqa: E402
from swarm_core.strategies import decide  # noqa: E402
from swarm_ros.domains import hold_process_domain  # noqa: E402
from swarm_ros.executors import make_executor  # noqa: E402
from swarm_ros.topics import TRANSPORTS  # noqa: E402
import transport_limit  # noqa: E402

STRATEGY = 'clf_ca'
SEED = 1


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """Parse the command line."""
    parser = argparse.ArgumentParser(
        description='Benchmark the lockstep node graph in one process (clf_ca): the '
                    "project's EventsExecutor against rclpy's SingleThreadedExecutor as the "
                    'in-run baseline, with and without recording a bag. Prints medians over '
                    'repeats and ratios.')
    parser.add_argument('--repeats', type=int, default=3,
                        help='runs per configuration; the median is reported (3)')
    parser.add_argument('--duration', type=float, default=10.0,
                        help='simulated time per run, s (10)')
    parser.add_argument('--sizes', default='6,50',
                        help='comma-separated swarm sizes N (6,50)')
    parser.add_argument('--limit-sizes', default=None,
                        help="comma-separated sizes N of the transport's limit (--sizes)")
    parser.add_argument('--limit-seconds', type=float, default=2.0,
                        help='wall seconds of each timed window of the limit (2)')
    parser.add_argument('--skip-limit', action='store_true',
                        help="do not measure the transport's limit")
    parser.add_argument('--transport', default='per_robot', choices=TRANSPORTS,
                        help="the graph's transport: the poses and bits per robot, or in one "
                             'frame each (per_robot)')
    parser.add_argument('--json', action='store_true',
                        help='print every figure as one JSON object on the last line')
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error(f'--repeats must be >= 1, got {args.repeats}')
    if not (math.isfinite(args.duration) and args.duration > 0.0):
        parser.error(f'--duration must be a positive number of seconds, got {args.duration}')
    try:
        args.sizes = [int(s) for s in args.sizes.split(',') if s.strip()]
    except ValueError:
        parser.error(f'--sizes must be integers separated by commas, got {args.sizes!r}')
    if not args.sizes or min(args.sizes) < 2:
        parser.error(f'--sizes needs swarm sizes N >= 2, got {args.sizes}')
    try:
        args.limit_sizes = (list(args.sizes) if args.limit_sizes is None else
                            [int(s) for s in args.limit_sizes.split(',') if s.strip()])
    except ValueError:
        parser.error(f'--limit-sizes must be integers separated by commas, '
                     f'got {args.limit_sizes!r}')
    if not (math.isfinite(args.limit_seconds) and args.limit_seconds > 0.0):
        parser.error(f'--limit-seconds must be positive, got {args.limit_seconds}')
    return args


def machine_lines() -> list[str]:
    """Describe the machine and the software that produced the numbers."""
    uname = platform.uname()
    model = ''
    try:
        for line in Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                model = line.split(':', 1)[1].strip()
                break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    try:
        rclpy_version = importlib.metadata.version('ros-jazzy-rclpy')
    except importlib.metadata.PackageNotFoundError:
        rclpy_version = 'unknown (not the ros-jazzy-rclpy wheel)'
    return [
        f'date        {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M:%S} UTC',
        f'machine     {uname.system} {uname.release} {uname.machine}, node {uname.node}',
        f'processor   platform.processor()={platform.processor()!r}, cpuinfo {model!r}',
        f'cpus        os.cpu_count()={os.cpu_count()}, usable by this process={usable}',
        f'software    Python {platform.python_version()}, NumPy {np.__version__}, rclpy '
        f'{rclpy_version}, {rclpy.utilities.get_rmw_implementation_identifier()}',
        f'ROS env     ROS_DOMAIN_ID={os.environ["ROS_DOMAIN_ID"]}, '
        f'ROS_AUTOMATIC_DISCOVERY_RANGE={os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"]}',
        f'load avg    {load_average()} (1, 5, 15 min) at start',
    ]


def load_average() -> str:
    """Return the load averages as text."""
    if not hasattr(os, 'getloadavg'):
        return 'n/a'
    return ', '.join(f'{x:.2f}' for x in os.getloadavg())


def baseline_single_threaded(context=None) -> SingleThreadedExecutor:
    """BASELINE: rclpy's SingleThreadedExecutor in place of the project's executor."""
    return SingleThreadedExecutor(context=context)


EXECUTORS: dict[str, Callable] = {
    'Events': make_executor,
    'SingleThreaded (baseline)': baseline_single_threaded,
}


@contextlib.contextmanager
def executor_of_run_graph(factory: Callable) -> Iterator[None]:
    """Let run_graph build its executor with `factory` inside the block."""
    saved = lockstep.make_executor
    lockstep.make_executor = factory
    try:
        yield
    finally:
        lockstep.make_executor = saved


def one_run(n: int, duration: float, record: bool, bag_dir: str, name: str,
            transport: str = 'per_robot') -> dict:
    """Run the graph once; return its timings (and the decision time from its bag)."""
    marks: list[tuple[int, float]] = []

    def progress(step: int, _total: int) -> None:
        if step >= 1:
            marks.append((step, time.perf_counter()))

    gc.collect()
    cpu0 = time.process_time()
    tic = time.perf_counter()
    config = GraphConfig(num_robots=n, duration=duration, strategy=STRATEGY, seed=SEED,
                         record=record, bag_dir=bag_dir, run_name=name, transport=transport)
    result = lockstep.run_graph(config, progress=progress,
                                domain_id=int(os.environ['ROS_DOMAIN_ID']), log_level='warn')
    wall = time.perf_counter() - tic
    cpu = time.process_time() - cpu0
    params = SwarmParams()
    expected = int(round(duration / params.T))
    if result.steps != expected:
        raise RuntimeError(f'run {name}: {result.steps} steps, expected {expected}')
    (k0, t0), (k1, t1) = marks[0], marks[-1]
    out = {'wall': wall, 'startup': t0 - tic, 'steps_per_s': (k1 - k0) / (t1 - t0),
           'sim_per_wall': result.steps * params.T / wall, 'cpu': cpu,
           'decisions': result.decisions, 'steps': result.steps, 'compute': math.nan}
    if record:
        run = read_run(result.bag_path)
        out['compute'] = float(np.median(run.switching.compute_time))
        out['recorded'] = len(run.switching)
        shutil.rmtree(result.bag_path, ignore_errors=True)
    return out


def core_decision_time(n: int, repeats: int) -> float:
    """Median time of a bare decide(clf_ca) of the core at N (s), random poses."""
    params = SwarmParams()
    poses = random_poses(n, seed=SEED, params=params)
    decide(STRATEGY, poses, params)
    number = 200
    times = []
    for _ in range(max(repeats, 3)):
        tic = time.perf_counter()
        for _ in range(number):
            decide(STRATEGY, poses, params)
        times.append((time.perf_counter() - tic) / number)
    return statistics.median(times)


def _ms_or_none(seconds: float) -> float | None:
    """Return seconds as milliseconds, None for NaN (JSON has no NaN)."""
    return None if not math.isfinite(seconds) else 1e3 * seconds


def fmt_ms(seconds: float) -> str:
    """Format seconds as milliseconds ('-' for NaN)."""
    return '-' if not math.isfinite(seconds) else f'{seconds * 1e3:.3f}'


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the table; return the exit code."""
    args = parse_args(argv)
    hold_process_domain()
    load_start = load_average()
    start = time.perf_counter()
    steps = int(round(args.duration / SwarmParams().T))
    print('bench_graph: lockstep node graph in one process (simulator, controller, metrics)')
    for line in machine_lines():
        print(line)
    print(f'settings    strategy {STRATEGY}, seed {SEED}, {args.duration:g} s simulated = '
          f'{steps} steps per run, sizes {args.sizes}, repeats={args.repeats}, '
          f'transport {args.transport}')
    names = list(EXECUTORS)
    results: dict[tuple[int, str, bool], list[dict]] = {}
    with tempfile.TemporaryDirectory(prefix='bench_graph_') as bag_dir:
        for n in args.sizes:
            for rep in range(args.repeats):
                order = names if rep % 2 == 0 else names[::-1]
                for exe in order:
                    with executor_of_run_graph(EXECUTORS[exe]):
                        for record in (False, True):
                            tag = f'n{n}_{"rec" if record else "norec"}_{rep}_{exe[:6]}'
                            results.setdefault((n, exe, record), []).append(
                                one_run(n, args.duration, record, bag_dir, tag,
                                        args.transport))
                print(f'  N = {n}: repeat {rep + 1}/{args.repeats} done '
                      f'({time.perf_counter() - start:.0f} s)', file=sys.stderr, flush=True)
    core = {n: core_decision_time(n, args.repeats) for n in args.sizes}
    limits: list[dict[str, Any]] = []
    if not args.skip_limit:
        print(f"  transport's limit at N = {args.limit_sizes} "
              f'({time.perf_counter() - start:.0f} s)', file=sys.stderr, flush=True)
        limits = transport_limit.measure_all(args.limit_sizes, seconds=args.limit_seconds,
                                             repeats=args.repeats)

    def med(key: tuple[int, str, bool], field: str) -> float:
        return statistics.median(r[field] for r in results[key])

    print('\nMedians over repeats (wall and start-up in s; steps/s after start-up; '
          'decision in ms)')
    head = (f'{"N":>4} | {"executor":<25} | {"bag":>3} | {"wall":>6} | {"start-up":>8} | '
            f'{"steps/s":>7} | {"sim s/wall s":>12} | {"CPU s":>6} | {"decision":>8}')
    print(head)
    print('-' * len(head))
    for n in args.sizes:
        for record in (False, True):
            for exe in names:
                key = (n, exe, record)
                print(f'{n:>4} | {exe:<25} | {"yes" if record else "no":>3} | '
                      f'{med(key, "wall"):6.3f} | {med(key, "startup"):8.3f} | '
                      f'{med(key, "steps_per_s"):7.0f} | {med(key, "sim_per_wall"):12.2f} | '
                      f'{med(key, "cpu"):6.3f} | {fmt_ms(med(key, "compute")):>8}')
    print('\nEvents vs SingleThreaded baseline (ratios of the medians above; > 1: Events '
          'better)')
    head = (f'{"N":>4} | {"bag":>3} | {"wall: ST/Ev":>11} | {"steps/s: Ev/ST":>14} | '
            f'{"CPU: ST/Ev":>10}')
    print(head)
    print('-' * len(head))
    events, single = names
    for n in args.sizes:
        for record in (False, True):
            ev, st = (n, events, record), (n, single, record)
            print(f'{n:>4} | {"yes" if record else "no":>3} | '
                  f'{med(st, "wall") / med(ev, "wall"):10.2f}x | '
                  f'{med(ev, "steps_per_s") / med(st, "steps_per_s"):13.2f}x | '
                  f'{med(st, "cpu") / med(ev, "cpu"):9.2f}x')
    print('\nController decision time (bag, SwitchingString.compute_time, median over the '
          'decisions of a run, then over runs)\nagainst a bare core decide(clf_ca) at the '
          'same N (random poses, median of 200-call means)')
    head = f'{"N":>4} | {"executor":<25} | {"node, ms":>8} | {"core, ms":>8} | {"node/core":>9}'
    print(head)
    print('-' * len(head))
    for n in args.sizes:
        for exe in names:
            node = med((n, exe, True), 'compute')
            print(f'{n:>4} | {exe:<25} | {fmt_ms(node):>8} | {fmt_ms(core[n]):>8} | '
                  f'{node / core[n]:8.2f}x')
    rows = []
    for n in args.sizes:
        for record in (False, True):
            for exe in names:
                key = (n, exe, record)
                sps = med(key, 'steps_per_s')
                rows.append({
                    'n': n, 'executor': exe, 'bag': record, 'wall_s': med(key, 'wall'),
                    'startup_s': med(key, 'startup'), 'steps_per_s': sps,
                    'x_real_time': med(key, 'sim_per_wall'), 'cpu_s': med(key, 'cpu'),
                    'decision_ms': _ms_or_none(med(key, 'compute')),
                    'core_decision_ms': 1e3 * core[n],
                    'ratio_to_limit': transport_limit.ratios(sps, limits, n)})
    if limits:
        print("\nThe transport's limit, same run (transport_limit: bare rclpy processes, "
              'PoseArray of N poses and a ModeFrame reply per step, lockstep, no work; '
              f'median of {args.repeats} windows of {args.limit_seconds:g} s)')
        for line in transport_limit.summary_lines(limits):
            print(line)
        print('\nLockstep steps/s after start-up over the limit at the same N '
              '(2 processes: plant, controller; 3: and a recorder)')
        head = (f'{"N":>4} | {"executor":<25} | {"bag":>3} | {"steps/s":>7} | '
                f'{"/ limit 2 proc":>14} | {"/ limit 3 proc":>14}')
        print(head)
        print('-' * len(head))
        for row in rows:
            ratio = row['ratio_to_limit']
            print(f'{row["n"]:>4} | {row["executor"]:<25} | '
                  f'{"yes" if row["bag"] else "no":>3} | {row["steps_per_s"]:7.0f} | '
                  f'{transport_limit.fmt_ratio(ratio["2"]):>14} | '
                  f'{transport_limit.fmt_ratio(ratio["3"]):>14}')
    checks = [r for rs in results.values() for r in rs]
    decisions = sorted({r['decisions'] for r in checks})
    recorded = sorted({r['recorded'] for r in checks if 'recorded' in r})
    print(f'\nevery run: {steps} steps; decisions per run {decisions}; switching strings in '
          f'each bag {recorded}')
    print(f'total wall time {time.perf_counter() - start:.1f} s; load avg at end '
          f'{load_average()}')
    if args.json:
        print(transport_limit.json_line({
            'script': 'bench_graph', 'strategy': STRATEGY, 'seed': SEED,
            'duration_s': args.duration, 'steps_per_run': steps, 'repeats': args.repeats,
            'transport': args.transport, 'load_start': load_start,
            'load_end': load_average(), 'cpus': os.cpu_count(),
            'lockstep': rows, 'limit': limits,
            'not_measured': 'latency p50/p99 and missed deadlines: realtime only '
                            '(scripts/bench_transport.py)'}))
    return 0


if __name__ == '__main__':
    sys.exit(main())
