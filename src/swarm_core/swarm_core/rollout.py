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

"""Closed-loop simulation through the core alone (no ROS): controller + dynamics.

Step order, the same as the ROS graph's: at step k the controller sees
`observe(poses_k)`, decides sigma_k, and poses_{k+1} = step(poses_k, sigma_k). With
`observe=swarm_core.geometry.transmit_poses` the controller sees exactly what
the controller node sees through PoseStamped messages, so both agree bit for bit.

With `links` (a `swarm_core.links.LinkConfig`) the poses reach the controller and the
bits reach the robots through imperfect links (delay, loss, noise, and optionally the
delay-compensating prediction): the controller decides on what it holds, only once every
robot's pose has arrived, and the robots apply what reaches them (see `links`). Without
it (or with an ideal LinkConfig) the loop is the ideal one above, bit for bit.

`strategy` is a name of `strategies.STRATEGIES` (decided by `strategies.decide`) or any
law `f(poses, params, target) -> LawResult` (e.g. a shielded custom law).

Deterministic: the same inputs give the same trajectory, bit for bit. Each run of
`rollout_batch` equals `rollout` of that run alone, bit for bit (with links: run b of the
batch equals the run alone with the link seed + b), as every law reduces each robot's
row on its own.
"""

from __future__ import annotations

from typing import Callable, NamedTuple, Sequence

import numpy as np
from swarm_core import metrics as mt
from swarm_core import packing
from swarm_core.dynamics import step_unchecked
from swarm_core.laws import LawResult
from swarm_core.links import LinkConfig, Links
from swarm_core.params import SwarmClfError, SwarmParams, validate_modes, validate_poses
from swarm_core.strategies import decide, validate_strategy

__all__ = [
    'BATCH_METRICS',
    'DEFAULT_BATCH_METRICS',
    'BatchTrajectory',
    'Trajectory',
    'rollout',
    'rollout_batch',
]

#: Map from true poses to the poses the controller sees (e.g. transmit_poses).
Observer = Callable[[np.ndarray], np.ndarray]

#: A law given as a function: f(poses, params, target) -> LawResult.
Law = Callable[[np.ndarray, SwarmParams, 'np.ndarray | None'], LawResult]

#: Per-step quantities `rollout_batch` can record. State metrics (of the true poses_k):
#: 'delta', 'delta_tilde', 'eta', 'kappa', 'min_distance', 'collisions' (pairs closer
#: than 2 r), 'collision_onsets' (of those, the pairs that were not closer than 2 r at the
#: previous recorded step; at the first, all); decision metrics (of the law at poses_k as
#: observed; NaN where it did not decide): 'v', 'v_dot', 'mode1_fraction'.
BATCH_METRICS = ('delta', 'delta_tilde', 'eta', 'kappa', 'min_distance', 'collisions',
                 'collision_onsets', 'v', 'v_dot', 'mode1_fraction')

#: What `rollout_batch` records when `metrics` is not given.
DEFAULT_BATCH_METRICS = ('delta', 'delta_tilde', 'kappa', 'min_distance', 'collisions')

_DECISION_METRICS = ('v', 'v_dot', 'mode1_fraction')


class Trajectory(NamedTuple):
    """A full closed-loop trajectory.

    Attributes:
        poses: float64 (steps + 1, N, 3) true poses (or (steps + 1, B, N, 3)).
        modes: bool (steps, N): the string applied from poses_k to poses_{k+1} (with
            links: the bits that reached the robots, else the law's sigma_k).
        g: float64 (steps, N): the law's coefficients at step k (NaN for 'sa', and
            where the law did not decide).
        v: float64 (steps,): V at the observed poses_k (NaN for 'sa' or no decision).
        v_dot: float64 (steps,): V-dot of sigma_k (NaN for 'sa' or no decision).
        demoted: bool (steps, N): robots the collision shield turned to mode 0 at step k.

    """

    poses: np.ndarray
    modes: np.ndarray
    g: np.ndarray
    v: np.ndarray
    v_dot: np.ndarray
    demoted: np.ndarray


