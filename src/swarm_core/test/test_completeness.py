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

"""The tally of what a recorder holds of each step, against the plant's extent."""

from __future__ import annotations

import numpy as np
import pytest
from swarm_core.completeness import completeness, RunExtent, StepTally

T_NS = 33_000_000


def _tally(steps, *, first_ns=0, jitter_ns=None, seed=0) -> StepTally:
    rng = np.random.default_rng(seed)
    tally = StepTally(T_NS)
    for k in steps:
        shake = 0 if jitter_ns is None else int(rng.integers(-jitter_ns, jitter_ns))
        tally.add(first_ns + k * T_NS + shake)
    return tally


def test_a_whole_lockstep_run_is_complete():
    extent = RunExtent(period_ns=T_NS, final_step=1212)
    record = completeness(extent, {'/a': _tally(range(1213))}, ended='complete')
    assert record == {'final_step': 1212, 'expected_steps': 1213, 'ended': 'complete',
                      'missed': {}}


@pytest.mark.parametrize('missing', [[0], [0, 1, 2, 3], [500], [17, 18, 600, 1212],
                                     list(range(1000, 1213))])
def test_lockstep_names_exactly_the_missed_steps(missing):
    extent = RunExtent(period_ns=T_NS, final_step=1212)
    held = [k for k in range(1213) if k not in missing]
    record = completeness(extent, {'/a': _tally(held), '/b': _tally(range(1213))},
                          ended='complete')
    assert record['ended'] == 'missed steps' and list(record['missed']) == ['/a']
    miss = record['missed']['/a']
    assert miss['recorded'] == len(held) and not miss['estimated']
    named = [k for a, b in miss['steps'] for k in range(a, b + 1)]
    assert named == missing


def test_a_repeated_stamp_counts_once_and_an_older_one_is_ignored():
    tally = _tally([0, 1, 1, 2, 1, 3])
    assert tally.count == 4 and tally.gaps == []


def test_a_topic_never_heard_misses_every_step():
    extent = RunExtent(period_ns=T_NS, final_step=9)
    record = completeness(extent, {'/a': StepTally(T_NS)}, ended='complete')
    assert record['missed']['/a']['steps'] == [[0, 9]]


def test_realtime_estimates_a_late_start_and_a_gap_despite_jitter():
    first = 1_797_000_000_000_000_000
    extent = RunExtent(period_ns=T_NS, final_step=120, first_stamp_ns=first, lockstep=False)
    held = [k for k in range(121) if k >= 60 and not 90 <= k <= 94]
    tally = _tally(held, first_ns=first, jitter_ns=T_NS // 5)
    record = completeness(extent, {'/a': tally}, ended='complete')
    miss = record['missed']['/a']
    assert miss['estimated'] and miss['recorded'] == len(held)
    assert miss['steps'] == [[0, 59], [90, 94]]


def test_unstamped_messages_are_counted_not_placed():
    extent = RunExtent(period_ns=T_NS, final_step=4)
    tally = StepTally(T_NS)
    for _ in range(3):
        tally.add_unstamped()
    record = completeness(extent, {'/bit': tally}, ended='complete')
    assert record['missed']['/bit'] == {'expected': 5, 'recorded': 3, 'steps': [],
                                        'estimated': False}


def test_without_an_extent_nothing_is_expected_and_the_reason_is_kept():
    record = completeness(None, {'/a': _tally(range(3))}, ended='stopped')
    assert record == {'final_step': None, 'expected_steps': None, 'ended': 'stopped',
                      'missed': {}}
    extent = RunExtent(period_ns=T_NS, final_step=10)
    stopped = completeness(extent, {'/a': _tally(range(3))}, ended='stopped')
    assert stopped['ended'] == 'stopped' and stopped['missed']['/a']['steps'] == [[3, 10]]


def test_the_steps_the_plant_published_bound_the_expected_ones():
    extent = RunExtent(period_ns=T_NS, final_step=None, published=7)
    assert extent.expected_steps == 7
    record = completeness(extent, {'/a': _tally(range(7))}, ended='complete')
    assert record['ended'] == 'complete'


def test_realtime_sizes_a_lone_gap_by_the_exact_count():
    # A late timer stretches the steps: stamps 1.2 T apart, so the stamps alone would put
    # the first recorded step (40) at 48; the count says 40 steps were missed.
    first = 5_000_000_000
    extent = RunExtent(period_ns=T_NS, final_step=99, first_stamp_ns=first, lockstep=False)
    tally = StepTally(T_NS)
    for k in range(40, 100):
        tally.add(first + int(k * 1.2 * T_NS))
    miss = completeness(extent, {'/a': tally}, ended='complete')['missed']['/a']
    assert miss['steps'] == [[0, 39]] and miss['recorded'] == 60 and miss['estimated']
