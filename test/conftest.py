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

"""Shared set-up of the cross-package tests: isolated ROS discovery for this run."""

from __future__ import annotations

import os
from pathlib import Path

from swarm_ros.domains import hold_process_domain

WORKSPACE = Path(__file__).resolve().parents[1]

# Discovery stays on this machine, on a domain that no other process uses (held by this
# test run until it ends, unless the caller set ROS_DOMAIN_ID), logs inside the tree.
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
hold_process_domain()
os.environ.setdefault('ROS_HOME', str(WORKSPACE / '.ros'))