class BatchTrajectory(NamedTuple):
    """What `rollout_batch` keeps of B closed-loop runs.

    Attributes:
        final_poses: float64 (B, N, 3) poses after the last step.
        final_modes: bool (B, N) string applied in the last step (all False if steps = 0).
        record_steps: int (K,) step indices k at which metrics were recorded.
        metrics: name -> (K, B) array of each recorded metric.
        wanted: int (B,) mode-1 decisions of the law over all steps, before the shield.
        demoted: int (B,) of those, the ones the collision shield turned to mode 0.

    """

    final_poses: np.ndarray
    final_modes: np.ndarray
    record_steps: np.ndarray
    metrics: dict[str, np.ndarray]
    wanted: np.ndarray
    demoted: np.ndarray


def _check_steps(steps: object) -> int:
    """Return steps as an int >= 0 or raise SwarmClfError."""
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 0:
        raise SwarmClfError('steps', steps, 'an integer >= 0')
    return int(steps)


def _seen(poses: np.ndarray, observe: Observer | None) -> np.ndarray:
    """Poses as the controller sees them."""
    return poses if observe is None else observe(poses)


def _law(strategy: str | Law, params: SwarmParams,
         shield: bool | None) -> Callable[[np.ndarray, np.ndarray | None], LawResult]:
    """Return f(poses, target) -> LawResult for a strategy name or a law function."""
    if callable(strategy):
        return lambda poses, target: strategy(poses, params, target)
    name = validate_strategy(strategy)
    return lambda poses, target: decide(name, poses, params, target, shield=shield)


def _check_links(links: LinkConfig | None) -> LinkConfig | None:
    if links is not None and not isinstance(links, LinkConfig):
        raise SwarmClfError('links', links, 'a swarm_core.links.LinkConfig or None')
    return links


def _nan_result(shape: tuple[int, ...]) -> LawResult:
    """Return a LawResult for runs in which the law did not decide (all mode 0)."""
    lead = shape[:-1]
    return LawResult(np.full(shape, np.nan), np.zeros(shape, dtype=np.bool_),
                     np.full(lead, np.nan) if lead else float('nan'),
                     np.full(lead, np.nan) if lead else float('nan'),
                     np.zeros(shape, dtype=np.bool_))


def _decide_where_ready(law: Callable[[np.ndarray, np.ndarray | None], LawResult],
                        seen: np.ndarray, ready: np.ndarray | bool,
                        target: np.ndarray | None) -> LawResult:
    """Decide on the runs that are ready; NaN and mode 0 for the others."""
    shape = seen.shape[:-1]
    if np.all(ready):
        return law(seen, target)
    out = _nan_result(shape)
    if not np.any(ready):
        return out
    idx = np.nonzero(np.asarray(ready))[0]
    sub_target = target
    if target is not None and np.ndim(target) == 2:
        sub_target = np.asarray(target)[idx]
    res = law(seen[idx], sub_target)
    validate_modes(res.sigma, (idx.size,) + shape[1:], name='observed modes')
    for mine, theirs in zip(out, res):
        np.asarray(mine)[idx] = theirs  # every field is an array here (runs have a lead)
    return out


