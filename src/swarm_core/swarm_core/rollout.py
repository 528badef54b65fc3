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

Deterministic: the same inputs give the same trajectory, bit for bit. Each run of
`rollout_batch` equals `rollout` of that run alone, bit for bit, as every law reduces
each robot's row on its own.
"""

from __future__ import annotations

from typing import Callable, NamedTuple, Sequence

import numpy as np
from swarm_core import metrics as mt
from swarm_core.dynamics import step_unchecked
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

#: Per-step quantities `rollout_batch` can record. State metrics (of the true poses_k):
#: 'delta', 'delta_tilde', 'eta', 'kappa', 'min_distance', 'collisions'; decision
#: metrics (of the law at poses_k as observed): 'v', 'v_dot', 'mode1_fraction'.
BATCH_METRICS = ('delta', 'delta_tilde', 'eta', 'kappa', 'min_distance', 'collisions',
                 'v', 'v_dot', 'mode1_fraction')

#: What `rollout_batch` records when `metrics` is not given.
DEFAULT_BATCH_METRICS = ('delta', 'delta_tilde', 'kappa', 'min_distance', 'collisions')

_DECISION_METRICS = ('v', 'v_dot', 'mode1_fraction')


class Trajectory(NamedTuple):
    """A full closed-loop trajectory.

    Attributes:
        poses: float64 (steps + 1, N, 3) true poses (or (steps + 1, B, N, 3)).
        modes: bool (steps, N): sigma_k applied from poses_k to poses_{k+1}.
        g: float64 (steps, N): the law's coefficients at step k (NaN for 'sa').
        v: float64 (steps,): V at the observed poses_k (NaN for 'sa').
        v_dot: float64 (steps,): V-dot of sigma_k (NaN for 'sa').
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


def rollout(poses0: np.ndarray, params: SwarmParams, strategy: str, steps: int, *,
            target: np.ndarray | None = None, observe: Observer | None = None,
            shield: bool | None = None) -> Trajectory:
    """Simulate `steps` periods of the closed loop and keep everything.

    Args:
        poses0: Initial poses (N, 3) (or a batch (B, N, 3)), m and rad.
        params: Robot parameters (T, integrator, ...).
        strategy: One of strategies.STRATEGIES.
        steps: Number of periods, >= 0 (duration = steps * T).
        target: Target p_o (2,), m, for the tracking laws.
        observe: Map from the true poses to what the controller sees, or None.
        shield: The collision shield (see `strategies.decide`; None: its default).

    Returns:
        Trajectory with poses (steps + 1, N, 3) and per-step modes, g, V, V-dot.

    Raises:
        SwarmClfError: For invalid inputs.

    """
    poses = validate_poses(poses0).copy()
    strategy = validate_strategy(strategy)
    steps = _check_steps(steps)
    lead = poses.shape[:-2]
    n = poses.shape[-2]
    traj = np.empty((steps + 1,) + poses.shape)
    modes = np.empty((steps,) + lead + (n,), dtype=np.bool_)
    g = np.empty((steps,) + lead + (n,))
    v = np.empty((steps,) + lead)
    v_dot = np.empty((steps,) + lead)
    demoted = np.empty((steps,) + lead + (n,), dtype=np.bool_)
    traj[0] = poses
    for k in range(steps):
        res = decide(strategy, _seen(traj[k], observe), params, target, shield=shield)
        validate_modes(res.sigma, poses.shape[:-1], name='observed modes')
        modes[k] = res.sigma
        g[k] = res.g
        v[k] = res.v
        v_dot[k] = res.v_dot
        demoted[k] = res.demoted
        traj[k + 1] = step_unchecked(traj[k], res.sigma, params)
    return Trajectory(traj, modes, g, v, v_dot, demoted)


def _state_metrics(poses: np.ndarray, params: SwarmParams, names: Sequence[str],
                   delta_star: float) -> dict[str, np.ndarray]:
    """State metrics of a batch of true poses (B, N, 3)."""
    out: dict[str, np.ndarray] = {}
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
    return out


def rollout_batch(poses0: np.ndarray, params: SwarmParams, strategy: str, steps: int, *,
                  target: np.ndarray | None = None, observe: Observer | None = None,
                  record_every: int = 0,
                  metrics: Sequence[str] = DEFAULT_BATCH_METRICS,
                  shield: bool | None = None) -> BatchTrajectory:
    """Simulate B independent runs at once, keeping only the final poses and metrics.

    Args:
        poses0: Initial poses (B, N, 3), m and rad.
        params: Robot parameters.
        strategy: One of strategies.STRATEGIES.
        steps: Number of periods, >= 0.
        target: Target p_o (2,) or (B, 2), m, for the tracking laws.
        observe: Map from true poses (B, N, 3) to what the controller sees, or None.
        record_every: Record `metrics` at steps 0, e, 2e, ... and at `steps` (e > 0);
            0 records nothing.
        metrics: Names from BATCH_METRICS to record.
        shield: The collision shield (see `strategies.decide`; None: its default).

    Returns:
        BatchTrajectory.

    Raises:
        SwarmClfError: For invalid inputs or an unknown metric name.

    """
    poses = validate_poses(poses0, batch=True).copy()
    strategy = validate_strategy(strategy)
    steps = _check_steps(steps)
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
    delta_star = mt.delta_star(poses.shape[1]) if 'eta' in names else float('nan')
    wants_decision = any(name in _DECISION_METRICS for name in names)
    series: dict[str, list[np.ndarray]] = {name: [] for name in names}
    last_modes = np.zeros(poses.shape[:2], dtype=np.bool_)
    wanted = np.zeros(poses.shape[0], dtype=np.int64)
    demoted = np.zeros(poses.shape[0], dtype=np.int64)
    for k in range(steps + 1):
        recording = k in record_set
        res = None
        if k < steps or (recording and wants_decision):
            res = decide(strategy, _seen(poses, observe), params, target, shield=shield)
            validate_modes(res.sigma, poses.shape[:-1], name='observed modes')
        if recording:
            values = _state_metrics(poses, params, names, delta_star)
            if res is not None:
                values['v'] = np.asarray(res.v, dtype=np.float64)
                values['v_dot'] = np.asarray(res.v_dot, dtype=np.float64)
                values['mode1_fraction'] = res.sigma.mean(axis=-1)
            for name in names:
                series[name].append(np.asarray(values[name]))
        if k < steps and res is not None:
            last_modes = res.sigma
            wanted += (res.sigma | res.demoted).sum(axis=-1)
            demoted += res.demoted.sum(axis=-1)
            poses = step_unchecked(poses, res.sigma, params)
    return BatchTrajectory(
        final_poses=poses,
        final_modes=last_modes,
        record_steps=np.asarray(record, dtype=np.int64),
        metrics={name: (np.stack(vals) if vals else np.empty((0, poses.shape[0])))
                 for name, vals in series.items()},
        wanted=wanted,
        demoted=demoted,
    )
