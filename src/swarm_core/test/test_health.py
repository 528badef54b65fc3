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

"""HealthStats and HealthMonitor: the levels, the values and the two log transitions."""

from __future__ import annotations

import math

import pytest
from swarm_core.health import (ERROR_LATENCY_FACTOR, HealthMonitor, HealthStats, Level,
                               RECOVER_S, STALL_PERIODS, Transition, WINDOW_S)
from swarm_core.params import SwarmClfError

T = 0.033


def feed(stats, start, seconds, latency, period=T):
    """Record steps every `period` from `start` for `seconds`, each with `latency`."""
    k = 0
    while k * period < seconds:
        stats.step(start + k * period, latency(k) if callable(latency) else latency)
        k += 1
    return start + k * period


def test_steps_on_time_are_ok_with_their_rate_and_percentiles():
    stats = HealthStats(T)
    end = feed(stats, 0.0, 10.0, lambda k: 0.001 * (1 + k % 10))
    health = stats.report(end)
    assert health.level is Level.OK and health.message == 'OK'
    values = dict(health.values)
    assert float(values['rate [Hz]']) == pytest.approx(1 / T, rel=0.02)
    assert float(values['latency p50 [ms]']) == pytest.approx(5.5, abs=0.6)
    assert float(values['latency max [ms]']) == pytest.approx(10.0)
    assert values['late periods'] == '0' and values['dropped'] == '0'


def test_a_p99_above_the_deadline_warns_and_ten_deadlines_is_an_error():
    stats = HealthStats(T)
    end = feed(stats, 0.0, 5.0, 2 * T)
    health = stats.report(end)
    assert health.level is Level.WARN
    assert 'p99 latency 66.0 ms > deadline 33.0 ms' in health.message
    end = feed(stats, end, 5.0, (ERROR_LATENCY_FACTOR + 1) * T)
    health = stats.report(end)
    assert health.level is Level.ERROR and '10 x deadline' in health.message


def test_more_than_one_percent_of_late_periods_warns():
    stats = HealthStats(T)
    end = feed(stats, 0.0, WINDOW_S, 0.001)  # about 152 periods
    assert stats.report(end).level is Level.OK
    stats.miss(end, 1)  # 1 in 153: under 1 %
    assert stats.report(end).level is Level.OK
    stats.miss(end, 2)  # 3 in 155: over 1 %
    health = stats.report(end)
    assert health.level is Level.WARN and '3 of' in health.message
    assert dict(health.values)['late periods'] == '3'


def test_late_steps_count_as_late_periods():
    stats = HealthStats(T, deadline_s=0.010)
    end = feed(stats, 0.0, 1.0, lambda k: 0.02 if k % 5 == 0 else 0.001)
    values = dict(stats.report(end).values)
    assert int(values['late periods']) == stats.late_total == 7


def test_no_step_for_several_periods_past_the_deadline_is_an_error_unless_idle():
    stats = HealthStats(T)
    end = feed(stats, 0.0, 1.0, 0.001) - T  # the last step
    # The deadline (one period) plus STALL_PERIODS periods.
    assert stats.report(end + STALL_PERIODS * T).level is Level.OK
    health = stats.report(end + (STALL_PERIODS + 2) * T)
    assert health.level is Level.ERROR and 'no step for' in health.message
    stats.idle(end, True)
    assert stats.report(end + 100 * T).level is Level.OK
    assert stats.report(end + 100 * T).message == 'idle'
    stats.idle(end + 100 * T, False)  # busy again: the stall counts from here
    assert stats.report(end + 102 * T).level is Level.OK
    assert stats.report(end + 108 * T).level is Level.ERROR


def test_a_long_deadline_delays_the_stall():
    # A node that may wait for its inputs up to its deadline (markers: pose_timeout).
    stats = HealthStats(0.1, deadline_s=5.0)
    stats.step(0.0, 0.0)
    assert stats.report(5.0 + STALL_PERIODS * 0.1 - 0.05).level is Level.OK
    assert stats.report(5.0 + STALL_PERIODS * 0.1 + 0.05).level is Level.ERROR


