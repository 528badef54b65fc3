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

"""mujoco_plant's parameter table (every physical constant, with its unit), and its record.

`PLANT` is the entry point ``mujoco_plant`` of the group ``swarm_clf.plants`` (setup.py;
`swarm_ros.plant_registry`), through which the runners find this plant. This module
imports neither MuJoCo nor rclpy nodes, so listing the plants stays cheap. The disc's
radius r and the wheel separation d_iw are the robot model's (read-only, shared); the
defaults of the others are `swarm_mujoco.model.Physics`'s, most of them guesses (said
so in each description).
"""

from __future__ import annotations


from swarm_core.initial import ARENA_HEIGHT, ARENA_WIDTH
from swarm_ros.plant_registry import arena_parameters, Plant
from swarm_ros.ros_params import Spec
from swarm_ros.wiring import plant_specs, POSE_QOS_CHOICES

__all__ = ['COMMAND_INPUTS', 'MUJOCO_SPECS', 'NODE_NAME', 'PHYSICS', 'PLANT', 'SPECS']

NODE_NAME = 'mujoco_plant'

#: What can drive the wheels (parameter command_input).
COMMAND_INPUTS = ('modes', 'cmd_vel')

#: The physical constants: name -> (default, description with unit, low, high). The
#: defaults are those of swarm_mujoco.model.Physics (a test checks they agree).
PHYSICS: dict[str, tuple[float, str, float, float]] = {
    'physics_timestep': (0.002, 'Largest MuJoCo step [s]; a period is cut into ceil(T / '
                         'physics_timestep) equal steps', 1e-5, 0.1),
    'body_height': (0.03, 'Height of the robot disc [m] (guess)', 1e-3, 1.0),
    'body_mass': (0.25, 'Mass of the robot disc with its casters [kg] (guess)', 1e-3, 100.0),
    'wheel_radius': (0.016, "Wheel radius [m] (guess: rps's GRITSbot wheel)", 1e-3, 1.0),
    'wheel_width': (0.006, 'Wheel width [m] (guess)', 1e-4, 1.0),
    'wheel_mass': (0.01, 'Mass of one wheel [kg] (guess)', 1e-5, 10.0),
    'wheel_friction': (0.8, 'Wheel-floor sliding friction coefficient [-] (guess: rubber); '
                       'wheels slip beyond it', 1e-4, 10.0),
    'wheel_armature': (1e-5, 'Rotor inertia reflected at a wheel hinge [kg m^2] (guess; '
                       'keeps the servo stable)', 1e-9, 1.0),
    'wheel_damping': (1e-6, 'Viscous damping of a wheel hinge [N m s/rad] (guess)', 1e-12,
                      1.0),
    'servo_gain': (0.02, 'Wheel velocity servo gain kv [N m s/rad] (guess)', 1e-6, 100.0),
    'max_torque': (0.05, 'Torque limit of a wheel servo [N m] (guess)', 1e-6, 100.0),
    'max_wheel_speed': (25.0, "Limit of a wheel's speed set point [rad/s] (guess)", 1e-3,
                        1e4),
    'max_wheel_accel': (0.0, "Limit of the rate of change of a wheel's set point "
                        '[rad/s^2] (0: none, the torque limit alone)', 0.0, 1e7),
    'caster_radius': (0.008, 'Radius of the front and back caster spheres [m] (guess)', 1e-4,
                      1.0),
    'caster_offset': (0.035, 'Distance of each caster from the centre, along the heading '
                      '[m] (guess)', 1e-4, 1.0),
    'caster_friction': (0.005, 'Caster-floor friction coefficient [-] (guess: nearly none)',
                        1e-6, 10.0),
    'body_friction': (0.3, "Friction between two robots' discs [-] (guess)", 1e-6, 10.0),
}

#: mujoco_plant's own parameters; those of the plant protocol are swarm_ros.wiring's.
MUJOCO_SPECS: dict[str, Spec] = {
    'arena_width': Spec(ARENA_WIDTH, 'Width of the initial-position rectangle [m]', 0.0, 1e4,
                        read_only=True),
    'arena_height': Spec(ARENA_HEIGHT, 'Height of the initial-position rectangle [m]', 0.0,
                         1e4, read_only=True),
    **{name: Spec(default, text, low, high, read_only=True)
       for name, (default, text, low, high) in PHYSICS.items()},
    'command_input': Spec('modes', "What drives the wheels: modes (each robot's bit, as "
                          "every plant) or cmd_vel (each robot's latest geometry_msgs/"
                          'TwistStamped on <prefix>_<i>/cmd_vel, as cmd_vel_adapter sends '
                          'them; a robot without one stands still; the bits still pace '
                          'lockstep)', choices=COMMAND_INPUTS, read_only=True),
    'pose_latency': Spec(0, 'Poses are published this many periods late, as a slow '
                         'motion-capture system gives them [periods]', 0, 100,
                         read_only=True),
    'pose_noise_xy': Spec(0.0, 'Bound of the uniform noise on each published x and y [m] '
                          '(from the seed)', 0.0, 1.0, read_only=True),
    'pose_noise_theta': Spec(0.0, 'Bound of the uniform noise on each published theta '
                             '[rad] (from the seed)', 0.0, 3.0, read_only=True),
    'pose_qos': Spec('reliable', 'QoS of the pose (and odometry) publishers: reliable (every '
                     "pose, the graph's own) or sensor (best effort, keep last 5, as a "
                     'motion-capture driver offers: reliable subscribers do not match it; '
                     'realtime only)', choices=POSE_QOS_CHOICES, read_only=True),
    'odometry': Spec(False, "Also publish each robot's wheel odometry, nav_msgs/Odometry "
                     'on <prefix>_<i>/odom every period: the wheel encoders integrated with '
                     'the unicycle model from the initial pose (drifts with slip)',
                     read_only=True),
}

#: Every parameter mujoco_plant declares.
SPECS = plant_specs(MUJOCO_SPECS)


#: mujoco_plant as a plant of the graph (entry point of swarm_clf.plants).
PLANT = Plant(
    name=NODE_NAME, package='swarm_mujoco', specs=SPECS,
    node_class='swarm_mujoco.plant_node:MujocoPlantNode',
    description='MuJoCo physics: differential-drive bodies with wheel servos, slip and '
                'contacts; optional pose latency, noise, sensor QoS and wheel odometry',
    graph_parameters=arena_parameters(NODE_NAME))
