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

"""The recorder against hostile parameters and a hostile disk."""

from __future__ import annotations

import subprocess

import pytest
from swarm_ros.wiring import node_command


@pytest.mark.parametrize('run_name', ['../../escaped_run', '/tmp/absolute_run', '..',
                                      'a/b', '-rf'])
def test_a_run_name_that_leaves_bag_dir_is_refused_naming_it(tmp_path, run_name):
    bag_dir = tmp_path / 'deep' / 'bags'
    out = subprocess.run(
        node_command('metrics_node', {'bag_dir': str(bag_dir), 'run_name': run_name}),
        capture_output=True, text=True, timeout=60)
    assert out.returncode == 2, out.stderr
    assert f'invalid run_name={run_name!r}' in out.stderr and 'Traceback' not in out.stderr
    # Nothing was created, inside bag_dir or outside it.
    assert not any(tmp_path.rglob('*.mcap')) and not bag_dir.exists()
