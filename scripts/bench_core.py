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

"""Benchmark of the pure core (no ROS): decisions, metrics, memory and Monte Carlo.

Every number is a median over repeats, measured in this run, and every ratio is taken
against a baseline measured in the same run on the same inputs:

1. Per decision, at N = 6, 100, 1000, 10000 (--quick: up to 1000): ``decide('clf')``,
   ``decide('clf_ca')``, ``decide('sa')`` and ``compute_metrics``, against BASELINE A, a
   straightforward dense N x N NumPy implementation of the collision-avoidance g written
   in this script (skipped above N = 2000, where each N x N float64 temporary would take
   N^2 * 8 bytes, 0.8 GB at N = 10000).
2. The argmin of eq. 25 by the sign rule (``decide('clf_ca')``) against BASELINE B, the
   brute-force enumeration of all 2^N switching strings, at N = 6 and 10.
3. Peak memory (tracemalloc) of one clf_ca (and sa) decision at the largest N, against
   the size of one N x N float64 array.
4. Monte Carlo throughput: ``rollout_batch`` of 100 runs x 1212 steps (N = 6, clf_ca)
   against a Python loop of ``rollout`` over the same 100 runs (--quick: 20 runs).

Positions are drawn at the paper's density (6 robots in the 3.2 m x 2.0 m arena; the
arena is scaled by sqrt(N / 6)), pairs at least d_bar apart, headings uniform.
Timing: one untimed warm-up call, then calls per repeat chosen so that a repeat lasts at
least 0.1 s; a call that takes over 1 s is timed once per repeat and its first (warm-up)
call counts as the first repeat.
"""

from __future__ import annotations

import argparse
import datetime
import gc
import itertools
import math
import os
from pathlib import Path
import platform
import statistics
import sys
import time
import tracemalloc
from typing import Callable

import numpy as np

try:
    import swarm_core  # noqa: F401
except ImportError:  # not installed/sourced: use the sources of this checkout
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'src' / 'swarm_core'))

import scipy  # noqa: E402
from swarm_core.dynamics import velocity  # noqa: E402
from swarm_core.initial import ARENA_HEIGHT, ARENA_WIDTH  # noqa: E402
from swarm_core.initial import random_poses, random_poses_batch  # noqa: E402
from swarm_core.metrics import compute_metrics  # noqa: E402
from swarm_core.params import SwarmParams  # noqa: E402
from swarm_core.rollout import rollout, rollout_batch  # noqa: E402
from swarm_core.strategies import decide  # noqa: E402

#: Swarm sizes of the per-decision table (--quick keeps those <= QUICK_MAX_N).
SIZES = (6, 100, 1000, 10000)
QUICK_MAX_N = 1000
#: Largest N for which the dense N x N baseline runs.
DENSE_MAX_N = 2000
#: Swarm sizes of the brute-force enumeration.
BRUTE_SIZES = (6, 10)
#: Monte Carlo: runs, steps (40 s at T = 0.033 s) and N.
MC_RUNS, MC_QUICK_RUNS, MC_STEPS, MC_N = 100, 20, 1212, 6
#: A repeat lasts at least this long (s); calls longer than SLOW_CALL are timed once.
MIN_REPEAT_TIME = 0.1
SLOW_CALL = 1.0


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """Parse the command line."""
    parser = argparse.ArgumentParser(
        description='Benchmark the pure core (no ROS): decisions per strategy, metrics, '
                    'a dense N x N baseline, brute-force 2^N enumeration, peak memory and '
                    'Monte Carlo throughput. Prints medians over repeats and ratios against '
                    'baselines measured in the same run.')
    parser.add_argument('--repeats', type=int, default=5,
                        help='timed repeats per measurement; the median is reported (5)')
    parser.add_argument('--quick', action='store_true',
                        help=f'N up to {QUICK_MAX_N} only and {MC_QUICK_RUNS} Monte Carlo '
                             f'runs instead of {MC_RUNS}')
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error(f'--repeats must be >= 1, got {args.repeats}')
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
    load = ', '.join(f'{x:.2f}' for x in os.getloadavg()) if hasattr(os, 'getloadavg') \
        else 'n/a'
    return [
        f'date        {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M:%S} UTC',
        f'machine     {uname.system} {uname.release} {uname.machine}, node {uname.node}',
        f'processor   platform.processor()={platform.processor()!r}, cpuinfo {model!r}',
        f'cpus        os.cpu_count()={os.cpu_count()}, usable by this process={usable}',
        f'software    Python {platform.python_version()} ({platform.python_implementation()})'
        f', NumPy {np.__version__}, SciPy {scipy.__version__}',
        f'load avg    {load} (1, 5, 15 min) at start',
    ]


