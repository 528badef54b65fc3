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


"""Robot profiles: named parameter sets of the robot model, and the GRITSbot's facts.

The Robotarium's simulator V2 (robotarium_python_simulator 2.1.0, ``rps.robotarium_abc``)
fixes the GRITSbot's geometry: robot diameter 0.11 m, wheel base (BASE_LENGTH) 0.11 m,
wheel radius 0.016 m, wheel speed limit MAX_LINEAR_VELOCITY / WHEEL_RADIUS = 0.2 / 0.016
= 12.5 rad/s, and a collision disc of diameter 0.135 m centred 0.025 m ahead of the axle
along the heading. It converts a command (v, omega) to wheel speeds with
(v -+ BASE_LENGTH omega / 2) / WHEEL_RADIUS and counts every step whose wheel speed
exceeds the limit. With d_iw = BASE_LENGTH a wheel's rim speed is the model's v_l or
v_r, so the limit is |v_l|, |v_r| <= 0.2 m/s.

Table 1's wheel speeds are 0.2 m/s and its d_iw is 0.105 m: under V2's conversion mode
0 asks for 0.2 * 0.11 / 0.105 / 0.016 = 13.1 rad/s. The ``gritsbot`` profile keeps
Table 1's shape (mode 0 turns on the spot, mode 1 has v_l1 / v_r1 = 0.7) at 95 % of the
limit (0.19 m/s = 11.875 rad/s, leaving room for rounding): omega0 = -3.45 rad/s (Table
1: -3.81), v_t1 = -0.1615 m/s (-0.17), omega1 = -0.518 rad/s (-0.571), R1 = 0.312 m
(0.298). Its shield keeps the collision discs the guide's 15 cm apart, so the axles
0.15 + 2 * 0.025 = 0.20 m (`swarm_core.shield.OffsetCollider`).
"""

from __future__ import annotations

from typing import Any, Mapping

from swarm_core.params import SwarmClfError, SwarmParams
from swarm_core.shield import OffsetCollider

__all__ = ['GRITSBOT', 'GRITSBOT_COLLIDER', 'GUIDE_MIN_DISTANCE', 'MAX_ROBOTS',
           'MAX_WHEEL_VELOCITY', 'PROFILES', 'V2', 'mode_commands', 'profile_collider',
           'profile_params', 'v2_wheel_speeds', 'wheel_limit_excess']

#: The constants of V2's ARobotarium (rps/robotarium_abc.py, version 2.1.0).
V2: Mapping[str, Any] = {
    'TIME_STEP': 0.033, 'MAX_LINEAR_VELOCITY': 0.2, 'ROBOT_DIAMETER': 0.11,
    'WHEEL_RADIUS': 0.016, 'BASE_LENGTH': 0.11, 'COLLISION_DIAMETER': 0.135,
    'COLLISION_OFFSET': 0.025, 'BOUNDARIES': (-1.6, 1.6, -1.0, 1.0)}

#: V2's wheel speed limit [rad/s]: MAX_LINEAR_VELOCITY / WHEEL_RADIUS = 12.5.
MAX_WHEEL_VELOCITY = V2['MAX_LINEAR_VELOCITY'] / V2['WHEEL_RADIUS']

#: The Robotarium guide's recommended minimum distance between robots [m].
GUIDE_MIN_DISTANCE = 0.15

#: The most robots the Robotarium testbed takes (its guide).
MAX_ROBOTS = 20

#: The GRITSbot's collision disc as V2 checks it, kept the guide's 15 cm apart.
GRITSBOT_COLLIDER = OffsetCollider(offset=V2['COLLISION_OFFSET'],
                                   diameter=V2['COLLISION_DIAMETER'],
                                   clearance=GUIDE_MIN_DISTANCE)

#: The GRITSbot profile (module docstring): SwarmParams fields.
GRITSBOT: Mapping[str, Any] = {
    'r': 0.5 * V2['ROBOT_DIAMETER'], 'd_iw': V2['BASE_LENGTH'],
    'v_r0': -0.19, 'v_l0': 0.19, 'v_r1': -0.19, 'v_l1': -0.133,
    'T': V2['TIME_STEP'], 'd_safe': GRITSBOT_COLLIDER.axle_distance}

#: Robot profiles by name: SwarmParams fields ('table1': the paper's Table 1).
PROFILES: Mapping[str, Mapping[str, Any]] = {'table1': {}, 'gritsbot': GRITSBOT}

_COLLIDERS: Mapping[str, OffsetCollider | None] = {'table1': None,
                                                   'gritsbot': GRITSBOT_COLLIDER}


def _known(name: str) -> str:
    if name not in PROFILES:
        raise SwarmClfError('robot profile', name, 'one of ' + ', '.join(PROFILES))
    return name


def profile_params(name: str, **overrides: Any) -> SwarmParams:
    """Return the parameters of a profile, with some fields changed.

    Args:
        name: A key of `PROFILES`.
        **overrides: SwarmParams fields that replace the profile's (e.g. integrator).

    Returns:
        The validated parameter set.

    Raises:
        SwarmClfError: For an unknown profile or an invalid value.

    """
    return SwarmParams.from_dict({**PROFILES[_known(name)], **overrides})


def profile_collider(name: str) -> OffsetCollider | None:
    """Return a profile's collision disc (None: the axle centre, Table 1)."""
    return _COLLIDERS[_known(name)]


def mode_commands(params: SwarmParams) -> tuple[tuple[float, float], tuple[float, float]]:
    """Return each mode's unicycle command (v, omega) [m/s, rad/s], mode 0 then mode 1."""
    return (params.v_t0, params.omega0), (params.v_t1, params.omega1)


def v2_wheel_speeds(v: float, omega: float) -> tuple[float, float]:
    """Return V2's wheel speeds (left, right) [rad/s] of a command, as its _uni_to_diff."""
    r, base = V2['WHEEL_RADIUS'], V2['BASE_LENGTH']
    return ((2.0 * v - base * omega) / (2.0 * r), (2.0 * v + base * omega) / (2.0 * r))


def wheel_limit_excess(params: SwarmParams) -> float:
    """Return the largest wheel speed of the two modes under V2 less its limit [rad/s].

    Negative or zero: both modes' commands are within V2's actuator limit.
    """
    return max(abs(w) for command in mode_commands(params)
               for w in v2_wheel_speeds(*command)) - MAX_WHEEL_VELOCITY
