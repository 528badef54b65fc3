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

"""One Table 2 run on the physics (or the kinematic) plant, in process: its record.

Pure (MuJoCo, NumPy and the core; no rclpy, no ROS graph). The loop of the lockstep
graph, with the pure core law in place of the controller node and `MujocoSwarm` in place
of mujoco_plant: at each step k the controller sees the poses as the motion capture
gives them (`swarm_mujoco.mocap.Mocap`: `latency` periods late, uniform noise) and as a
PoseStamped carries them (`swarm_core.geometry.transmit_poses`, theta through a
quaternion), decides with `swarm_core.strategies.decide`, and the plant holds the bits
over one period. The 'kinematic' plant is the core's own `swarm_core.dynamics.step` with
the same motion capture: the reference the physics is compared with.

The shield: 'off' (the paper's exact law, ``decide(..., shield=False)``), 'ideal' (the
default exact shield, margin 0) or 'robust' (margin `mismatch.declared_pose_error` of the
latency and noise). With `compensate` the poses are first brought forward through the
bits already sent, as controller_node's plant_latency does (`swarm_core.latency.
PlantLatency`: before `latency` periods have passed, from the initial poses, at which the
robots stood still), and the robust margin is the compensated bound where
`declared_pose_error` has one.

Start: `swarm_core.initial.random_poses(N, seed=seed, width=3.2, height=2.0)`, as the
simulator and mujoco_plant draw it. The run's metrics are `swarm_core.metrics`' of the
true poses at every step 0..K (K = round(duration / T)), counted as swarm_analyze counts
them (`swarm_analysis.summary`): final kappa, delta, delta~, eta; the first time kappa =
1; the least centre distance over the run; distance collisions as events (a pair
starting to be closer than 2 r; an overlap at step 0 counts). The physics adds its body
contacts (`MujocoSwarm.contacts`).
"""

from __future__ import annotations

import inspect
import math
import time
from typing import Any, NamedTuple

import numpy as np
from swarm_core import metrics as mt
from swarm_core.dynamics import step
from swarm_core.geometry import transmit_poses
from swarm_core.initial import random_poses
from swarm_core.latency import PlantLatency
from swarm_core.params import SwarmClfError, SwarmParams
from swarm_core.strategies import decide, get_strategy
from swarm_mujoco.mismatch import declared_pose_error
from swarm_mujoco.mocap import Mocap
from swarm_mujoco.model import MujocoSwarm, Physics

__all__ = ['ARENA', 'NOISE_THETA_PER_XY', 'PLANTS', 'RunResult', 'SHIELDS', 'label',
           'physics_run', 'robust_margin', 'simulate']

#: Shield settings of a run.
SHIELDS = ('off', 'ideal', 'robust')

#: Plants of a run.
PLANTS = ('mujoco', 'kinematic')

#: The initial-position rectangle of Table 2 (the Robotarium arena) [m].
ARENA = (3.2, 2.0)

#: Default heading noise bound per metre of position noise bound [rad/m]: 2 mm and
#: 10 mrad, a motion-capture system's order (as `swarm_mujoco.bench` measures it).
NOISE_THETA_PER_XY = 5.0

#: kappa at or above this is kappa = 1 (swarm_analysis.analysis's threshold).
KAPPA_ONE = 1.0 - 1e-12


class RunResult(NamedTuple):
    """A run: its record (`physics_run`) and its true poses (K + 1, N, 3)."""

    record: dict[str, Any]
    poses: np.ndarray


def label(strategy: str, shield: str, compensate: bool = False) -> str:
    """Return a run's strategy label: clf_ca, clf_ca_robust, clf_ca_unshielded, sa, ...

    An unshielded strategy (sa) keeps its name whatever the shield; '+comp' marks
    compensated runs.
    """
    name = strategy
    if get_strategy(strategy).shielded and shield != 'ideal':
        name += {'off': '_unshielded', 'robust': '_robust'}[shield]
    return name + ('+comp' if compensate else '')