def fmt_time(seconds: float) -> str:
    """Format a duration with a unit that keeps 3-4 significant digits."""
    if not math.isfinite(seconds):
        return '-'
    if seconds < 1e-3:
        return f'{seconds * 1e6:.1f} us'
    if seconds < 1.0:
        return f'{seconds * 1e3:.2f} ms'
    return f'{seconds:.3f} s'


def measure(fn: Callable[[], object], repeats: int) -> tuple[float, object]:
    """Median wall time of one call of fn over `repeats` repeats (s), and its last result.

    See the module docstring for the warm-up and the calls per repeat.
    """
    gc.collect()
    tic = time.perf_counter()
    out = fn()
    first = time.perf_counter() - tic
    if first >= SLOW_CALL:
        times = [first]
        for _ in range(repeats - 1):
            tic = time.perf_counter()
            out = fn()
            times.append(time.perf_counter() - tic)
        return statistics.median(times), out
    number = max(1, math.ceil(MIN_REPEAT_TIME / max(first, 1e-7)))
    times = []
    for _ in range(repeats):
        tic = time.perf_counter()
        for _ in range(number):
            out = fn()
        times.append((time.perf_counter() - tic) / number)
    return statistics.median(times), out


def poses_at_paper_density(n: int, seed: int, params: SwarmParams) -> np.ndarray:
    """N poses in the paper's arena scaled to hold N robots at its density (6 per arena)."""
    scale = max(1.0, math.sqrt(n / 6.0))
    return random_poses(n, seed=seed, width=ARENA_WIDTH * scale, height=ARENA_HEIGHT * scale,
                        params=params)


# --------------------------------------------------------------------------------------
# BASELINE A: the collision-avoidance law written the straightforward dense way.
# Not the project's code: a plain N x N NumPy version of eq. 17-23 to compare against.
# --------------------------------------------------------------------------------------
def baseline_dense_ca_gradient(poses: np.ndarray, params: SwarmParams
                               ) -> tuple[np.ndarray, float]:
    """BASELINE: dV/dp_i (N, 2) and V of the collision-avoidance CLF with N x N arrays."""
    x, y = poses[:, 0], poses[:, 1]
    dx = x[:, None] - x[None, :]
    dy = y[:, None] - y[None, :]
    d = np.sqrt(dx * dx + dy * dy)
    np.fill_diagonal(d, 1.0)  # placeholder; the diagonal is zeroed below
    d_bar, d_min = params.d_bar, params.d_min
    far = d >= d_bar
    e = d - d_bar
    w = 1.0 / (d - d_min)
    phi = np.where(far, 0.5 * e * e, 0.5 * (e * w) ** 2)
    dphi = np.where(far, e, (d_bar - d_min) * e * w ** 3)
    coef = dphi / d
    np.fill_diagonal(coef, 0.0)
    np.fill_diagonal(phi, 0.0)
    grad = np.stack(((coef * dx).sum(axis=1), (coef * dy).sum(axis=1)), axis=-1)
    return grad, 0.5 * float(phi.sum())


def baseline_dense_ca_decision(poses: np.ndarray, params: SwarmParams
                               ) -> tuple[np.ndarray, np.ndarray, float, float]:
    """BASELINE A: (g, sigma, V, V-dot) of the collision-avoidance law, dense N x N."""
    grad, v = baseline_dense_ca_gradient(poses, params)
    theta = poses[:, 2]
    g = params.v_t1 * (grad[:, 0] * np.cos(theta) + grad[:, 1] * np.sin(theta))
    sigma = g < 0.0
    return g, sigma, v, float(g[sigma].sum())


