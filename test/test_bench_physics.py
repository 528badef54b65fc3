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

"""scripts/bench_physics.py on a tiny run: its JSON line, and the replay of the physics.

Nothing here is timed: the test checks what the benchmark reports, not how fast.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

from conftest import WORKSPACE

SCRIPT = WORKSPACE / 'scripts' / 'bench_physics.py'


def test_quick_run_prints_every_figure_as_json_and_the_replay_matches_the_plant():
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    done = subprocess.run([sys.executable, str(SCRIPT), '--quick', '--json'], env=env,
                          capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out['script'] == 'bench_physics'
    for key in ('load_start', 'load_end', 'lockstep', 'ratio_mujoco_to_kinematic',
                'realtime', 'targets'):
        assert key in out
    steps = out['steps_per_run']
    assert steps == round(out['duration_s'] / out['period_s'])
    assert {row['plant'] for row in out['lockstep']} == {'simulator_node', 'mujoco_plant'}
    for row in out['lockstep']:
        assert row['steps'] == steps
        assert row['wall'] > 0 and row['x_real_time'] > 0 and row['alone_s'] > 0
        # The bare model, fed the modes the graph's plant held, ends where the plant did.
        assert row['replay_matches_plant'] is True
    physics = next(r for r in out['lockstep'] if r['plant'] == 'mujoco_plant')
    assert physics['contacts'] == [0]
    assert physics['alone_build_s'] > 0
    assert {row['plant'] for row in out['realtime']} == {'simulator_node', 'mujoco_plant'}
    for row in out['realtime']:
        assert row['steps'] == round(row['duration_s'] / out['period_s'])
        for key in ('late_periods', 'skipped_periods', 'fallback_steps', 'step_p50_ms',
                    'step_p99_ms', 'gap_p99_ms', 'slip_s'):
            assert row[key] is not None
        assert row['step_p50_ms'] <= row['step_p99_ms'] <= row['step_max_ms']
