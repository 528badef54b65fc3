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
x_{k+1}: the error a controller that trusts its measurements makes over one period. With
`compensate`, the measured pose is first brought forward through the modes applied in the
L periods since (`swarm_core.latency.PlantLatency`, the prediction of a controller that
knows its own bits), then one more period with the period's mode: the error of the
controller's plant_latency.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from swarm_core.dynamics import step
from swarm_core.geometry import wrap_angle
from swarm_core.latency import PlantLatency
from swarm_core.params import SwarmParams
from swarm_mujoco.model import MujocoSwarm, Physics

__all__ = ['MODEL_HEADING_ERROR', 'MODEL_POSITION_ERROR', 'declared_pose_error', 'mismatch',
           'period_errors']

#: The largest position error of one period of physics against the kinematic model at
#: the default constants (`Physics()`) and Table 1, without latency or noise [m]: 4.32 mm
#: measured at seed 4 (docs/mujoco.md, mode 0 after a switch), 4.47 mm over seeds 0 to 9,
#: rounded up to 4.6 mm. Not a bound for other constants: measure those with
#: `period_errors`.
MODEL_POSITION_ERROR = 0.0046

#: The largest heading error of one period of physics against the kinematic model, at the
#: same constants [rad]: 82.3 mrad measured (`period_errors`, 300 periods, seeds 0 to 9,
#: after a switch), rounded up to 90 mrad. Only the compensated bound takes it: a heading error
#: turns the chords of the periods predicted after it.
MODEL_HEADING_ERROR = 0.09


def period_errors(params: SwarmParams, phys: Physics | None = None, *, periods: int = 300,
                  robots: int = 4, p_switch: float = 0.3, seed: int = 0, latency: int = 0,
                  noise_xy: float = 0.0, noise_theta: float = 0.0,
                  compensate: bool = False) -> dict[str, np.ndarray]:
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
        compensate: Bring the measured pose forward through the modes of the `latency`
            periods since it (fewer at the start, where the robots stood still) before
            the period's step.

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
    sent = PlantLatency(params, latency if compensate else 0, robots)
    for k in range(periods):
        new_modes = modes ^ (rng.random(robots) < p_switch) if k else modes
        switched[k] = (new_modes != modes) if k else True
        modes = new_modes
        measured = history[0] + rng.uniform(-1.0, 1.0, poses.shape) * bound
        predicted = step(sent.predict(measured), modes, params)
        poses = swarm.apply(modes)
        sent.record(modes)
        history = history[1:] + [poses]
        out['position'][k] = np.hypot(*(poses[:, :2] - predicted[:, :2]).T)
        out['heading'][k] = np.abs(wrap_angle(poses[:, 2] - predicted[:, 2]))
        mode_log[k] = modes
    return {**out, 'mode': mode_log, 'switched': switched}


def declared_pose_error(params: SwarmParams, latency: int = 0, noise_xy: float = 0.0,
                        noise_theta: float = 0.0,
                        model_error: float = MODEL_POSITION_ERROR, *,
                        compensated: bool = False,
                        model_heading_error: float = MODEL_HEADING_ERROR) -> float:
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

    With the default constants, a latency of 1 period and no noise it is 10.9 mm
    (measured: 10.1 mm max), with 2 mm and 10 mrad of noise and no latency 7.5 mm
    (measured 6.5 mm).

    `compensated`: the controller brings the measured pose forward through the bits of the
    `latency` periods since (its plant_latency), so the prediction is `latency` + 1 periods
    of the model from the measured pose, and the errors of those periods add up:

    - `model_error` per period, (latency + 1) times;
    - each period's heading error turns the chords of the periods after it: the model's
      heading error, up to `model_heading_error` per period, enters period i (0 to
      latency) as i model_heading_error, turning its chord (at most v_max T) by as much:
      latency (latency + 1) / 2 model_heading_error v_max T;
    - noise: sqrt(2) noise_xy off the centre, and noise_theta turns every one of the
      latency + 1 chords: (latency + 1) noise_theta v_max T.

    Without latency it equals the uncompensated bound; with it, latency v_max T of
    unmodelled motion becomes latency model errors (with the default constants, 9.7 mm
    instead of 10.9 mm at 1 period, measured 6.2 mm; 15.3 mm instead of 17.2 mm at 2,
    measured 7.1 mm: a worst case, reached only if every period's error points the same
    way).

    Args:
        params: The robot model (its wheel speeds and T).
        latency: Periods by which the poses are late (pose_latency).
        noise_xy: Bound of the uniform noise on x and y [m] (pose_noise_xy).
        noise_theta: Bound of the uniform noise on theta [rad] (pose_noise_theta).
        model_error: The physics' own error per period [m] (default: measured at the
            default constants).
        compensated: The bound for poses brought forward through the bits sent (above).
        model_heading_error: The physics' own heading error per period [rad] (only with
            `compensated`; default: measured at the default constants).

    Returns:
        The bound [m]. It holds only for errors within these bounds: not for unbounded
        noise, a latency beyond `latency`, contacts or constants other than those the
        model error was measured at.

    """
    v_max = max(abs(params.v_t0), abs(params.v_t1))
    w_max = max(abs(params.omega0), abs(params.omega1))
    chord = v_max * params.T
    if compensated:
        periods = latency + 1
        turned = 0.5 * latency * periods * model_heading_error * chord
        noise = np.sqrt(2.0) * noise_xy + periods * noise_theta * chord
        return float(periods * model_error + turned + noise)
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
