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

"""N differential-drive robots on MuJoCo: their MJCF, and the swarm stepped one period.

Pure (MuJoCo and NumPy, no ROS). Each robot is a free body with

- a disc (a cylinder of radius r, the robot model's, and height `Physics.body_height`),
  the only part of a robot that touches another robot;
- two wheels on hinges about the body's y axis, d_iw apart (the robot model's), of radius
  `Physics.wheel_radius` (touching the floor as a sphere of that radius, at one point,
  as a thin wheel does), each driven by a velocity servo (gain, torque limit, speed
  limit, optional acceleration limit on its set point) and touching the floor with a
  friction that can slip;
- two nearly frictionless casters, a front and a back sphere on the body's x axis.

Friction cones are elliptic: a pyramidal cone's grip depends on the direction of motion in
the world frame, which would make a robot's slip depend on its heading.

Contacts are filtered by bits: the floor (contype 0, conaffinity 1) touches the wheels
and casters (contype 1, conaffinity 0), which touch nothing else, not even another
robot's; the discs (contype 2, conaffinity 2) touch each other only. So two robots touch
exactly when their discs do, the distance-based collision of the kinematic model
(centres closer than 2 r) for upright robots.

Conventions: the body's x axis is its heading, y points to its left; the right wheel is at
y = -d_iw / 2. A wheel turning at w rad/s about +y rolls its centre forwards at
w * wheel_radius, so the modes' wheel speeds (v_r, v_l) [m/s] of the robot model become
set points v / wheel_radius [rad/s]. Poses (x, y, theta) are read from the free joints;
theta is kept continuous (unwrapped) from one period to the next, as the core's dynamics
keep it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
import math
from typing import Any

import mujoco
import numpy as np
from swarm_core.params import SwarmClfError, SwarmParams, validate_poses

__all__ = ['BODY', 'Contacts', 'MujocoSwarm', 'mjcf', 'Physics', 'substeps']

#: Geom name of robot i's disc (its body is 'robot_{i}').
BODY = 'body_{}'

#: Gravity [m/s^2].
GRAVITY = 9.81

#: Wall time of the settling before the first period, with the wheels held [s].
SETTLE_S = 0.2


@dataclass(frozen=True)
class Physics:
    """The physical constants of a robot beyond the robot model's r and d_iw.

    Values marked "guess" are not measured on the paper's robot; they are plausible for a
    small (GRITSbot-like) differential-drive robot.

    Attributes:
        physics_timestep: Largest physics step [s]; a period T is cut into
            ceil(T / physics_timestep) equal steps.
        body_height: Height of the disc [m] (guess).
        body_mass: Mass of the disc with its casters [kg] (guess).
        wheel_radius: Wheel radius [m] (guess: rps's GRITSbot wheel, 0.016 m).
        wheel_width: Wheel width [m] (guess).
        wheel_mass: Mass of one wheel [kg] (guess).
        wheel_friction: Wheel-floor sliding friction coefficient [-] (guess: rubber);
            the wheels slip when the servo asks for more.
        wheel_armature: Rotor inertia reflected at a wheel hinge [kg m^2] (guess; keeps
            the servo stable).
        wheel_damping: Viscous damping of a wheel hinge [N m s/rad] (guess).
        servo_gain: Velocity servo gain kv: torque kv (w_set - w) [N m s/rad] (guess).
        max_torque: Torque limit of a wheel servo [N m] (guess).
        max_wheel_speed: Limit of a wheel's speed set point [rad/s] (guess).
        max_wheel_accel: Limit of the rate of change of a wheel's set point [rad/s^2]
            (0: none, the torque limit alone).
        caster_radius: Radius of the two caster spheres [m] (guess).
        caster_offset: Distance of each caster from the centre, along x [m] (guess).
        caster_friction: Caster-floor friction coefficient [-] (guess: nearly none).
        body_friction: Friction between two robots' discs [-] (guess).

    """

    physics_timestep: float = 0.002
    body_height: float = 0.03
    body_mass: float = 0.25
    wheel_radius: float = 0.016
    wheel_width: float = 0.006
    wheel_mass: float = 0.01
    wheel_friction: float = 0.8
    wheel_armature: float = 1e-5
    wheel_damping: float = 1e-6
    servo_gain: float = 0.02
    max_torque: float = 0.05
    max_wheel_speed: float = 25.0
    max_wheel_accel: float = 0.0
    caster_radius: float = 0.008
    caster_offset: float = 0.035
    caster_friction: float = 0.005
    body_friction: float = 0.3

    def __post_init__(self) -> None:
        """Check every value is finite and positive (the acceleration limit may be 0)."""
        for f in fields(self):
            value = getattr(self, f.name)
            ok = isinstance(value, (int, float)) and not isinstance(value, bool) \
                and math.isfinite(value) and (value >= 0.0 if f.name == 'max_wheel_accel'
                                              else value > 0.0)
            if not ok:
                raise SwarmClfError(f.name, value, '0 <= value < inf' if f.name ==
                                    'max_wheel_accel' else '0 < value < inf')

    def as_dict(self) -> dict[str, float]:
        """Return the constants by name (JSON-serialisable)."""
        return {k: float(v) for k, v in asdict(self).items()}


def substeps(period: float, timestep: float) -> int:
    """Return the number of equal physics steps of at most `timestep` in one `period`."""
    return max(1, math.ceil(period / timestep - 1e-9))


def _cylinder_inertia(mass: float, radius: float, height: float,
                      axis: str) -> tuple[float, float, float]:
    """Principal inertias (ixx, iyy, izz) of a solid cylinder along `axis` [kg m^2]."""
    along = 0.5 * mass * radius ** 2
    across = mass * (3.0 * radius ** 2 + height ** 2) / 12.0
    return (across, along, across) if axis == 'y' else (across, across, along)


def _check_geometry(r: float, d_iw: float, phys: Physics) -> None:
    if phys.caster_offset + phys.caster_radius > r:
        raise SwarmClfError('caster_offset', phys.caster_offset,
                            f'caster_offset + caster_radius <= r = {r} m (casters under '
                            'the disc)')
    if phys.caster_radius > phys.wheel_radius:
        raise SwarmClfError('caster_radius', phys.caster_radius,
                            f'<= wheel_radius = {phys.wheel_radius} m')
    if d_iw / 2.0 <= phys.wheel_width / 2.0:
        raise SwarmClfError('wheel_width', phys.wheel_width, f'< d_iw = {d_iw} m')


def mjcf(n: int, params: SwarmParams, phys: Physics, period: float | None = None) -> str:
    """Return the MJCF of `n` robots (at the origin; `MujocoSwarm` places them).

    Args:
        n: Number of robots, >= 1.
        params: The robot model: its r (disc radius) and d_iw (wheel separation).
        phys: The other constants.
        period: Period the physics step divides (default params.T).

    Raises:
        SwarmClfError: A geometry that does not fit (casters outside the disc, ...).

    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise SwarmClfError('number of robots n', n, 'an integer n >= 1')
    r, d_iw = params.r, params.d_iw
    _check_geometry(r, d_iw, phys)
    dt = (params.T if period is None else period) / substeps(
        params.T if period is None else period, phys.physics_timestep)
    rw, rc = phys.wheel_radius, phys.caster_radius
    # The body frame is on the floor under the centre; the disc floats above the wheels'
    # axles' height so that only wheels and casters touch the floor.
    h = phys.body_height
    body_z = rw + 0.5 * h
    ib = _cylinder_inertia(phys.body_mass, r, h, 'z')
    iw = _cylinder_inertia(phys.wheel_mass, rw, phys.wheel_width, 'y')
    w_max = phys.max_wheel_speed
    lines = [
        '<mujoco model="swarm">',
        '  <compiler angle="radian" autolimits="true"/>',
        f'  <option timestep="{dt!r}" integrator="implicitfast" cone="elliptic" '
        f'gravity="0 0 {-GRAVITY!r}"/>',
        '  <default>',
        '    <geom solref="0.004 1" solimp="0.95 0.99 0.001"/>',
        '  </default>',
        '  <worldbody>',
        # MuJoCo takes the larger friction of two geoms in contact: the floor's is the
        # least, so each part's own applies (wheels grip, casters slide).
        '    <geom name="floor" type="plane" size="0 0 1" contype="0" conaffinity="1" '
        'friction="0 0 0"/>',
    ]
    for i in range(n):
        lines += [
            f'    <body name="robot_{i}" pos="0 0 0">',
            f'      <freejoint name="pose_{i}"/>',
            f'      <inertial pos="0 0 {body_z!r}" mass="{phys.body_mass!r}" '
            f'diaginertia="{ib[0]!r} {ib[1]!r} {ib[2]!r}"/>',
            f'      <geom name="{BODY.format(i)}" type="cylinder" size="{r!r} {0.5 * h!r}" '
            f'pos="0 0 {body_z!r}" mass="0" contype="2" conaffinity="2" '
            f'friction="{phys.body_friction!r} 0.005 0.0001"/>',
        ]
        for name, x in (('front', phys.caster_offset), ('back', -phys.caster_offset)):
            lines.append(
                f'      <geom name="caster_{name}_{i}" type="sphere" size="{rc!r}" '
                f'pos="{x!r} 0 {rc!r}" mass="0" contype="1" conaffinity="0" '
                f'condim="3" friction="{phys.caster_friction!r} 0 0"/>')
        for side, y in (('right', -0.5 * d_iw), ('left', 0.5 * d_iw)):
            lines += [
                f'      <body name="wheel_{side}_{i}" pos="0 {y!r} {rw!r}">',
                f'        <joint name="hinge_{side}_{i}" type="hinge" axis="0 1 0" '
                f'armature="{phys.wheel_armature!r}" damping="{phys.wheel_damping!r}"/>',
                f'        <inertial pos="0 0 0" mass="{phys.wheel_mass!r}" '
                f'diaginertia="{iw[0]!r} {iw[1]!r} {iw[2]!r}"/>',
                # The floor touches a sphere of the wheel's radius (one contact point,
                # as a thin wheel has); the cylinder is only seen.
                f'        <geom name="wheel_{side}_{i}" type="sphere" size="{rw!r}" '
                f'mass="0" contype="1" conaffinity="0" condim="3" '
                f'friction="{phys.wheel_friction!r} 0 0"/>',
                f'        <geom name="rim_{side}_{i}" type="cylinder" '
                f'size="{rw!r} {0.5 * phys.wheel_width!r}" euler="{math.pi / 2!r} 0 0" '
                'mass="0" contype="0" conaffinity="0" group="1"/>',
                '      </body>',
            ]
        lines.append('    </body>')
    lines += ['  </worldbody>', '  <actuator>']
    for i in range(n):
        for side in ('right', 'left'):
            lines.append(
                f'    <velocity name="servo_{side}_{i}" joint="hinge_{side}_{i}" '
                f'kv="{phys.servo_gain!r}" ctrlrange="{-w_max!r} {w_max!r}" '
                f'forcerange="{-phys.max_torque!r} {phys.max_torque!r}"/>')
    lines += ['  </actuator>', '</mujoco>', '']
    return '\n'.join(lines)


def _yaw_quaternion(theta: np.ndarray) -> np.ndarray:
    """(N, 4) unit quaternions [w, x, y, z] of yaw `theta` [rad]."""
    half = 0.5 * np.asarray(theta, dtype=float)
    return np.column_stack([np.cos(half), np.zeros_like(half), np.zeros_like(half),
                            np.sin(half)])


@dataclass
class Contacts:
    """Physical contacts between robot discs so far.

    Attributes:
        count: Contact onsets: a pair that touches at a physics step and did not at the
            step before counts once.
        pairs: For each pair (i, j), i < j, that ever touched: its first time [s] (run
            time, from step 0).
        first_time: Time of the first contact of any pair [s], or None.
        steps: Physics steps at which any pair touched.

    """

    count: int = 0
    pairs: dict[tuple[int, int], float] = field(default_factory=dict)
    first_time: float | None = None
    steps: int = 0

    def as_dict(self) -> dict[str, Any]:
        """Return the counts (JSON-serialisable; pairs as [i, j, first time])."""
        pairs = self.pairs
        return {'count': self.count, 'first_time': self.first_time, 'steps': self.steps,
                'pairs': [[i, j, t] for (i, j), t in sorted(pairs.items())]}


class MujocoSwarm:
    """N robots on MuJoCo, held at a pair of wheel speeds each over one period.

    Deterministic: the same initial poses, parameters and inputs give the same poses, bit
    for bit (MuJoCo single-threaded on one machine).

    Attributes:
        model: The MjModel.
        data: The MjData.
        n: Number of robots.
        substeps: Physics steps per period.
        time: Run time since step 0 [s] (the settling before it not counted).
        contacts: The contacts between robots so far.

    """

    def __init__(self, poses: np.ndarray, params: SwarmParams, phys: Physics | None = None,
                 *, settle: float = SETTLE_S) -> None:
        """Build the model, place the robots at `poses` ((N, 3)) and let them settle.

        The robots settle under gravity for `settle` seconds with their wheels held, then
        are put back at exactly `poses`, at rest, at the height they settled at.
        """
        poses = validate_poses(poses)
        if poses.ndim != 2:
            raise SwarmClfError('poses', poses.shape, 'an (N, 3) array')
        self.params = params
        self.phys = Physics() if phys is None else phys
        self.n = poses.shape[0]
        self.substeps = substeps(params.T, self.phys.physics_timestep)
        self.model = mujoco.MjModel.from_xml_string(mjcf(self.n, params, self.phys))
        self.data = mujoco.MjData(self.model)
        model = self.model
        self._qpos = np.array([model.jnt_qposadr[model.joint(f'pose_{i}').id]
                               for i in range(self.n)])
        self._qvel = np.array([model.jnt_dofadr[model.joint(f'pose_{i}').id]
                               for i in range(self.n)])
        # Geom id -> robot index of the discs (-1: any other geom).
        self._robot_of = np.full(model.ngeom, -1, dtype=np.int64)
        for i in range(self.n):
            self._robot_of[model.geom(BODY.format(i)).id] = i
        # Wheel hinge angles in the order right_0, left_0, right_1, ...
        self._hinge_qpos = np.array([model.jnt_qposadr[model.joint(f'hinge_{side}_{i}').id]
                                     for i in range(self.n) for side in ('right', 'left')])
        # Actuators in the order right_0, left_0, right_1, ...
        self._ctrl_ids = np.array([model.actuator(f'servo_{side}_{i}').id
                                   for i in range(self.n) for side in ('right', 'left')])
        self._touching: set[tuple[int, int]] = set()
        self.contacts = Contacts()
        self.time = 0.0
        self._step_count = 0
        self._theta = poses[:, 2].copy()
        self._place(poses, z=0.0)
        if settle > 0.0:
            settle_steps = max(1, int(round(settle / model.opt.timestep)))
            mujoco.mj_step(model, self.data, nstep=settle_steps)
            z = float(np.mean(self.data.qpos[self._qpos + 2]))
            self._place(poses, z=z)
        self.data.time = 0.0

    def _place(self, poses: np.ndarray, z: float) -> None:
        d = self.data
        d.qvel[:] = 0.0
        d.ctrl[:] = 0.0
        d.act[:] = 0.0
        quat = _yaw_quaternion(poses[:, 2])
        for i in range(self.n):
            a = self._qpos[i]
            d.qpos[a:a + 3] = (poses[i, 0], poses[i, 1], z)
            d.qpos[a + 3:a + 7] = quat[i]
        # The wheel hinges back at angle 0.
        for i in range(self.n):
            for side in ('right', 'left'):
                d.qpos[self.model.jnt_qposadr[self.model.joint(f'hinge_{side}_{i}').id]] = 0.0
        mujoco.mj_forward(self.model, d)

    @property
    def poses(self) -> np.ndarray:
        """Return (N, 3) poses [x, y, theta] of the free joints (theta continuous)."""
        q = self.data.qpos
        a = self._qpos
        w, x, y, z = q[a + 3], q[a + 4], q[a + 5], q[a + 6]
        yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        # Continuous: the nearest angle to the last one read (less than pi per period).
        theta = self._theta + np.remainder(yaw - self._theta + np.pi, 2.0 * np.pi) - np.pi
        return np.column_stack([q[a], q[a + 1], theta])

    def wheel_angles(self) -> np.ndarray:
        """Return (N, 2) wheel hinge angles [rad] (right, left), 0 at step 0, unwrapped.

        A wheel's angle grows as it rolls forwards: what an ideal encoder counts.
        """
        return self.data.qpos[self._hinge_qpos].reshape(self.n, 2)

    def wheel_set_points(self, v_r: np.ndarray, v_l: np.ndarray) -> np.ndarray:
        """Return (2N,) wheel speed set points [rad/s] of wheel speeds [m/s] (right, left)."""
        out = np.empty(2 * self.n)
        out[0::2] = np.asarray(v_r, dtype=float)
        out[1::2] = np.asarray(v_l, dtype=float)
        return out / self.phys.wheel_radius

    def apply(self, modes: np.ndarray) -> np.ndarray:
        """Hold each robot's mode (bool (N,)) over one period; return the new poses."""
        modes = np.asarray(modes, dtype=bool)
        p = self.params
        v_r = np.where(modes, p.v_r1, p.v_r0)
        v_l = np.where(modes, p.v_l1, p.v_l0)
        return self.drive(v_r, v_l)

    def drive(self, v_r: np.ndarray, v_l: np.ndarray) -> np.ndarray:
        """Hold wheel speeds [m/s] (N,) each over one period; return the new poses."""
        target = self.wheel_set_points(v_r, v_l)
        d, model = self.data, self.model
        dt = model.opt.timestep
        accel = self.phys.max_wheel_accel
        for _ in range(self.substeps):
            if accel > 0.0:
                now = d.ctrl[self._ctrl_ids]
                d.ctrl[self._ctrl_ids] = now + np.clip(target - now, -accel * dt, accel * dt)
            else:
                d.ctrl[self._ctrl_ids] = target
            mujoco.mj_step(model, d)
            self._step_count += 1
            self._note_contacts()
        self.time = self._step_count * dt
        poses = self.poses
        self._theta = poses[:, 2].copy()
        return poses

    def _note_contacts(self) -> None:
        ncon = self.data.ncon
        touching: set[tuple[int, int]] = set()
        if ncon:
            robots = self._robot_of[self.data.contact.geom[:ncon]]
            both = (robots >= 0).all(axis=1)
            if both.any():
                for a, b in robots[both]:
                    touching.add((int(min(a, b)), int(max(a, b))))
        if touching:
            t = self._step_count * self.model.opt.timestep
            c = self.contacts
            c.steps += 1
            new = touching - self._touching
            c.count += len(new)
            for pair in new:
                c.pairs.setdefault(pair, t)
            if c.first_time is None:
                c.first_time = t
        self._touching = touching
