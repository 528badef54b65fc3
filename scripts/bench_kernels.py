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

"""Benchmark of the kernels of the collision-avoidance law, the shield and the metrics.

Every number is a median over repeats measured in this run (timing as in bench_core.py:
one untimed warm-up call, repeats of at least 0.1 s, calls over 1 s timed once each),
and every ratio is taken against the NumPy kernel (`kernel='numpy'`, the implementation
before the compiled kernels) on the same inputs in the same run:

1. The law alone, per kernel, at N = 6, 100, 1000, 10000 (--quick: up to 1000):
   'numpy', 'numba' (one thread below kernels.PARALLEL_MIN_PAIRS, the default), 'numba'
   forced onto numba's threads, and 'tree'.
2. A clf_ca decision per kernel: the law and the collision shield, composed as
   strategies.decide composes them, and decide('clf_ca') itself (kernel 'auto').
3. Agreement with the NumPy kernel: share of switching bits that differ, and
   max |g - g_numpy| / max |g|, on spread (paper density), packed (one hexagonal
   cluster at d_bar) and clustered (ten packed clusters) states.
4. The metrics: compute_metrics and each of its parts at the same N.
5. The compiled code: first call in a fresh process with an empty numba cache (the
   compile) and with the cache this run left (the load).
6. Issue 23 at N = 1000 (the variants timed in turn within each repeat, see
   `interleaved`): clf_ca with and without the collision shield, and with the
   shield before issue 23 (one demotion per round, every pair rescanned; kept as the
   oracle `reference_shield` of src/swarm_core/test/test_shield_reference.py), and
   clf_predictive with the NumPy search against the compiled one, on the uniformly
   random start (`arena_for(1000)`, seed 909090, no spacing), the packed cluster of
   section 3 (spacing d_bar) and a tighter one (spacing d_safe); with a final JSON line.
   6b. The compiled clf_predictive decision on the same states by part: candidate
   pairs, clf_ca's string, set-up and descent, shield (CPU time of the thread).

The machine is shared: the load averages are printed at the start, after each section
and at the end; compare ratios within a run rather than times across runs.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
from pathlib import Path
import subprocess
import sys
import tempfile
import time
from typing import Iterator

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
try:
    import swarm_core  # noqa: F401
except ImportError:  # not installed/sourced: use the sources of this checkout
    sys.path.insert(0, str(HERE.parents[0] / 'src' / 'swarm_core'))

from bench_core import fmt_time, machine_lines, measure, poses_at_paper_density  # noqa: E402
import numba  # noqa: E402
from swarm_core import kernels, metrics, treecode  # noqa: E402
from swarm_core.dynamics import step_unchecked  # noqa: E402
from swarm_core.initial import arena_for, random_poses  # noqa: E402
from swarm_core.laws import AUTO_MIN_N, _setup, collision_avoidance_law, finish  # noqa: E402
from swarm_core.params import SwarmParams, validate_poses  # noqa: E402
from swarm_core.predictive import predictive_law  # noqa: E402
from swarm_core.predictive_kernels import descend, neighbours, sign_start  # noqa: E402
from swarm_core.shield import shield  # noqa: E402
from swarm_core.strategies import decide  # noqa: E402

SIZES = (6, 100, 1000, 10000)
QUICK_MAX_N = 1000
#: Kernels timed: name shown -> (kernel, force numba's threads).
KERNELS = {'numpy': ('numpy', False), 'numba': ('numba', False),
           'numba-par': ('numba', True), 'tree': ('tree', False)}


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """Parse the command line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeats', type=int, default=5,
                        help='timed repeats per measurement; the median is reported (5)')
    parser.add_argument('--quick', action='store_true',
                        help=f'N up to {QUICK_MAX_N} only')
    parser.add_argument('--issue23', action='store_true',
                        help='section 6 only (the shield and clf_predictive at N = 1000)')
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error(f'--repeats must be >= 1, got {args.repeats}')
    return args


def load() -> str:
    """Return the load averages as text."""
    return ', '.join(f'{x:.2f}' for x in os.getloadavg())


@contextlib.contextmanager
def forced_threads(on: bool) -> Iterator[None]:
    """Make the compiled kernels use numba's threads whatever the size of the call."""
    saved = kernels.PARALLEL_MIN_PAIRS
    if on:
        kernels.PARALLEL_MIN_PAIRS = 0
    try:
        yield
    finally:
        kernels.PARALLEL_MIN_PAIRS = saved


