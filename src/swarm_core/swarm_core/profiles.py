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

"""Robot profiles: named sets of the robot model's parameters, and the GRITSbot's facts.

A profile is data, not code: a set of `SwarmParams` fields over Table 1's. Each has a
parameter file of its own beside swarm.yaml (config/<name>.yaml of swarm_ros, its
``/**`` section holding the `MODEL_FIELDS` of `profile_values`), applied after swarm.yaml
(``--params-file swarm.yaml --params-file <name>.yaml``; the launch argument
``profile:=<name>``, ``swarm_experiment --profile <name>``, `profile_params` for
GraphConfig.params).

The GRITSbot (the Robotarium's robot, as its simulator V2 models it): robot diameter
0.11 m, wheel base 0.11 m, wheel radius 0.016 m, rim speed limit 0.2 m/s, so a wheel
speed limit of 0.2 / 0.016 = 12.5 rad/s, and a collision disc of diameter 0.135 m centred
0.025 m ahead of the axle along the heading. With d_iw equal to the wheel base, a wheel's
rim speed is the model's v_l or v_r, so the limit is |v_l|, |v_r| <= 0.2 m/s.

Table 1's wheel speeds are 0.2 m/s and its d_iw is 0.105 m: on the GRITSbot's wheel base
mode 0 asks for 0.2 * 0.11 / 0.105 / 0.016 = 13.1 rad/s. The ``gritsbot`` profile keeps
Table 1's shape (mode 0 turns on the spot, mode 1 has v_l1 / v_r1 = 0.7) at 95 % of the
limit (0.19 m/s = 11.875 rad/s, leaving room for rounding): omega0 = -3.45 rad/s (Table
1: -3.81), v_t1 = -0.1615 m/s (-0.17), omega1 = -0.518 rad/s (-0.571), R1 = 0.312 m
(0.298). Its shield keeps the collision discs the Robotarium guide's 15 cm apart, so the
axles 0.15 + 2 * 0.025 = 0.20 m (`swarm_core.shield.OffsetCollider`).
"""

from __future__ import annotations

from typing import Any, Mapping, NamedTuple

from swarm_core.params import SwarmClfError, SwarmParams
from swarm_core.shield import OffsetCollider

__all__ = ['GRITSBOT', 'GRITSBOT_CLEARANCE', 'GRITSBOT_COLLIDER', 'GRITSBOT_MODEL',
           'MODEL_FIELDS', 'PROFILE_NAMES', 'PROFILES', 'RobotModel', 'profile_collider',
           'profile_params', 'profile_values']


class RobotModel(NamedTuple):
    """The physical facts of a differential-drive robot, SI units.

    Attributes:
        radius: Body radius, m.
        wheel_base: Distance between the wheels, m.
        wheel_radius: Wheel radius, m.
        max_rim_speed: Largest speed of a wheel's rim, m/s.
        collision_diameter: Diameter of the collision disc, m.
        collision_offset: Distance of the disc's centre ahead of the axle centre, m.

    """

    radius: float
    wheel_base: float
    wheel_radius: float
    max_rim_speed: float
    collision_diameter: float
    collision_offset: float

    @property
    def max_wheel_velocity(self) -> float:
        """Return the wheel speed limit, max_rim_speed / wheel_radius [rad/s]."""
        return self.max_rim_speed / self.wheel_radius


#: The GRITSbot (the constants of the Robotarium simulator V2's ARobotarium).
GRITSBOT_MODEL = RobotModel(radius=0.055, wheel_base=0.11, wheel_radius=0.016,
                            max_rim_speed=0.2, collision_diameter=0.135,
                            collision_offset=0.025)

#: Distance the gritsbot profile's shield keeps between collision discs [m]: the
#: Robotarium guide's recommended minimum distance between robots.
GRITSBOT_CLEARANCE = 0.15

#: The GRITSbot's collision disc, kept `GRITSBOT_CLEARANCE` apart.
GRITSBOT_COLLIDER = OffsetCollider(offset=GRITSBOT_MODEL.collision_offset,
                                   diameter=GRITSBOT_MODEL.collision_diameter,
                                   clearance=GRITSBOT_CLEARANCE)

#: The gritsbot profile (module docstring): SwarmParams fields over Table 1's.
GRITSBOT: Mapping[str, Any] = {
    'r': GRITSBOT_MODEL.radius, 'd_iw': GRITSBOT_MODEL.wheel_base,
    'v_r0': -0.19, 'v_l0': 0.19, 'v_r1': -0.19, 'v_l1': -0.133,
    'T': 0.033, 'd_safe': GRITSBOT_COLLIDER.axle_distance}

#: Robot profiles by name: SwarmParams fields ('table1': the paper's Table 1).
PROFILES: Mapping[str, Mapping[str, Any]] = {'table1': {}, 'gritsbot': GRITSBOT}

#: The profiles' names, the first the default.
PROFILE_NAMES: tuple[str, ...] = tuple(PROFILES)

#: The SwarmParams fields of the robot model: what a profile's parameter file holds.
MODEL_FIELDS = ('r', 'd_iw', 'd_bar', 'd_min', 'v_r0', 'v_l0', 'v_r1', 'v_l1', 'T',
                'd_safe')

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


def profile_values(name: str) -> dict[str, float]:
    """Return the robot model of a profile: its value of each of `MODEL_FIELDS`.

    These are the ``/**`` values of its parameter file (config/<name>.yaml of swarm_ros).

    Raises:
        SwarmClfError: For an unknown profile.

    """
    params = profile_params(name)
    return {field: float(getattr(params, field)) for field in MODEL_FIELDS}


def profile_collider(name: str) -> OffsetCollider | None:
    """Return a profile's collision disc (None: the axle centre, Table 1)."""
    return _COLLIDERS[_known(name)]