def rollout(poses0: np.ndarray, params: SwarmParams, strategy: str | Law, steps: int, *,
            target: np.ndarray | None = None, observe: Observer | None = None,
            shield: bool | None = None, links: LinkConfig | None = None) -> Trajectory:
    """Simulate `steps` periods of the closed loop and keep everything.

    Args:
        poses0: Initial poses (N, 3) (or a batch (B, N, 3)), m and rad.
        params: Robot parameters (T, integrator, ...).
        strategy: One of strategies.STRATEGIES, or a law f(poses, params, target).
        steps: Number of periods, >= 0 (duration = steps * T).
        target: Target p_o (2,), m, for the tracking laws.
        observe: Map from the true poses to what the controller sees, or None.
        shield: The collision shield (see `strategies.decide`; None: its default).
        links: Imperfect links (`swarm_core.links.LinkConfig`), or None: ideal.

    Returns:
        Trajectory with poses (steps + 1, N, 3) and per-step modes, g, V, V-dot.

    Raises:
        SwarmClfError: For invalid inputs.

    """
    poses = validate_poses(poses0).copy()
    law = _law(strategy, params, shield)
    steps = _check_steps(steps)
    links = _check_links(links)
    lead = poses.shape[:-2]
    n = poses.shape[-2]
    channel = None if links is None else Links(links, params, lead, n)
    traj = np.empty((steps + 1,) + poses.shape)
    modes = np.empty((steps,) + lead + (n,), dtype=np.bool_)
    g = np.empty((steps,) + lead + (n,))
    v = np.empty((steps,) + lead)
    v_dot = np.empty((steps,) + lead)
    demoted = np.empty((steps,) + lead + (n,), dtype=np.bool_)
    traj[0] = poses
    for k in range(steps):
        if channel is None:
            res = law(_seen(traj[k], observe), target)
            validate_modes(res.sigma, poses.shape[:-1], name='observed modes')
            applied = res.sigma
        else:
            seen, ready = channel.poses_for_decision(traj[k], observe)
            res = _decide_where_ready(law, seen, ready, target)
            validate_modes(res.sigma, poses.shape[:-1], name='observed modes')
            applied = channel.bits_to_apply(res.sigma, ready)
        modes[k] = applied
        g[k] = res.g
        v[k] = res.v
        v_dot[k] = res.v_dot
        demoted[k] = res.demoted
        traj[k + 1] = step_unchecked(traj[k], applied, params)
    return Trajectory(traj, modes, g, v, v_dot, demoted)


class _Overlaps:
    """The pairs closer than 2 r at the previous recorded step, to count onsets."""

    def __init__(self) -> None:
        #: The pairs as a bool (B, P) array of the dense pairs (N <= DENSE_MAX_N)...
        self.previous: np.ndarray | None = None
        #: ... or as a set of (i, j) per run beyond.
        self.previous_sets: list[set[tuple[int, int]]] | None = None

    def onsets(self, poses: np.ndarray, r: float) -> np.ndarray:
        n = poses.shape[1]
        if n <= mt.DENSE_MAX_N:
            i, j = mt.pair_indices(n)
            d = np.hypot(poses[:, i, 0] - poses[:, j, 0], poses[:, i, 1] - poses[:, j, 1])
            hit = d < 2.0 * r
            new = hit if self.previous is None else hit & ~self.previous
            self.previous = hit
            counts: np.ndarray = new.sum(axis=-1).astype(np.int64)
            return counts
        current = [set(zip(*(a.tolist() for a in mt.close_pairs(p[:, :2], 2.0 * r))))
                   for p in poses]
        before = self.previous_sets or [set() for _ in current]
        self.previous_sets = current
        return np.array([len(c - b) for c, b in zip(current, before)], dtype=np.int64)


def _state_metrics(poses: np.ndarray, params: SwarmParams, names: Sequence[str],
                   delta_star: float, overlaps: _Overlaps) -> dict[str, float | np.ndarray]:
    """State metrics of a batch of true poses (B, N, 3)."""
    out: dict[str, float | np.ndarray] = {}
    if 'delta' in names:
        out['delta'] = mt.dispersion(poses, params.r)
    if 'delta_tilde' in names or 'eta' in names:
        dt = mt.modified_dispersion(poses, params.d_bar)
        if 'delta_tilde' in names:
            out['delta_tilde'] = dt
        if 'eta' in names:
            out['eta'] = mt.eta(dt, delta_star)
    if 'kappa' in names:
        out['kappa'] = mt.kappa(poses, params.r)
    if 'min_distance' in names:
        out['min_distance'] = mt.min_pair_distance(poses)
    if 'collisions' in names:
        out['collisions'] = mt.collision_count(poses, params.r)
    if 'collision_onsets' in names:
        out['collision_onsets'] = overlaps.onsets(poses, params.r)
    return out