def robust_margin(params: SwarmParams, latency: int, noise_xy: float, noise_theta: float,
                  compensated: bool = False) -> tuple[float, bool]:
    """Return the robust shield's margin [m] and whether it is the compensated bound.

    The compensated bound (`declared_pose_error(..., compensated=True)`) is used where
    asked and where `declared_pose_error` has that keyword; else the uncompensated one.
    """
    if compensated and 'compensated' in inspect.signature(declared_pose_error).parameters:
        return float(declared_pose_error(params, latency, noise_xy, noise_theta,
                                         compensated=True)), True
    return float(declared_pose_error(params, latency, noise_xy, noise_theta)), False


def simulate(num_robots: int, seed: int, strategy: str = 'clf_ca', shield: str = 'ideal',
             latency: int = 0, noise_xy: float = 0.0, noise_theta: float | None = None,
             duration: float = 40.0, params: SwarmParams | None = None,
             phys: Physics | None = None, plant: str = 'mujoco',
             compensate: bool = False, transmit: bool = True) -> RunResult:
    """Run one closed loop; return its record and its true poses.

    Args:
        num_robots: N, >= 2.
        seed: Seed of the initial poses (and, stream 1, of the noise).
        strategy: One of swarm_core.strategies.STRATEGIES (no target).
        shield: 'off', 'ideal' or 'robust' (a shielded strategy only).
        latency: Periods by which the measured poses are late.
        noise_xy: Bound of the uniform noise on x and y [m].
        noise_theta: Bound on theta [rad]; None: NOISE_THETA_PER_XY * noise_xy.
        duration: Run time [s]; K = round(duration / T) periods.
        params: The robot model (default Table 1, `SwarmParams()`).
        phys: The physical constants (default `Physics()`); 'mujoco' only.
        plant: 'mujoco' (`MujocoSwarm`) or 'kinematic' (`swarm_core.dynamics.step`).
        compensate: Bring the poses forward through the bits already sent.
        transmit: Let the law see the poses as a PoseStamped carries them.

    Returns:
        The record (see `physics_run`) and the true poses (K + 1, N, 3).

    Raises:
        SwarmClfError: For an unknown plant or shield, or a robust (or off) shield on a
            strategy without one.

    """
    params = SwarmParams() if params is None else params
    if plant not in PLANTS:
        raise SwarmClfError('plant', plant, 'one of ' + ', '.join(PLANTS))
    if shield not in SHIELDS:
        raise SwarmClfError('shield', shield, 'one of ' + ', '.join(SHIELDS))
    record_ = get_strategy(strategy)
    if shield == 'robust' and not record_.shielded:
        raise SwarmClfError('shield', shield, f'ideal or off for {strategy!r} (no shield)')
    noise_theta = NOISE_THETA_PER_XY * noise_xy if noise_theta is None else noise_theta
    margin, margin_compensated = 0.0, False
    if shield == 'robust':
        margin, margin_compensated = robust_margin(params, latency, noise_xy, noise_theta,
                                                   compensate)
    flag = False if shield == 'off' else None
    steps = int(round(duration / params.T))
    wall = time.perf_counter()
    start = random_poses(num_robots, seed=seed, width=ARENA[0], height=ARENA[1],
                         params=params)
    swarm = MujocoSwarm(start, params, phys) if plant == 'mujoco' else None
    true = swarm.poses if swarm is not None else start
    mocap = Mocap(latency, noise_xy, noise_theta, seed)
    measured = mocap.start(true)
    # controller_node's plant_latency: the late poses brought forward through the bits
    # sent (before `latency` periods have passed: from the initial poses, through those
    # sent so far).
    brought = PlantLatency(params, latency, num_robots) if compensate else None
    traj = np.empty((steps + 1, num_robots, 3))
    traj[0] = true
    wanted = demoted = 0
    for k in range(steps):
        seen = transmit_poses(measured) if transmit else measured
        if brought is not None:
            seen = brought.predict(seen)
        result = decide(strategy, seen, params, shield=flag, shield_margin=margin)
        bits = np.asarray(result.sigma, dtype=bool)
        now_demoted = 0 if result.demoted is None else int(np.sum(result.demoted))
        wanted += int(bits.sum()) + now_demoted
        demoted += now_demoted
        if brought is not None:
            brought.record(bits)
        true = swarm.apply(bits) if swarm is not None else step(true, bits, params)
        traj[k + 1] = true
        measured = mocap.measure(true)
    r = params.r
    kappas = np.asarray(mt.kappa(traj, r))
    hits = np.nonzero(kappas >= KAPPA_ONE)[0]
    final = mt.compute_metrics(traj[-1], params)
    closest = float(np.min(mt.min_pair_distance(traj)))
    events, event_steps = mt.collision_events(traj, r)
    contacts = swarm.contacts if swarm is not None else None
    record: dict[str, Any] = {
        'strategy': label(strategy, shield, compensate), 'law': strategy, 'shield': shield,
        'shield_margin': margin, 'margin_compensated': margin_compensated,
        'compensate': bool(compensate), 'plant': plant, 'num_robots': int(num_robots),
        'seed': int(seed), 'latency': int(latency), 'noise_xy': float(noise_xy),
        'noise_theta': float(noise_theta), 'steps': steps + 1, 'duration': steps * params.T,
        'kappa': float(final.kappa), 'delta': float(final.delta),
        'delta_tilde': float(final.delta_tilde), 'eta': float(final.eta),
        'delta_star': float(final.delta_star),
        'time_to_kappa1': float(hits[0] * params.T) if hits.size else None,
        'min_distance': closest, 'min_distance_over_r': closest / r,
        'collisions': events, 'collision_steps': event_steps,
        'contacts': contacts.count if contacts is not None else None,
        'contact_steps': contacts.steps if contacts is not None else None,
        'contact_first_time': contacts.first_time if contacts is not None else None,
        'contact_pairs': len(contacts.pairs) if contacts is not None else None,
        'wanted': wanted, 'demoted': demoted,
        'wall_s': time.perf_counter() - wall,
    }
    return RunResult(record, traj)