def test_a_stall_is_counted_from_the_start_before_any_step():
    stats = HealthStats(0.1, now=50.0)
    assert stats.report(50.5).level is Level.OK
    assert stats.report(50.7).level is Level.ERROR


def test_drops_warn_and_everything_leaves_the_window():
    stats = HealthStats(T)
    end = feed(stats, 0.0, 2.0, 20 * T)
    stats.drop(end, 40)
    stats.backlog(12)
    health = stats.report(end)
    assert health.level is Level.ERROR and '40 dropped' in health.message
    assert health.message.index('p99') < health.message.index('dropped')  # worst first
    values = dict(health.values)
    assert values['dropped'] == '40' and values['backlog'] == '12'
    later = feed(stats, end, WINDOW_S + 1.0, 0.001)
    health = stats.report(later)
    assert health.level is Level.OK
    assert dict(health.values)['dropped total'] == '40'


def test_a_node_note_adds_its_value_and_level():
    stats = HealthStats(0.05)
    end = feed(stats, 0.0, 1.0, 0.0, period=0.05)
    stats.note('robots without a bit', 2, Level.WARN, '2 robots without a bit')
    health = stats.report(end)
    assert health.level is Level.WARN and health.message == '2 robots without a bit'
    assert dict(health.values)['robots without a bit'] == '2'
    stats.note('robots without a bit', 0)
    assert stats.report(end).level is Level.OK


def test_an_empty_window_has_no_percentiles():
    values = dict(HealthStats(1.0).report(0.5).values)
    assert values['latency p99 [ms]'] == 'n/a' and values['rate [Hz]'] == '0.00'


@pytest.mark.parametrize('bad', [0.0, -1.0, math.inf, math.nan, True, '0.1'])
def test_bad_periods_are_refused(bad):
    with pytest.raises(SwarmClfError, match='period_s'):
        HealthStats(bad)


def test_bad_events_are_refused():
    stats = HealthStats(T)
    with pytest.raises(SwarmClfError, match='latency_s'):
        stats.step(0.0, math.nan)
    with pytest.raises(SwarmClfError, match='count'):
        stats.miss(0.0, -1)
    with pytest.raises(SwarmClfError, match='size'):
        stats.backlog(1.5)


def test_the_monitor_says_behind_once_and_recovered_once():
    monitor = HealthMonitor()
    stats = HealthStats(T)
    changes = []
    now = 0.0
    for second in range(30):
        # Seconds 5 to 9 late; everything else on time.
        latency = 3 * T if 5 <= second < 10 else 0.001
        now = feed(stats, now, 1.0, latency)
        change = monitor.update(now, stats.report(now))
        if change is not None:
            changes.append((second, change))
    assert [c for _, c in changes] == [Transition.BEHIND, Transition.RECOVERED]
    behind, recovered = (s for s, _ in changes)
    assert behind == 5
    # The late steps leave the window after WINDOW_S, then OK must hold for RECOVER_S.
    assert 9 + WINDOW_S <= recovered <= 9 + WINDOW_S + RECOVER_S + 1


def test_the_monitor_does_not_recover_on_a_single_ok_report():
    monitor = HealthMonitor(recover_s=2.0)
    stats = HealthStats(1.0)
    warn = HealthStats(1.0)
    warn.miss(0.0, 5)
    ok, bad = stats.report(0.5), warn.report(0.5)
    assert bad.level is Level.WARN and ok.level is Level.OK
    assert monitor.update(0.0, bad) is Transition.BEHIND
    assert monitor.update(1.0, ok) is None
    assert monitor.update(2.0, bad) is None  # flapping: still behind, said once
    assert monitor.update(3.0, ok) is None
    assert monitor.update(4.0, ok) is None
    assert monitor.update(5.0, ok) is Transition.RECOVERED
    assert monitor.update(6.0, ok) is None
