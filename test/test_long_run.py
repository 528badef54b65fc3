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

"""Long lockstep runs: metrics of every step, to the end, also after the recorder missed some.

In lockstep, max_stamp_jump (10 s of simulated time) is under a second of wall time, so a
recorder that misses a stretch of steps (descheduled, restarted, messages lost) sees the
next poses and decisions far ahead of what it last measured. The guards must take them
(the swarm's time moved on), not reject every later message for good.
"""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from swarm_bringup.graph import GraphConfig
from swarm_bringup.lockstep import run_graph
from swarm_core.params import SwarmParams
from swarm_interfaces.msg import SwitchingString
from swarm_recorder import metrics_node
from swarm_ros.cdr import decode_pose
from swarm_ros.messages import ns_from_time

STEPS = 20_000
PERIOD_NS = int(round(SwarmParams().T * 1e9))
#: The recorder receives nothing stamped in [MISS_FROM, MISS_TO) (20 s simulated).
MISS_FROM, MISS_TO = 5_000 * PERIOD_NS, 5_606 * PERIOD_NS


def _missed(stamp_ns: int) -> bool:
    return MISS_FROM <= stamp_ns < MISS_TO


@pytest.fixture
def recorder_misses_a_stretch(monkeypatch):
    """Make every metrics_node drop the poses and decisions stamped in the gap."""
    on_pose, on_string = metrics_node.MetricsNode._on_pose, metrics_node.MetricsNode._on_string
    published = []

    def patched_on_pose(self, index):
        handler = on_pose(self, index)

        def dropping(data):
            stamp_ns = decode_pose(data)[0]
            return None if _missed(stamp_ns) else handler(data)
        return dropping

    def patched_on_string(self, data):
        stamp_ns = ns_from_time(deserialize_message(data, SwitchingString).header.stamp)
        return None if _missed(stamp_ns) else on_string(self, data)

    publish = metrics_node.MetricsNode.publish_metrics

    def recording_publish(self, stamp_ns, *args, **kwargs):
        published.append(stamp_ns)
        return publish(self, stamp_ns, *args, **kwargs)

    monkeypatch.setattr(metrics_node.MetricsNode, '_on_pose', patched_on_pose)
    monkeypatch.setattr(metrics_node.MetricsNode, '_on_string', patched_on_string)
    monkeypatch.setattr(metrics_node.MetricsNode, 'publish_metrics', recording_publish)
    return published


def test_twenty_thousand_steps_keep_their_metrics_after_a_gap(recorder_misses_a_stretch):
    """20,000 steps at N = 2: metrics to the end, every step but the gap's measured."""
    published = recorder_misses_a_stretch
    result = run_graph(GraphConfig(num_robots=2, duration=STEPS * SwarmParams().T,
                                   record=False, run_name='long'),
                       log_level='error')
    assert result.steps == STEPS
    stamps = np.asarray(published, dtype=np.int64)
    assert np.all(np.diff(stamps) > 0), 'metrics out of order or repeated'
    # The metrics keep coming to the very last step ...
    assert stamps[-1] == STEPS * PERIOD_NS
    assert ns_from_time(result.final_metrics.header.stamp) == STEPS * PERIOD_NS
    # ... every step outside the gap has its metrics, except the one (pose set and
    # decision) whose stamp the guards needed a second message to confirm.
    expected = np.arange(STEPS + 1, dtype=np.int64) * PERIOD_NS
    missing = np.setdiff1d(expected, stamps)
    outside = missing[~((missing >= MISS_FROM) & (missing < MISS_TO))]
    assert outside.tolist() in ([], [MISS_TO]), outside[:10]
    assert np.setdiff1d(stamps, expected).size == 0