# --------------------------------------------------------------------------------------
# BASELINE B: eq. 25 by brute force, V-dot of every one of the 2^N switching strings.
# --------------------------------------------------------------------------------------
def baseline_brute_force_decision(poses: np.ndarray, params: SwarmParams
                                  ) -> tuple[np.ndarray, float]:
    """BASELINE B: argmin over all 2^N strings of V-dot = sum_i dV/dp_i . p_i'(sigma)."""
    n = poses.shape[0]
    grad, _ = baseline_dense_ca_gradient(poses, params)
    strings = np.array(list(itertools.product((False, True), repeat=n)), dtype=np.bool_)
    field = velocity(np.broadcast_to(poses, (strings.shape[0], n, 3)), strings, params)
    v_dot = (field[..., 0] * grad[:, 0] + field[..., 1] * grad[:, 1]).sum(axis=-1)
    best = int(np.argmin(v_dot))
    return strings[best], float(v_dot[best])


def bench_decisions(sizes: tuple[int, ...], params: SwarmParams, repeats: int) -> None:
    """Section 1: time per decision of every strategy and of compute_metrics."""
    print('\n1. Time per call (median); baseline A = dense N x N collision-avoidance g')
    head = (f'{"N":>6} | {"clf":>9} | {"clf_ca":>9} | {"baseline A":>10} | {"A/clf_ca":>8} '
            f'| {"max|dg|/max|g|":>14} | {"sa":>9} | {"metrics":>9} | {"metrics 1st":>11}')
    print(head)
    print('-' * len(head))
    skipped = []
    for n in sizes:
        poses = poses_at_paper_density(n, 1, params)
        # First call of compute_metrics at this N (includes the cached delta*(N) search).
        tic = time.perf_counter()
        compute_metrics(poses, params)
        metrics_first = time.perf_counter() - tic
        t_clf, _ = measure(lambda: decide('clf', poses, params), repeats)
        t_ca, res = measure(lambda: decide('clf_ca', poses, params), repeats)
        if n <= DENSE_MAX_N:
            t_dense, dense = measure(lambda: baseline_dense_ca_decision(poses, params),
                                     repeats)
            err = f'{np.max(np.abs(res.g - dense[0])) / np.max(np.abs(res.g)):14.1e}'
            dense_cell, ratio_cell = fmt_time(t_dense), f'{t_dense / t_ca:7.2f}x'
        else:
            skipped.append(n)
            dense_cell, ratio_cell, err = 'skipped', '-', f'{"-":>14}'
        t_sa, _ = measure(lambda: decide('sa', poses, params), repeats)
        t_met, _ = measure(lambda: compute_metrics(poses, params), repeats)
        print(f'{n:>6} | {fmt_time(t_clf):>9} | {fmt_time(t_ca):>9} | {dense_cell:>10} | '
              f'{ratio_cell:>8} | {err} | {fmt_time(t_sa):>9} | {fmt_time(t_met):>9} | '
              f'{fmt_time(metrics_first):>11}', flush=True)
    print('A/clf_ca > 1: the core is faster than the dense baseline. metrics 1st = first '
          'call at that N\n(one sample; includes the one-off delta*(N) lattice search, '
          'cached afterwards).')
    for n in skipped:
        print(f'Baseline A skipped at N = {n} (> {DENSE_MAX_N}): each N x N float64 '
              f'temporary would take {n * n * 8 / 1e9:.2f} GB, and it needs about ten.')


def bench_brute_force(params: SwarmParams, repeats: int) -> None:
    """Section 2: sign rule against enumerating all 2^N switching strings."""
    print('\n2. Argmin of eq. 25: sign rule (decide clf_ca) vs baseline B = all 2^N strings')
    head = (f'{"N":>6} | {"strings":>8} | {"sign rule":>9} | {"baseline B":>10} | '
            f'{"B/sign":>8} | {"same sigma":>10} | {"|dV-dot|":>9}')
    print(head)
    print('-' * len(head))
    for n in BRUTE_SIZES:
        poses = poses_at_paper_density(n, 2, params)
        t_sign, res = measure(lambda: decide('clf_ca', poses, params), repeats)
        t_brute, (sigma, v_dot) = measure(
            lambda: baseline_brute_force_decision(poses, params), repeats)
        same = 'yes' if np.array_equal(sigma, res.sigma) else 'NO'
        print(f'{n:>6} | {2 ** n:>8} | {fmt_time(t_sign):>9} | {fmt_time(t_brute):>10} | '
              f'{t_brute / t_sign:7.1f}x | {same:>10} | {abs(v_dot - res.v_dot):9.1e}',
              flush=True)
    print('Baseline B holds a (2^N, N, 3) array of vector fields: its time and memory '
          'double with every robot.')


