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

"""Benchmark of the physics plant (mujoco_plant) against the kinematic simulator.

Issue 21's target: the physics plant runs at 10 times real time or more at N = 6 in
lockstep, and in real time at N = 50, measured as a ratio to the kinematic simulator
(simulator_node) in the same run. Both plants run through the real node graph in one
process (plant, controller_node, metrics_node; clf_ca, no bag), each found by name in the
entry-point group ``swarm_clf.plants``:

- lockstep (``swarm_bringup.lockstep.run_graph``), at each size of --sizes, for
  --duration simulated seconds, --repeats times (the order of the two plants alternates):
  the wall time of a run (start-up included), the multiple of real time (simulated /
  wall seconds), the process CPU time, and the plant's own step (its ``advance``, timed
  inside the graph). Then the physics alone: ``swarm_mujoco.model.MujocoSwarm.apply``
  (and the kinematic ``swarm_core.dynamics.step``) replayed on the very modes the graph's
  plant held, from the same initial poses, over the same number of periods, outside any
  graph; its share of the graph's wall time is the graph's cost made visible. The replay
  must end at the plant's poses bit for bit (the physics is deterministic);
- realtime (a wall-clock timer every T in the plant, as ``swarm_ros.plant`` runs it), at
  --realtime-size for --realtime-duration seconds, each plant: the plant's own step
  accounting (``NodeHealth`` on /diagnostics: a step is late when it comes more than a
  deadline, one period, after its period, ``late_total``; and its ``fallbacks``, steps
  over which a robot had no fresh bit and held mode 0), the periods the timer skipped
  (gaps between published steps, in periods, minus one), the slip of the last step behind
  the schedule t_0 + k T, and the plant's step time per period (median, p99, max) against
  T.

Medians over the repeats. With --json the last line of stdout is one JSON object of every
figure. The load average is printed at the start and the end: the machine may be shared.
Run it on a ROS domain of its own, with discovery kept on this machine::

    python -m swarm_ros.domains --if-unset -- python scripts/bench_physics.py
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import gc
import math
import os
import statistics
import sys
import time
from typing import Any, Callable, Iterator

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

from bench_graph import load_average, machine_lines  # noqa: E402
import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.task import Future  # noqa: E402
from swarm_bringup import lockstep  # noqa: E402
from swarm_bringup.graph import GraphConfig, node_parameters, run_timeout  # noqa: E402
from swarm_clf_controller.controller_node import ControllerNode  # noqa: E402
from swarm_core.dynamics import step  # noqa: E402
from swarm_core.params import SwarmParams  # noqa: E402
from swarm_mujoco.model import MujocoSwarm  # noqa: E402
from swarm_recorder.metrics_node import MetricsNode  # noqa: E402
from swarm_ros.domains import hold_process_domain  # noqa: E402
from swarm_ros.executors import make_executor  # noqa: E402
from swarm_ros.plant import PlantNode  # noqa: E402
import transport_limit  # noqa: E402

STRATEGY = 'clf_ca'
SEED = 1
KINEMATIC = 'simulator_node'
PHYSICS = 'mujoco_plant'
PLANTS = (KINEMATIC, PHYSICS)

#: Issue 21's targets: multiple of real time in lockstep at N = 6, and real time at N = 50.
TARGET_LOCKSTEP_X = 10.0
TARGET_LOCKSTEP_N = 6
TARGET_REALTIME_N = 50


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """Parse the command line."""
    parser = argparse.ArgumentParser(
        description='Benchmark mujoco_plant against simulator_node through the node graph '
                    'in one process: lockstep multiple of real time, physics alone, and '
                    'realtime deadlines. Prints medians over repeats and ratios.')
    parser.add_argument('--repeats', type=int, default=3,
                        help='runs per configuration; the median is reported (3)')
    parser.add_argument('--duration', type=float, default=40.0,
                        help='simulated time of each lockstep run, s (40)')
    parser.add_argument('--sizes', default='6',
                        help='comma-separated lockstep swarm sizes N (6; e.g. 6,20)')
    parser.add_argument('--realtime-size', type=int, default=TARGET_REALTIME_N,
                        help=f'swarm size N of the realtime runs ({TARGET_REALTIME_N})')
    parser.add_argument('--realtime-duration', type=float, default=20.0,
                        help='simulated (= wall) time of each realtime run, s (20)')
    parser.add_argument('--realtime-repeats', type=int, default=None,
                        help='realtime runs per plant (--repeats)')
    parser.add_argument('--skip-realtime', action='store_true',
                        help='do not run the realtime part')
    parser.add_argument('--skip-lockstep', action='store_true',
                        help='do not run the lockstep part (nor the physics alone)')
    parser.add_argument('--quick', action='store_true',
                        help='a tiny run to check the script: N = 4, 1 s lockstep and '
                             'realtime, 1 repeat (overrides the other sizes and times)')
    parser.add_argument('--json', action='store_true',
                        help='print every figure as one JSON object on the last line')
    args = parser.parse_args(argv)
    if args.quick:
        args.repeats, args.duration, args.sizes = 1, 1.0, '4'
        args.realtime_size, args.realtime_duration, args.realtime_repeats = 4, 1.0, 1
    if args.realtime_repeats is None:
        args.realtime_repeats = args.repeats
    if args.repeats < 1 or args.realtime_repeats < 1:
        parser.error('--repeats and --realtime-repeats must be >= 1')
    for name in ('duration', 'realtime_duration'):
        value = getattr(args, name)
        if not (math.isfinite(value) and value > 0.0):
            parser.error(f'--{name.replace("_", "-")} must be a positive number of seconds, '
                         f'got {value}')
    try:
        args.sizes = [int(s) for s in args.sizes.split(',') if s.strip()]
    except ValueError:
        parser.error(f'--sizes must be integers separated by commas, got {args.sizes!r}')
    if not args.sizes or min(args.sizes) < 2 or args.realtime_size < 2:
        parser.error('swarm sizes must be N >= 2')
    if args.skip_lockstep:
        args.sizes = []
    return args


@dataclasses.dataclass
class PlantLog:
    """What a timed plant saw: its step times, the modes it held, its last poses."""

    advance: list[float] = dataclasses.field(default_factory=list)
    modes: list[np.ndarray] = dataclasses.field(default_factory=list)
    published: list[float] = dataclasses.field(default_factory=list)
    last_poses: np.ndarray | None = None
    true_poses: np.ndarray | None = None


def timed_plant(cls: type, log: PlantLog) -> type:
    """Return a subclass of the plant node `cls` that writes its step times to `log`."""
    class TimedPlant(cls):  # type: ignore[misc, valid-type]
        """`cls` whose advance is timed (perf_counter) and whose modes are kept."""

        def advance(self, modes: np.ndarray) -> np.ndarray:
            tic = time.perf_counter()
            poses = super().advance(modes)
            log.advance.append(time.perf_counter() - tic)
            log.modes.append(np.array(modes, dtype=bool))
            log.last_poses = poses
            log.true_poses = getattr(self, 'true_poses', poses)
            return poses

    TimedPlant.__name__ = f'Timed{cls.__name__}'
    return TimedPlant


@contextlib.contextmanager
def plants_timed_into(log: PlantLog) -> Iterator[None]:
    """Inside the block, run_graph builds its plant as `timed_plant` of the real one."""
    saved = lockstep.plant_class

    def factory(name: str) -> Callable[..., PlantNode]:
        return timed_plant(saved(name), log)

    lockstep.plant_class = factory
    try:
        yield
    finally:
        lockstep.plant_class = saved


def _config(plant: str, n: int, duration: float, timing: str) -> GraphConfig:
    return GraphConfig(num_robots=n, duration=duration, strategy=STRATEGY, seed=SEED,
                       record=False, plant=plant, timing_mode=timing, start_delay=0.0,
                       run_name=f'bench_physics_{plant}_{n}_{timing}')


def lockstep_run(plant: str, n: int, duration: float) -> dict[str, Any]:
    """Run the lockstep graph once on `plant`; return its timings and its plant's log."""
    log = PlantLog()
    marks: list[tuple[int, float]] = []

    def progress(k: int, _total: int | None) -> None:
        if k >= 1:
            marks.append((k, time.perf_counter()))

    gc.collect()
    cpu0 = time.process_time()
    tic = time.perf_counter()
    with plants_timed_into(log):
        result = lockstep.run_graph(_config(plant, n, duration, 'lockstep'),
                                    progress=progress,
                                    domain_id=int(os.environ['ROS_DOMAIN_ID']),
                                    log_level='warn')
    wall = time.perf_counter() - tic
    cpu = time.process_time() - cpu0
    params = SwarmParams()
    expected = int(round(duration / params.T))
    if result.steps != expected or len(log.advance) != expected:
        raise RuntimeError(f'{plant} N={n}: {result.steps} steps ({len(log.advance)} '
                           f'timed), expected {expected}')
    contacts = result.plant_info.get('mujoco', {}).get('contacts', {}).get('count')
    final = result.final_metrics
    (k0, t0), (k1, t1) = marks[0], marks[-1]
    return {'wall': wall, 'cpu': cpu, 'x_real_time': result.steps * params.T / wall,
            'startup': t0 - tic,
            'x_real_time_after_startup': (k1 - k0) * params.T / (t1 - t0) if k1 > k0
            else math.nan,
            'plant_step_s': float(np.sum(log.advance)), 'steps': result.steps,
            'decisions': result.decisions, 'contacts': contacts,
            'kappa': None if final is None else float(final.kappa),
            'initial_poses': np.asarray(result.plant_info['initial_poses']), 'log': log}