def decision(poses: np.ndarray, params: SwarmParams, kernel: str):
    """clf_ca decision with a given kernel: the law, then the shield (as decide does)."""
    law = collision_avoidance_law(poses, params, kernel=kernel)
    safe = shield(validate_poses(poses), law.sigma, params, priority=law.g)
    return finish(law.g, law.v, safe.sigma, safe.demoted)


def packed_poses(n: int, seed: int, params: SwarmParams) -> np.ndarray:
    """One jittered hexagonal cluster at spacing d_bar (an aggregated swarm)."""
    rng = np.random.default_rng(seed)
    side = int(np.ceil(np.sqrt(n))) + 2
    a, b = np.meshgrid(np.arange(side), np.arange(side))
    p = np.column_stack(((a + 0.5 * b).ravel(), (np.sqrt(3) / 2 * b).ravel())) * params.d_bar
    p = p[np.argsort(((p - p.mean(axis=0)) ** 2).sum(axis=1))[:n]]
    p += rng.normal(scale=0.003, size=p.shape)
    return np.column_stack((p, rng.uniform(-np.pi, np.pi, n)))


def clustered_poses(n: int, seed: int, params: SwarmParams) -> np.ndarray:
    """Ten packed clusters in the arena of paper density (aggregation under way)."""
    rng = np.random.default_rng(seed)
    spread = poses_at_paper_density(10, seed, params)[:, :2] * np.sqrt(n / 10.0)
    parts = [packed_poses(n // 10, seed + k, params) for k in range(10)]
    for part, center in zip(parts, spread):
        part[:, :2] += center - part[:, :2].mean(axis=0)
    poses = np.vstack(parts)
    poses[:, 2] = rng.uniform(-np.pi, np.pi, len(poses))
    return poses


def bench_laws(sizes: tuple[int, ...], params: SwarmParams, repeats: int
               ) -> dict[int, dict[str, float]]:
    """Section 1: the law alone per kernel."""
    print('\n1. collision_avoidance_law alone (median per call); ratio = numpy / kernel')
    head = f'{"N":>6} | ' + ' | '.join(f'{name:>10} {"ratio":>7}' for name in KERNELS)
    print(head)
    print('-' * len(head))
    times: dict[int, dict[str, float]] = {}
    for n in sizes:
        poses = poses_at_paper_density(n, 1, params)
        row = {}
        for name, (kernel, par) in KERNELS.items():
            with forced_threads(par):
                row[name], _ = measure(
                    lambda: collision_avoidance_law(poses, params, kernel=kernel), repeats)
        times[n] = row
        print(f'{n:>6} | ' + ' | '.join(
            f'{fmt_time(row[name]):>10} {row["numpy"] / row[name]:>6.1f}x' for name in KERNELS),
            flush=True)
    print(f'numba: one thread below {kernels.PARALLEL_MIN_PAIRS} pairs (B N^2), the default; '
          f'numba-par: numba\'s {numba.get_num_threads()} threads '
          f'({numba.threading_layer()} layer) at every N. \'auto\' = numba from N = '
          f'{AUTO_MIN_N}.\nload avg {load()}')
    return times


def bench_decisions(sizes: tuple[int, ...], params: SwarmParams, repeats: int) -> None:
    """Section 2: a clf_ca decision (law and shield) per kernel, and decide('clf_ca')."""
    print('\n2. clf_ca decision = law + collision shield (median per call); ratio = numpy / '
          'kernel')
    names = list(KERNELS) + ['decide auto', 'shield']
    head = f'{"N":>6} | ' + ' | '.join(f'{name:>11} {"ratio":>6}' for name in names[:-1]) \
        + f' | {"shield":>9}'
    print(head)
    print('-' * len(head))
    for n in sizes:
        poses = poses_at_paper_density(n, 1, params)
        row = {}
        for name, (kernel, par) in KERNELS.items():
            with forced_threads(par):
                row[name], res = measure(lambda: decision(poses, params, kernel), repeats)
        row['decide auto'], _ = measure(lambda: decide('clf_ca', poses, params), repeats)
        law = collision_avoidance_law(poses, params)
        checked = validate_poses(poses)
        row['shield'], _ = measure(
            lambda: shield(checked, law.sigma, params, priority=law.g), repeats)
        print(f'{n:>6} | ' + ' | '.join(
            f'{fmt_time(row[name]):>11} {row["numpy"] / row[name]:>5.1f}x'
            for name in names[:-1]) + f' | {fmt_time(row["shield"]):>9}', flush=True)
    print(f'shield = swarm_core.shield.shield alone on the law\'s string.\nload avg {load()}')


def bench_agreement(sizes: tuple[int, ...], params: SwarmParams) -> None:
    """Section 3: bits that differ from the NumPy kernel, and the g error."""
    print('\n3. Agreement with the NumPy kernel: bits that differ (count / N) and '
          'max |g - g_numpy| / max |g|')
    head = (f'{"N":>6} | {"state":>9} | {"numba bits":>10} | {"numba g err":>11} | '
            f'{"tree bits":>9} | {"tree g err":>10} | {"tree V err":>10}')
    print(head)
    print('-' * len(head))
    states = {'spread': poses_at_paper_density, 'packed': packed_poses,
              'clustered': clustered_poses}
    for n in sizes:
        if n < 100:
            continue
        for name, make in states.items():
            poses = make(n, 3, params)
            ref = collision_avoidance_law(poses, params, kernel='numpy')
            scale = np.abs(ref.g).max()
            cells = []
            for kernel in ('numba', 'tree'):
                res = collision_avoidance_law(poses, params, kernel=kernel)
                flips = int((res.sigma != ref.sigma).sum())
                cells.append((flips, np.abs(res.g - ref.g).max() / scale,
                              abs(res.v / ref.v - 1.0)))
            (nf, ng, _), (tf, tg, tv) = cells
            print(f'{n:>6} | {name:>9} | {nf:>4} / {n:<5}| {ng:>11.1e} | {tf:>3} / {n:<5}| '
                  f'{tg:>10.1e} | {tv:>10.1e}', flush=True)
    print(f'tree: theta = {treecode.THETA}, order = {treecode.ORDER}, leaf = {treecode.LEAF}.'
          f'\nload avg {load()}')


def bench_metrics(sizes: tuple[int, ...], params: SwarmParams, repeats: int) -> None:
    """Section 4: compute_metrics and its parts."""
    print('\n4. Metrics (median per call, spread state; delta* cached)')
    parts = {
        'compute_metrics': lambda p: metrics.compute_metrics(p, params),
        'kappa': lambda p: metrics.kappa(p, params.r),
        'delta': lambda p: metrics.dispersion(p, params.r),
        'delta~': lambda p: metrics.modified_dispersion(p, params.d_bar),
        'min distance': lambda p: metrics.min_pair_distance(p),
        'collisions': lambda p: metrics.collision_count(p, params.r),
    }
    head = f'{"N":>6} | ' + ' | '.join(f'{name:>15}' for name in parts)
    print(head)
    print('-' * len(head))
    for n in sizes:
        poses = poses_at_paper_density(n, 1, params)
        metrics.compute_metrics(poses, params)  # delta*(N) once
        cells = [fmt_time(measure(lambda: fn(poses), repeats)[0]) for fn in parts.values()]
        print(f'{n:>6} | ' + ' | '.join(f'{c:>15}' for c in cells), flush=True)
    print(f'load avg {load()}')


FIRST_CALL = """
import time
tic = time.perf_counter()
import numpy as np
from swarm_core.laws import collision_avoidance_law
from swarm_core.params import SwarmParams
poses = np.random.default_rng(0).uniform(-1.0, 1.0, (200, 3))
imported = time.perf_counter()
collision_avoidance_law(poses, SwarmParams(), kernel='numba')
numba_done = time.perf_counter()
collision_avoidance_law(poses, SwarmParams(), kernel='tree')
tree_done = time.perf_counter()
print(imported - tic, numba_done - imported, tree_done - numba_done)
"""


def bench_first_call() -> None:
    """Section 5: the first call of each compiled kernel in a fresh process."""
    print('\n5. First call in a fresh process (one sample each): compile with an empty '
          'numba cache, then load from that cache')
    head = f'{"cache":>8} | {"import":>8} | {"numba 1st":>9} | {"tree 1st":>9}'
    print(head)
    print('-' * len(head))
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ('empty', 'warm'):
            out = subprocess.run([sys.executable, '-c', FIRST_CALL], env=env, check=True,
                                 capture_output=True, text=True, timeout=600)
            t_import, t_numba, t_tree = (float(x) for x in out.stdout.split())
            print(f'{label:>8} | {fmt_time(t_import):>8} | {fmt_time(t_numba):>9} | '
                  f'{fmt_time(t_tree):>9}', flush=True)
        size = sum(f.stat().st_size for f in Path(cache).rglob('*') if f.is_file())
    print(f'cache size {size / 2 ** 20:.1f} MiB. Without NUMBA_CACHE_DIR the cache is the '
          f'__pycache__ folder beside swarm_core\'s compiled modules (kernels.py, '
          f'shield_kernels.py, predictive_*.py, treecode.py).\n'
          f'load avg {load()}')


def interleaved(fns: dict, repeats: int
                ) -> tuple[dict[str, float], dict[str, float], dict[str, object]]:
    """Median wall and CPU time per call of each function, taking turns in each repeat.

    On a shared machine the load drifts; timing the variants in turn (each repeat times
    every function over at least 0.05 s) exposes them to the same load, so their ratios
    hold better than those of back-to-back medians. The CPU time of the calling thread
    (time.thread_time; the kernels run on it at N = 1000) leaves out the time the thread
    waited for a core. Returns the wall medians, the CPU medians (s) and the last results.
    """
    results = {name: fn() for name, fn in fns.items()}  # warm-up
    number = {}
    for name, fn in fns.items():
        tic = time.perf_counter()
        fn()
        number[name] = max(1, int(np.ceil(0.05 / max(time.perf_counter() - tic, 1e-7))))
    wall: dict[str, list[float]] = {name: [] for name in fns}
    cpu: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            tic, cpu_tic = time.perf_counter(), time.thread_time()
            for _ in range(number[name]):
                results[name] = fn()
            wall[name].append((time.perf_counter() - tic) / number[name])
            cpu[name].append((time.thread_time() - cpu_tic) / number[name])
    return ({name: float(np.median(v)) for name, v in wall.items()},
            {name: float(np.median(v)) for name, v in cpu.items()}, results)


def reference_shield_function():
    """Return the shield before issue 23, from the test that keeps it as its oracle."""
    sys.path.insert(0, str(HERE.parents[0] / 'src' / 'swarm_core' / 'test'))
    from test_shield_reference import reference_shield
    return reference_shield


def issue23_states(params: SwarmParams) -> dict[str, np.ndarray]:
    """Return the start states of section 6, N = 1000."""
    width, height = arena_for(1000)
    tight = packed_poses(1000, 909090, params)
    tight[:, :2] *= params.d_safe / params.d_bar
    return {'random': random_poses(1000, seed=909090, width=width, height=height,
                                   min_spacing=0.0),
            'packed': packed_poses(1000, 909090, params),
            'packed d_safe': tight}


def bench_issue23(params: SwarmParams, repeats: int) -> dict[str, dict[str, float]]:
    """Section 6: the shield's cost and the compiled clf_predictive at N = 1000."""
    print('\n6. Issue 23 at N = 1000 (median per decision): clf_ca without / with the '
          'shield, the shield before issue 23; clf_predictive NumPy / compiled')
    old_shield = reference_shield_function()

    def old_decision(poses):
        law = collision_avoidance_law(poses, params)
        safe = old_shield(validate_poses(poses), law.sigma, params, priority=law.g)
        return finish(law.g, law.v, safe.sigma, safe.demoted)

    def predictive_decision(poses, kernel):
        # As decide('clf_predictive') composes it, with the kernel of the search.
        law = predictive_law(poses, params, kernel=kernel)
        safe = shield(validate_poses(poses), law.sigma, params, priority=law.g)
        return finish(law.g, law.v, safe.sigma, safe.demoted)

    head = (f'{"state":>13} | {"demoted":>7} | {"ca bare":>9} | {"ca shield":>9} {"ratio":>6} | '
            f'{"old shield":>10} {"ratio":>6} | {"pred numpy":>10} | {"pred numba":>10} '
            f'{"ratio":>6} | {"law only":>9} | {"vs ca":>5} | same | NumPy runs')
    print(head)
    print('-' * len(head))
    out: dict[str, dict[str, float]] = {}
    for name, poses in issue23_states(params).items():
        times, cpu, results = interleaved({
            'ca_bare': lambda: decide('clf_ca', poses, params, shield=False),
            'ca_shield': lambda: decide('clf_ca', poses, params),
            'ca_old_shield': lambda: old_decision(poses),
            'pred_numpy': lambda: predictive_decision(poses, 'numpy'),
            'pred_numba': lambda: predictive_decision(poses, 'numba'),
            'pred_numba_law': lambda: predictive_law(poses, params, kernel='numba'),
        }, repeats)
        row: dict[str, float] = dict(times)
        row.update({f'cpu_{key}': value for key, value in cpu.items()})
        new, old = results['ca_shield'], results['ca_old_shield']
        ref, got = results['pred_numpy'], results['pred_numba']
        assert np.array_equal(new.sigma, old.sigma), 'the shield changed its strings'
        row['demoted'] = int(new.demoted.sum())
        row['same_strings'] = bool(np.array_equal(got.sigma, ref.sigma))
        row['numpy_runs'] = int(predictive_fallbacks(poses, params))
        row['ca_shield_ratio'] = row['ca_shield'] / row['ca_bare']
        row['ca_old_shield_ratio'] = row['ca_old_shield'] / row['ca_bare']
        row['pred_speedup'] = row['pred_numpy'] / row['pred_numba']
        row['pred_vs_ca'] = row['pred_numba'] / row['ca_bare']
        row['cpu_ca_shield_ratio'] = cpu['ca_shield'] / cpu['ca_bare']
        row['cpu_pred_speedup'] = cpu['pred_numpy'] / cpu['pred_numba']
        out[name] = row
        print(f'{name:>13} | {row["demoted"]:>7} | {fmt_time(row["ca_bare"]):>9} | '
              f'{fmt_time(row["ca_shield"]):>9} {row["ca_shield_ratio"]:>5.2f}x | '
              f'{fmt_time(row["ca_old_shield"]):>10} {row["ca_old_shield_ratio"]:>5.1f}x | '
              f'{fmt_time(row["pred_numpy"]):>10} | {fmt_time(row["pred_numba"]):>10} '
              f'{row["pred_speedup"]:>5.1f}x | {fmt_time(row["pred_numba_law"]):>9} | '
              f'{row["pred_vs_ca"]:>4.1f}x | '
              f'{"yes" if row["same_strings"] else "NO":>4} | {row["numpy_runs"]:>10}',
              flush=True)
        print(f'{"  CPU time":>13} | {"":>7} | {fmt_time(cpu["ca_bare"]):>9} | '
              f'{fmt_time(cpu["ca_shield"]):>9} {row["cpu_ca_shield_ratio"]:>5.2f}x | '
              f'{fmt_time(cpu["ca_old_shield"]):>10} '
              f'{cpu["ca_old_shield"] / cpu["ca_bare"]:>5.1f}x | '
              f'{fmt_time(cpu["pred_numpy"]):>10} | {fmt_time(cpu["pred_numba"]):>10} '
              f'{row["cpu_pred_speedup"]:>5.1f}x | {fmt_time(cpu["pred_numba_law"]):>9} | '
              f'{cpu["pred_numba"] / cpu["ca_bare"]:>4.1f}x |', flush=True)
    print('Each state: wall time, then the CPU time of the thread (same calls). '
          'ca shield ratio = with the shield / without (target <= 2); old shield ratio '
          'likewise for the shield before issue 23; pred numba ratio = NumPy / compiled '
          '(both with the shield, target <= 10 ms); law only = predictive_law without the '
          'shield; vs ca = the compiled clf_predictive with the shield / clf_ca bare (a '
          'ratio that the load affects less than the times); same = the compiled string '
          'equals the NumPy one; NumPy runs = runs the compiled search handed to NumPy.'
          f'\nload avg {load()}')
    bench_predictive_parts(params, repeats)
    return out


def bench_predictive_parts(params: SwarmParams, repeats: int) -> None:
    """Where a compiled clf_predictive decision's time goes at N = 1000 (CPU medians)."""
    print('\n6b. The compiled clf_predictive decision at N = 1000 by part (median CPU time '
          'of the thread per call)')
    head = (f'{"state":>13} | {"pairs":>9} | {"start":>9} | {"search":>9} | {"flips":>5} | '
            f'{"shield":>9} | {"decision":>9}')
    print(head)
    print('-' * len(head))
    for name, poses in issue23_states(params).items():
        n = len(poses)
        flat = poses[None]
        stay = np.ascontiguousarray(flat[..., :2])
        move = step_unchecked(flat, np.ones((1, n), np.bool_), params)[..., :2]
        pairs = neighbours(stay, move, params.d_bar)
        e = _setup(poses, None)[1].reshape(1, n, 2)
        zero = np.zeros((1, n))
        sign = sign_start(stay, e, zero, zero, pairs, d_bar=params.d_bar,
                          d_min=params.d_min, v_t=params.v_t1)[0]
        law = predictive_law(poses, params, kernel='numba')
        valid = validate_poses(poses)
        _, cpu, results = interleaved({
            'pairs': lambda: neighbours(stay, move, params.d_bar),
            'start': lambda: sign_start(stay, e, zero, zero, pairs, d_bar=params.d_bar,
                                        d_min=params.d_min, v_t=params.v_t1),
            'search': lambda: descend(stay, move, sign, None, start='sign', order='best',
                                      monotone=True, d_bar=params.d_bar, d_min=params.d_min,
                                      period=params.T, pairs=pairs),
            'shield': lambda: shield(valid, law.sigma, params, priority=law.g),
            'decision': lambda: decide('clf_predictive', poses, params),
        }, repeats)
        flips = int(results['search'][3][0])
        print(f'{name:>13} | {fmt_time(cpu["pairs"]):>9} | {fmt_time(cpu["start"]):>9} | '
              f'{fmt_time(cpu["search"]):>9} | {flips:>5} | '
              f'{fmt_time(cpu["shield"]):>9} | {fmt_time(cpu["decision"]):>9}', flush=True)
    print("pairs = the candidate pairs (cell grid); start = clf_ca's string on them "
          '(predictive_kernels.sign_start); search = set-up (O(N^2), 4 square roots per '
          'pair) and descent (predictive_kernels.descend; O(N) per flip); '
          f"decision = decide('clf_predictive').\nload avg {load()}")


def predictive_fallbacks(poses: np.ndarray, params: SwarmParams) -> int:
    """Count the runs of this state that the compiled predictive search hands to NumPy."""
    law = collision_avoidance_law(poses, params)
    stay = poses[None, :, :2].copy()
    move = step_unchecked(poses[None], np.ones((1, len(poses)), np.bool_), params)[..., :2]
    return int(descend(stay, move, law.sigma[None], None, start='sign', order='best',
                       monotone=True, d_bar=params.d_bar, d_min=params.d_min,
                       period=params.T)[2].sum())


def main(argv: list[str] | None = None) -> int:
    """Run every section and print the tables; return the exit code."""
    args = parse_args(argv)
    params = SwarmParams()
    sizes = tuple(n for n in SIZES if not args.quick or n <= QUICK_MAX_N)
    start = time.perf_counter()
    print('bench_kernels: the collision-avoidance law per kernel, the shield, the metrics')
    for line in machine_lines():
        print(line)
    # Compile (or load) every kernel before timing anything, on numba's threads.
    warm = poses_at_paper_density(100, 0, params)
    for kernel in ('numba', 'tree'):
        with forced_threads(True):
            collision_avoidance_law(warm, params, kernel=kernel)
    print(f'numba       {numba.__version__}, threading layer {numba.threading_layer()}, '
          f'threads {numba.get_num_threads()}')
    print(f'settings    repeats={args.repeats}, quick={args.quick}, poses at the paper\'s '
          f'density (6 robots per 3.2 m x 2.0 m), seed 1')
    # The compiled shield demotions and predictive search too.
    decide('clf_predictive', packed_poses(100, 0, params), params)
    if not args.issue23:
        bench_laws(sizes, params, args.repeats)
        bench_decisions(sizes, params, args.repeats)
        bench_agreement(sizes, params)
        bench_metrics(sizes, params, args.repeats)
        bench_first_call()
    issue23 = bench_issue23(params, args.repeats)
    print(f'\ntotal wall time {time.perf_counter() - start:.1f} s; load avg at end {load()}')
    print(json.dumps({'bench': 'bench_kernels', 'section': 'issue23', 'n': 1000,
                      'repeats': args.repeats, 'load_avg_end': list(os.getloadavg()),
                      'seconds_per_decision': issue23}))
    return 0


if __name__ == '__main__':
    sys.exit(main())