def physics_run(num_robots: int, seed: int, strategy: str = 'clf_ca',
                shield: str = 'ideal', latency: int = 0, noise_xy: float = 0.0,
                noise_theta: float | None = None, duration: float = 40.0,
                params: SwarmParams | None = None, phys: Physics | None = None,
                plant: str = 'mujoco', compensate: bool = False) -> dict[str, Any]:
    """Run one Table 2 run on a plant; return its record (JSON-ready).

    Arguments as `simulate`'s. The record: 'strategy' (the label, `label`), 'law',
    'shield', 'shield_margin' [m], 'margin_compensated', 'compensate', 'plant',
    'num_robots', 'seed', 'latency' [periods], 'noise_xy' [m], 'noise_theta' [rad],
    'steps' (samples K + 1), 'duration' (K T) [s], the final 'kappa', 'delta',
    'delta_tilde', 'eta' [%], 'delta_star', 'time_to_kappa1' [s] (None if never),
    'min_distance' [m] and 'min_distance_over_r' (over the run), 'collisions' (events of
    a pair closer than 2 r) and 'collision_steps', the physics' 'contacts' (onsets),
    'contact_steps' (physics steps), 'contact_first_time' [s] and 'contact_pairs' (None
    on the kinematic plant), 'wanted' (mode-1 decisions of the law) and 'demoted' (of
    those, the ones the shield turned to mode 0), 'wall_s' [s].
    """
    record = simulate(num_robots, seed, strategy, shield, latency, noise_xy, noise_theta,
                      duration, params, phys, plant, compensate).record
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in record.items()}