def replay(plant: str, run: dict[str, Any], repeats: int) -> dict[str, Any]:
    """Replay the modes of a graph run through the bare model of `plant`, outside ROS.

    Returns the median wall time of the periods (construction not included), the
    construction time of the physics, and whether the replay ends at the plant's poses.
    """
    params = SwarmParams()
    modes = run['log'].modes
    start = run['initial_poses']
    loops, builds = [], []
    poses = start
    for _ in range(repeats):
        gc.collect()
        if plant == PHYSICS:
            tic = time.perf_counter()
            swarm = MujocoSwarm(start, params)
            builds.append(time.perf_counter() - tic)
            tic = time.perf_counter()
            for bits in modes:
                poses = swarm.apply(bits)
            loops.append(time.perf_counter() - tic)
        else:
            poses = start
            tic = time.perf_counter()
            for bits in modes:
                poses = step(poses, bits, params)
            loops.append(time.perf_counter() - tic)
    wall = statistics.median(loops)
    return {'periods': len(modes), 'wall': wall,
            'x_real_time': len(modes) * params.T / wall if wall > 0 else math.inf,
            'build_s': statistics.median(builds) if builds else 0.0,
            'matches_plant': bool(np.array_equal(poses, run['log'].true_poses))}


def realtime_run(plant: str, n: int, duration: float) -> dict[str, Any]:
    """Run the graph in realtime once on `plant` (one process); return its deadlines."""
    config = _config(plant, n, duration, 'realtime')
    values = node_parameters(config)
    log = PlantLog()
    make_plant = timed_plant(lockstep.plant_class(plant), log)
    overrides = {node: [Parameter(k, value=v) for k, v in params.items()]
                 for node, params in values.items()}
    context = Context()
    rclpy.init(context=context, domain_id=int(os.environ['ROS_DOMAIN_ID']),
               args=['--ros-args', '--log-level', 'error'])
    nodes = []
    gc.collect()
    try:
        metrics = MetricsNode(context=context, parameter_overrides=overrides['metrics_node'])
        nodes.append(metrics)
        controller = ControllerNode(context=context,
                                    parameter_overrides=overrides['controller_node'])
        nodes.append(controller)
        stepped = [Future()]

        def wake() -> None:
            log.published.append(time.perf_counter())
            if not stepped[0].done():
                stepped[0].set_result(True)

        # Set on the class, so that step 0 (published in the plant's __init__) counts.
        make_plant.step_published = staticmethod(wake)
        sim = make_plant(context=context, parameter_overrides=overrides[plant])
        nodes.append(sim)
        executor = make_executor(context)
        for node in nodes:
            executor.add_node(node)
        timeout = run_timeout(duration, n, 'realtime')
        start = time.perf_counter()
        while not sim.done:
            executor.spin_until_future_complete(stepped[0], timeout_sec=lockstep.IDLE_SLICE_S)
            if stepped[0].done():
                stepped[0] = Future()
            if time.perf_counter() - start > timeout:
                raise RuntimeError(f'realtime {plant} N={n}: not done within {timeout:.0f} s '
                                   f'({sim.waiting_for()})')
        late_total = sim.health.stats.late_total
        deadline = sim.health.stats.deadline_s
        fallbacks = sim.fallbacks
        steps = sim.k
        decisions = controller.decisions
    finally:
        for node in nodes:
            close = getattr(node, 'close', None)
            if close is not None:
                close()
            node.destroy_node()
        rclpy.try_shutdown(context=context)
    period = SwarmParams().T
    stamps = np.asarray(log.published)
    gaps = np.diff(stamps)
    skipped = int(np.sum(np.maximum(0, np.rint(gaps / period) - 1))) if gaps.size else 0
    span = stamps[-1] - stamps[0] if stamps.size > 1 else math.nan
    adv = np.asarray(log.advance)
    return {'steps': steps, 'decisions': decisions, 'late_periods': int(late_total),
            'late_deadline_ms': 1e3 * deadline, 'fallback_steps': int(fallbacks),
            'skipped_periods': skipped,
            'slip_s': float(span - (stamps.size - 1) * period),
            'sim_per_wall': float((stamps.size - 1) * period / span),
            'gap_p50_ms': 1e3 * float(np.median(gaps)),
            'gap_p99_ms': 1e3 * float(np.percentile(gaps, 99)),
            'gap_max_ms': 1e3 * float(np.max(gaps)),
            'step_p50_ms': 1e3 * float(np.median(adv)),
            'step_p99_ms': 1e3 * float(np.percentile(adv, 99)),
            'step_max_ms': 1e3 * float(np.max(adv)),
            'steps_over_T': int(np.count_nonzero(adv > period))}


