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


"""The Robotarium's side of the robot profiles: its simulator V2's facts and limits.

The profiles themselves (the robot model, pure data) are `swarm_core.profiles`; this
module re-exports them and adds what only the Robotarium knows. Its simulator V2
(robotarium_python_simulator 2.1.0, ``rps.robotarium_abc``) converts a command
(v, omega) to wheel speeds with (v -+ BASE_LENGTH omega / 2) / WHEEL_RADIUS and counts
every step whose wheel speed exceeds MAX_LINEAR_VELOCITY / WHEEL_RADIUS = 12.5 rad/s;
its guide recommends 15 cm between robots and takes at most 20 robots. `V2` is
transcribed from V2's source; test_profiles checks that swarm_core's GRITSbot is it.
"""

from __future__ import annotations

from typing import Any, Mapping

from swarm_core.params import SwarmParams
from swarm_core.profiles import (GRITSBOT, GRITSBOT_CLEARANCE, GRITSBOT_COLLIDER,
                                 GRITSBOT_MODEL, profile_collider, profile_params, PROFILES)

__all__ = ['GRITSBOT', 'GRITSBOT_COLLIDER', 'GRITSBOT_MODEL', 'GUIDE_MIN_DISTANCE',
           'MAX_ROBOTS', 'MAX_WHEEL_VELOCITY', 'PROFILES', 'V2', 'mode_commands',
           'profile_collider', 'profile_params', 'v2_wheel_speeds', 'wheel_limit_excess']

#: The constants of V2's ARobotarium (rps/robotarium_abc.py, version 2.1.0).
V2: Mapping[str, Any] = {
    'TIME_STEP': 0.033, 'MAX_LINEAR_VELOCITY': 0.2, 'ROBOT_DIAMETER': 0.11,
    'WHEEL_RADIUS': 0.016, 'BASE_LENGTH': 0.11, 'COLLISION_DIAMETER': 0.135,
    'COLLISION_OFFSET': 0.025, 'BOUNDARIES': (-1.6, 1.6, -1.0, 1.0)}

#: V2's wheel speed limit [rad/s]: MAX_LINEAR_VELOCITY / WHEEL_RADIUS = 12.5.
MAX_WHEEL_VELOCITY = V2['MAX_LINEAR_VELOCITY'] / V2['WHEEL_RADIUS']

#: The Robotarium guide's recommended minimum distance between robots [m] (the
#: gritsbot profile's clearance).
GUIDE_MIN_DISTANCE = GRITSBOT_CLEARANCE

#: The most robots the Robotarium testbed takes (its guide).
MAX_ROBOTS = 20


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
