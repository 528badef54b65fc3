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

"""The model mismatch: one period of physics against the kinematic model's prediction.

Pure. Robots far apart (no contacts) are driven by random modes; at each period the
physics' displacement from its pose x_k is compared with the core's `step` from the same
x_k under the same mode. The errors are grouped by the mode held over the period, and by
whether it differs from the period before (a switch, where the wheels must change speed
and the physics lags the model most).

With latency L and noise, the prediction starts from the pose as measured (the physics'
pose L periods before x_k, plus uniform noise) and is compared with the physics' pose
x_{k+1}: the error a controller that trusts its measurements makes over one period.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from swarm_core.dynamics import step
from swarm_core.geometry import wrap_angle
from swarm_core.params import SwarmParams
from swarm_mujoco.model import MujocoSwarm, Physics

__all__ = ['MODEL_POSITION_ERROR', 'declared_pose_error', 'mismatch', 'period_errors']

#: The largest position error of one period of physics against the kinematic model at
#: the default constants (`Physics()`) and Table 1, without latency or noise [m]: 4.32 mm
#: measured (docs/mujoco.md, mode 0 after a switch), rounded up to 4.4 mm. Not a bound for
#: other constants: measure those with `period_errors`.
MODEL_POSITION_ERROR = 0.0044


def period_errors(params: SwarmParams, phys: Physics | None = None, *, periods: int = 300,
                  robots: int = 4, p_switch: float = 0.3, seed: int = 0, latency: int = 0,
                  noise_xy: float = 0.0, noise_theta: float = 0.0) -> dict[str, np.ndarray]:
    """Drive `robots` robots, 2 m apart, by random modes; return per-period errors.

    Args:
        params: The robot model (its wheel speeds and T).
        phys: The physical constants (default `Physics()`).
        periods: Periods to run.
        robots: Robots, each on its own (no contacts).
        p_switch: Probability that a robot's mode changes at a period.
        seed: Seed of the modes, initial headings and noise.
        latency: Periods by which the measured pose is late.
        noise_xy: Bound of the uniform noise on the measured x and y [m].
        noise_theta: Bound of the uniform noise on the measured theta [rad].

    Returns:
        'position' [m] and 'heading' [rad] errors, 'mode' (bool) and 'switched' (bool,
        the mode differs from the period before; the first period counts as a switch from
        rest), each of shape (periods, robots).

    """
    rng = np.random.default_rng(seed)
    start = np.column_stack([2.0 * np.arange(robots), np.zeros(robots),
                             rng.uniform(-np.pi, np.pi, robots)])
    swarm = MujocoSwarm(start, params, phys)
    poses = swarm.poses
    modes = rng.random(robots) < 0.5
    out = {name: np.empty((periods, robots)) for name in ('position', 'heading')}
    mode_log = np.empty((periods, robots), dtype=bool)
    switched = np.empty((periods, robots), dtype=bool)
    history = [poses] * (latency + 1)
    bound = np.array([noise_xy, noise_xy, noise_theta])
    for k in range(periods):
        new_modes = modes ^ (rng.random(robots) < p_switch) if k else modes
        switched[k] = (new_modes != modes) if k else True
        modes = new_modes
        measured = history[0] + rng.uniform(-1.0, 1.0, poses.shape) * bound
        predicted = step(measured, modes, params)
        poses = swarm.apply(modes)
        history = history[1:] + [poses]
        out['position'][k] = np.hypot(*(poses[:, :2] - predicted[:, :2]).T)
        out['heading'][k] = np.abs(wrap_angle(poses[:, 2] - predicted[:, 2]))
        mode_log[k] = modes
    return {**out, 'mode': mode_log, 'switched': switched}


def declared_pose_error(params: SwarmParams, latency: int = 0, noise_xy: float = 0.0,
                        noise_theta: float = 0.0,
                        model_error: float = MODEL_POSITION_ERROR) -> float:
    """Return mujoco_plant's declared bound on each robot's position error per period [m].

    The bound a robust shield takes (`swarm_core.shield.shield`'s margin, the controller's
    shield_margin): how far a robot's true centre may be from the kinematic model's path
    over one period from the pose as measured. The sum of:

    - `model_error`: the physics against the model from the true pose;
    - latency: the measured pose is `latency` periods old, so the centre has moved up to
      latency T v_max since (v_max the largest centre speed of the two modes), and its
      heading has turned up to latency T omega_max, which turns the period's chord
      (at most v_max T long) by as much: latency T omega_max v_max T;
    - noise: uniform on x and y within noise_xy each, so sqrt(2) noise_xy off the
      centre, and on theta within noise_theta, which turns the chord by as much:
      noise_theta v_max T.

    With the default constants, a latency of 1 period and no noise it is 10.7 mm
    (measured: 9.9 mm max), with 2 mm of noise and no latency 7.2 mm (measured 6.5 mm).

    Args:
        params: The robot model (its wheel speeds and T).
        latency: Periods by which the poses are late (pose_latency).
        noise_xy: Bound of the uniform noise on x and y [m] (pose_noise_xy).
        noise_theta: Bound of the uniform noise on theta [rad] (pose_noise_theta).
        model_error: The physics' own error per period [m] (default: measured at the
            default constants).

    Returns:
        The bound [m]. It holds only for errors within these bounds: not for unbounded
        noise, a latency beyond `latency`, contacts or constants other than those the
        model error was measured at.

    """
    v_max = max(abs(params.v_t0), abs(params.v_t1))
    w_max = max(abs(params.omega0), abs(params.omega1))
    chord = v_max * params.T
    late = latency * params.T * (v_max + w_max * chord)
    noise = np.sqrt(2.0) * noise_xy + noise_theta * chord
    return float(model_error + late + noise)


def _stats(values: np.ndarray) -> dict[str, float]:
    if values.size == 0:
        return {'mean': float('nan'), 'p99': float('nan'), 'max': float('nan'), 'n': 0}
    return {'mean': float(values.mean()), 'p99': float(np.percentile(values, 99)),
            'max': float(values.max()), 'n': int(values.size)}


def mismatch(errors: dict[str, np.ndarray]) -> dict[str, Any]:
    """Return mean, p99 and max of the errors of `period_errors`, by mode and by switch.

    Keys 'mode0', 'mode1' (every period in that mode), 'mode0_held', 'mode1_held'
    (periods without a switch), 'all'; each {'position': stats, 'heading': stats}.
    """
    groups = {'all': np.ones_like(errors['mode'])}
    for m in (0, 1):
        held = errors['mode'] == bool(m)
        groups[f'mode{m}'] = held
        groups[f'mode{m}_held'] = held & ~errors['switched']
    return {name: {kind: _stats(errors[kind][mask]) for kind in ('position', 'heading')}
            for name, mask in groups.items()}