def _median(rows: list[dict[str, Any]], key: str) -> float:
    values = [r[key] for r in rows if r[key] is not None]
    return statistics.median(values) if values else math.nan


LOCKSTEP_KEYS = ('wall', 'cpu', 'x_real_time', 'startup', 'x_real_time_after_startup',
                 'plant_step_s')
REALTIME_KEYS = ('late_periods', 'fallback_steps', 'skipped_periods', 'slip_s',
                 'sim_per_wall', 'gap_p50_ms', 'gap_p99_ms', 'gap_max_ms', 'step_p50_ms',
                 'step_p99_ms', 'step_max_ms', 'steps_over_T', 'decisions')


def lockstep_tables(sizes: list[int], steps: int, lock: dict[tuple[int, str], list[dict]],
                    alone: dict[tuple[int, str], dict]) -> tuple[list[dict], list[dict]]:
    """Print the lockstep medians and the ratios; return them as rows for the JSON."""
    rows: list[dict[str, Any]] = []
    ratios: list[dict[str, Any]] = []
    if not sizes:
        return rows, ratios
    print('\nLockstep graph, medians over repeats (wall, start-up and CPU in s; x real '
          'time: over the run, and after start-up; plant step: its advance summed over the '
          'run, in the graph; alone: the bare model on the same modes, and its share of the '
          "graph's wall time)")
    head = (f'{"N":>4} | {"plant":<14} | {"wall":>6} | {"start-up":>8} | '
            f'{"x real time":>11} | {"after s-u":>9} | {"CPU":>6} | {"plant step":>10} | '
            f'{"alone, s":>8} | {"alone x rt":>10} | {"share":>5} | {"replay =":>8}')
    print(head)
    print('-' * len(head))
    for n in sizes:
        for plant in PLANTS:
            runs, bare = lock[(n, plant)], alone[(n, plant)]
            row = {'n': n, 'plant': plant, 'steps': steps,
                   **{k: _median(runs, k) for k in LOCKSTEP_KEYS},
                   'contacts': [r['contacts'] for r in runs],
                   'final_kappa': [r['kappa'] for r in runs],
                   'alone_s': bare['wall'], 'alone_x_real_time': bare['x_real_time'],
                   'alone_build_s': bare['build_s'],
                   'alone_share_of_wall': bare['wall'] / _median(runs, 'wall'),
                   'replay_matches_plant': bare['matches_plant']}
            rows.append(row)
            print(f'{n:>4} | {plant:<14} | {row["wall"]:6.2f} | {row["startup"]:8.3f} | '
                  f'{row["x_real_time"]:10.2f}x | {row["x_real_time_after_startup"]:8.2f}x | '
                  f'{row["cpu"]:6.2f} | {row["plant_step_s"]:10.3f} | {bare["wall"]:8.3f} | '
                  f'{bare["x_real_time"]:9.1f}x | {row["alone_share_of_wall"]:5.2f} | '
                  f'{"yes" if bare["matches_plant"] else "NO":>8}')
    print('\nmujoco_plant / simulator_node (ratios of the medians above)')
    for n in sizes:
        kin, phy = (next(r for r in rows if r['n'] == n and r['plant'] == p) for p in PLANTS)
        ratio = {'n': n, 'wall': phy['wall'] / kin['wall'],
                 'x_real_time': phy['x_real_time'] / kin['x_real_time'],
                 'x_real_time_after_startup': (phy['x_real_time_after_startup']
                                               / kin['x_real_time_after_startup']),
                 'cpu': phy['cpu'] / kin['cpu']}
        ratios.append(ratio)
        print(f'  N = {n}: wall {ratio["wall"]:.2f}x, multiple of real time '
              f'{ratio["x_real_time"]:.2f}x (after start-up '
              f'{ratio["x_real_time_after_startup"]:.2f}x), CPU {ratio["cpu"]:.2f}x; '
              f'mujoco_plant at {phy["x_real_time"]:.2f}x real time (physics alone '
              f'{phy["alone_x_real_time"]:.1f}x, {100 * phy["alone_share_of_wall"]:.0f} % '
              'of the wall time)')
    return rows, ratios


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the tables; return the exit code."""
    args = parse_args(argv)
    hold_process_domain()
    load_start = load_average()
    begin = time.perf_counter()
    params = SwarmParams()
    steps = int(round(args.duration / params.T))
    print('bench_physics: mujoco_plant against simulator_node, node graph in one process')
    for line in machine_lines():
        print(line)
    print(f'settings    strategy {STRATEGY}, seed {SEED}, no bag; lockstep {args.duration:g} '
          f's = {steps} steps at N = {args.sizes}, repeats={args.repeats}; realtime '
          + ('skipped' if args.skip_realtime else
             f'{args.realtime_duration:g} s at N = {args.realtime_size}, '
             f'repeats={args.realtime_repeats}'))
    lock: dict[tuple[int, str], list[dict[str, Any]]] = {}
    alone: dict[tuple[int, str], dict[str, Any]] = {}
    for n in args.sizes:
        for rep in range(args.repeats):
            for plant in (PLANTS if rep % 2 == 0 else PLANTS[::-1]):
                lock.setdefault((n, plant), []).append(lockstep_run(plant, n, args.duration))
            print(f'  lockstep N = {n}: repeat {rep + 1}/{args.repeats} done '
                  f'({time.perf_counter() - begin:.0f} s)', file=sys.stderr, flush=True)
        for plant in PLANTS:
            alone[(n, plant)] = replay(plant, lock[(n, plant)][0], args.repeats)
    rt: dict[str, list[dict[str, Any]]] = {}
    if not args.skip_realtime:
        for rep in range(args.realtime_repeats):
            for plant in (PLANTS if rep % 2 == 0 else PLANTS[::-1]):
                rt.setdefault(plant, []).append(
                    realtime_run(plant, args.realtime_size, args.realtime_duration))
            print(f'  realtime N = {args.realtime_size}: repeat {rep + 1}/'
                  f'{args.realtime_repeats} done ({time.perf_counter() - begin:.0f} s)',
                  file=sys.stderr, flush=True)

    rows, ratios = lockstep_tables(args.sizes, steps, lock, alone)
    rt_rows = []
    if rt:
        print(f'\nRealtime graph, N = {args.realtime_size}, {args.realtime_duration:g} s, '
              f'T = {params.T * 1e3:g} ms; medians over {args.realtime_repeats} runs. late: '
              "the plant's own accounting (a step more than one deadline after its period); "
              'skipped: periods the timer skipped; slip: last step behind t0 + k T')
        head = (f'{"plant":<14} | {"late":>4} | {"fallback":>8} | {"skipped":>7} | '
                f'{"slip, s":>7} | {"sim/wall":>8} | {"gap p50/p99/max, ms":>19} | '
                f'{"step p50/p99/max, ms":>20} | {"step > T":>8}')
        print(head)
        print('-' * len(head))
        for plant in PLANTS:
            runs = rt[plant]
            row = {'plant': plant, 'n': args.realtime_size, 'duration_s': args.realtime_duration,
                   **{k: _median(runs, k) for k in REALTIME_KEYS},
                   'late_periods_each': [r['late_periods'] for r in runs],
                   'skipped_periods_each': [r['skipped_periods'] for r in runs],
                   'late_deadline_ms': runs[0]['late_deadline_ms'],
                   'steps': runs[0]['steps'], 'period_ms': params.T * 1e3}
            rt_rows.append(row)
            print(f'{plant:<14} | {row["late_periods"]:4.0f} | {row["fallback_steps"]:8.0f} | '
                  f'{row["skipped_periods"]:7.0f} | {row["slip_s"]:7.3f} | '
                  f'{row["sim_per_wall"]:8.3f} | {row["gap_p50_ms"]:5.1f} / '
                  f'{row["gap_p99_ms"]:5.1f} / {row["gap_max_ms"]:5.1f} | '
                  f'{row["step_p50_ms"]:6.2f} / {row["step_p99_ms"]:5.2f} / '
                  f'{row["step_max_ms"]:5.2f} | {row["steps_over_T"]:8.0f}')
    targets = {}
    six = next((r for r in rows if r['n'] == TARGET_LOCKSTEP_N and r['plant'] == PHYSICS),
               None)
    if six is not None:
        targets['lockstep_n6_x_real_time'] = six['x_real_time']
        targets['lockstep_n6_met'] = six['x_real_time'] >= TARGET_LOCKSTEP_X
    physics_rt = next((r for r in rt_rows if r['plant'] == PHYSICS), None)
    if physics_rt is not None and args.realtime_size == TARGET_REALTIME_N:
        targets['realtime_n50_late_periods'] = physics_rt['late_periods']
        targets['realtime_n50_skipped_periods'] = physics_rt['skipped_periods']
        targets['realtime_n50_met'] = (physics_rt['late_periods'] == 0
                                       and physics_rt['skipped_periods'] == 0)
    if targets:
        print('\ntargets (issue 21): ' + ', '.join(f'{k} {v}' for k, v in targets.items()))
    load_end = load_average()
    print(f'\ntotal wall time {time.perf_counter() - begin:.1f} s; load avg at end {load_end}')
    if args.json:
        print(transport_limit.json_line({
            'script': 'bench_physics', 'strategy': STRATEGY, 'seed': SEED,
            'period_s': params.T, 'duration_s': args.duration, 'steps_per_run': steps,
            'repeats': args.repeats, 'realtime_repeats': args.realtime_repeats,
            'load_start': load_start, 'load_end': load_end, 'cpus': os.cpu_count(),
            'lockstep': rows, 'ratio_mujoco_to_kinematic': ratios, 'realtime': rt_rows,
            'targets': targets}))
    return 0


if __name__ == '__main__':
    sys.exit(main())
