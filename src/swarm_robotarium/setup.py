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

"""Install the swarm_robotarium ament_python package."""
from setuptools import find_packages, setup

package_name = 'swarm_robotarium'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='swarm_clf developers',
    maintainer_email='swarm-clf@example.com',
    description='The Robotarium simulator (rps) as the swarm plant, and Robotarium '
                'submissions of the collision-avoidance law.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'robotarium_plant = swarm_robotarium.plant_node:main',
            'swarm_robotarium_submission = swarm_robotarium.submission:main',
        ],
        # The plant's record: how the runners find it (swarm_ros.plant_registry).
        'swarm_clf.plants': [
            'robotarium_plant = swarm_robotarium.specs:PLANT',
        ],
    },
)