def peak_bytes(fn: Callable[[], object]) -> int:
    """Peak bytes traced by tracemalloc during one call of fn."""
    gc.collect()
    tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def bench_memory(n_max: int, params: SwarmParams) -> None:
    """Section 3: peak memory of a decision against one N x N float64 array."""
    print('\n3. Peak memory of one call (tracemalloc), against one N x N float64 array')
    head = f'{"call":>24} | {"N":>6} | {"peak":>10} | {"N x N x 8 B":>11} | {"peak/NxN":>8}'
    print(head)
    print('-' * len(head))
    cases = [('decide clf_ca', 1000, lambda p: decide('clf_ca', p, params)),
             ('baseline A (dense)', 1000, lambda p: baseline_dense_ca_decision(p, params))]
    if n_max > 1000:
        cases += [('decide clf_ca', n_max, lambda p: decide('clf_ca', p, params)),
                  ('decide sa', n_max, lambda p: decide('sa', p, params))]
    for name, n, call in cases:
        poses = poses_at_paper_density(n, 1, params)
        peak = peak_bytes(lambda: call(poses))
        square = n * n * 8
        print(f'{name:>24} | {n:>6} | {peak / 2 ** 20:>6.1f} MiB | '
              f'{square / 2 ** 20:>7.1f} MiB | {peak / square:>8.4f}', flush=True)


def bench_monte_carlo(runs: int, params: SwarmParams, repeats: int) -> None:
    """Section 4: rollout_batch against a Python loop of rollout over the same runs."""
    print(f'\n4. Monte Carlo: {runs} runs x {MC_STEPS} steps, N = {MC_N}, clf_ca '
          '(baseline: Python loop of rollout)')
    poses0 = random_poses_batch(runs, MC_N, seed=0, params=params)

    def batched() -> np.ndarray:
        return rollout_batch(poses0, params, 'clf_ca', MC_STEPS).final_poses

    def looped() -> np.ndarray:
        return np.stack([rollout(poses0[b], params, 'clf_ca', MC_STEPS).poses[-1]
                         for b in range(runs)])

    t_batch, final_batch = measure(batched, repeats)
    t_loop, final_loop = measure(looped, repeats)
    same = np.array_equal(final_batch, final_loop)
    run_steps = runs * MC_STEPS
    head = f'{"method":>28} | {"time":>9} | {"run-steps/s":>11} | {"ratio":>7}'
    print(head)
    print('-' * len(head))
    print(f'{"loop of rollout (baseline)":>28} | {fmt_time(t_loop):>9} | '
          f'{run_steps / t_loop:>11.0f} | {1.0:>6.2f}x')
    print(f'{"rollout_batch":>28} | {fmt_time(t_batch):>9} | '
          f'{run_steps / t_batch:>11.0f} | {t_loop / t_batch:>6.2f}x')
    print(f'final poses of both identical bit for bit: {"yes" if same else "NO"}')


def main(argv: list[str] | None = None) -> int:
    """Run every benchmark and print the tables; return the exit code."""
    args = parse_args(argv)
    params = SwarmParams()
    sizes = tuple(n for n in SIZES if not args.quick or n <= QUICK_MAX_N)
    start = time.perf_counter()
    print('bench_core: the pure core of swarm_clf (no ROS)')
    for line in machine_lines():
        print(line)
    print(f'settings    repeats={args.repeats}, quick={args.quick}, Table 1 parameters '
          f'(T = {params.T} s, d_bar = {params.d_bar:.4f} m, d_min = {params.d_min:.4f} m)')
    bench_decisions(sizes, params, args.repeats)
    bench_brute_force(params, args.repeats)
    bench_memory(max(sizes), params)
    bench_monte_carlo(MC_QUICK_RUNS if args.quick else MC_RUNS, params, args.repeats)
    load = ', '.join(f'{x:.2f}' for x in os.getloadavg()) if hasattr(os, 'getloadavg') \
        else 'n/a'
    print(f'\ntotal wall time {time.perf_counter() - start:.1f} s; load avg at end {load}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