def rollout_batch(poses0: np.ndarray, params: SwarmParams, strategy: str | Law,
                  steps: int, *, target: np.ndarray | None = None,
                  observe: Observer | None = None, record_every: int = 0,
                  metrics: Sequence[str] = DEFAULT_BATCH_METRICS,
                  shield: bool | None = None,
                  links: LinkConfig | None = None) -> BatchTrajectory:
    """Simulate B independent runs at once, keeping only the final poses and metrics.

    Args:
        poses0: Initial poses (B, N, 3), m and rad.
        params: Robot parameters.
        strategy: One of strategies.STRATEGIES, or a law f(poses, params, target).
        steps: Number of periods, >= 0.
        target: Target p_o (2,) or (B, 2), m, for the tracking laws.
        observe: Map from true poses (B, N, 3) to what the controller sees, or None.
        record_every: Record `metrics` at steps 0, e, 2e, ... and at `steps` (e > 0);
            0 records nothing.
        metrics: Names from BATCH_METRICS to record.
        shield: The collision shield (see `strategies.decide`; None: its default).
        links: Imperfect links (`swarm_core.links.LinkConfig`; run b uses its seed + b),
            or None: ideal.

    Returns:
        BatchTrajectory.

    Raises:
        SwarmClfError: For invalid inputs or an unknown metric name.

    """
    poses = validate_poses(poses0, batch=True).copy()
    law = _law(strategy, params, shield)
    steps = _check_steps(steps)
    links = _check_links(links)
    if isinstance(record_every, bool) or not isinstance(record_every, (int, np.integer)) \
            or record_every < 0:
        raise SwarmClfError('record_every', record_every, 'an integer >= 0')
    names = tuple(metrics)
    for name in names:
        if name not in BATCH_METRICS:
            raise SwarmClfError('metric', name, 'one of ' + ', '.join(BATCH_METRICS))
    if record_every:
        record = sorted(set(range(0, steps + 1, int(record_every))) | {steps})
    else:
        record = []
    record_set = set(record)
    delta_star = packing.delta_star(poses.shape[1]) if 'eta' in names else float('nan')
    wants_decision = any(name in _DECISION_METRICS for name in names)
    series: dict[str, list[np.ndarray]] = {name: [] for name in names}
    last_modes = np.zeros(poses.shape[:2], dtype=np.bool_)
    wanted = np.zeros(poses.shape[0], dtype=np.int64)
    demoted = np.zeros(poses.shape[0], dtype=np.int64)
    channel = None if links is None else Links(links, params, poses.shape[:1],
                                               poses.shape[1])
    overlaps = _Overlaps()
    for k in range(steps + 1):
        recording = k in record_set
        res = None
        ready: np.ndarray | bool = True
        if k < steps or (recording and wants_decision):
            if channel is None:
                res = law(_seen(poses, observe), target)
            else:
                seen, ready = channel.poses_for_decision(poses, observe)
                res = _decide_where_ready(law, seen, ready, target)
            validate_modes(res.sigma, poses.shape[:-1], name='observed modes')
        if recording:
            values = _state_metrics(poses, params, names, delta_star, overlaps)
            if res is not None:
                values['v'] = np.asarray(res.v, dtype=np.float64)
                values['v_dot'] = np.asarray(res.v_dot, dtype=np.float64)
                values['mode1_fraction'] = np.where(ready, res.sigma.mean(axis=-1), np.nan)
            for name in names:
                series[name].append(np.asarray(values[name]))
        if k < steps and res is not None:
            applied = res.sigma if channel is None else channel.bits_to_apply(res.sigma,
                                                                              ready)
            last_modes = applied
            demoted_now = np.zeros_like(res.sigma) if res.demoted is None else res.demoted
            wanted += (res.sigma | demoted_now).sum(axis=-1)
            demoted += demoted_now.sum(axis=-1)
            poses = step_unchecked(poses, applied, params)
    return BatchTrajectory(
        final_poses=poses,
        final_modes=last_modes,
        record_steps=np.asarray(record, dtype=np.int64),
        metrics={name: (np.stack(vals) if vals else np.empty((0, poses.shape[0])))
                 for name, vals in series.items()},
        wanted=wanted,
        demoted=demoted,
    )
