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

"""Tests of the recorder's pure parts: the keyed join, the run's end, the held log."""

from __future__ import annotations

import numpy as np
from swarm_core.completeness import RunExtent
from swarm_recorder.recording import Recording
from swarm_recorder.run_end import extent_from_info, missed_text, PoseFlow, RunEnd
from swarm_recorder.step_join import StepJoin

T = 10


def _row(k: float) -> np.ndarray:
    return np.array([k, 0.0, 0.0])


def test_a_decision_waits_only_for_robots_that_may_still_bring_its_pose():
    join: StepJoin[str] = StepJoin(3, max_pending=4, row_budget=30)
    join.store(0, 0, _row(0), floor_ns=-1)
    join.decide(0, 'd0', stale=[], now=0.0)
    assert list(join.take(now=0.0, timeout=1.0)) == []  # robots 1 and 2 may still come
    join.store(1, 0, _row(1), floor_ns=-1)
    join.store(2, T, _row(2), floor_ns=-1)  # robot 2 passed stamp 0: its pose is lost
    (step,) = list(join.take(now=0.0, timeout=1.0))
    assert (step.stamp_ns, step.decision, step.decided) == (0, 'd0', 3)
    assert step.robots.tolist() == [0, 1] and step.rows is not None
    assert step.rows[:, 0].tolist() == [0.0, 1.0]
    assert list(join.rows) == [T]  # the poses of stamp 0 and before are forgotten


def test_decisions_come_out_in_stamp_order_and_wait_at_most_the_timeout():
    join: StepJoin[str] = StepJoin(2, max_pending=4, row_budget=20)
    for k in (0, 1):
        join.store(0, k * T, _row(k), floor_ns=-1)
    join.decide(T, 'd1', stale=[], now=1.5)
    join.decide(0, 'd0', stale=[], now=0.0)
    assert list(join.take(now=0.5, timeout=1.0)) == []  # d0 waits for robot 1, d1 behind it
    (step,) = list(join.take(now=2.0, timeout=1.0))  # d0 waited long enough, d1 did not
    assert step.decision == 'd0' and step.rows is None and step.robots.tolist() == [0]
    join.store(1, T, _row(1), floor_ns=-1)
    (step,) = list(join.take(now=2.0, timeout=1.0))
    assert step.decision == 'd1' and step.robots.tolist() == [0, 1]


def test_stale_robots_are_not_waited_for_and_old_poses_not_kept():
    join: StepJoin[str] = StepJoin(3, max_pending=4, row_budget=30)
    join.store(0, 0, _row(0), floor_ns=-1)
    join.store(1, 0, _row(1), floor_ns=-1)
    join.decide(0, 'd', stale=[2], now=0.0)
    (step,) = list(join.take(now=0.0, timeout=1.0))
    assert step.decided == 2 and step.robots.tolist() == [0, 1]
    join.store(0, 0, _row(0), floor_ns=0)  # at or before the steps measured: not kept
    assert join.rows == {} and join.robot_newest[0] == 0


def test_the_join_is_bounded_and_early_decisions_go_to_the_next_run():
    join: StepJoin[str] = StepJoin(2, max_pending=3, row_budget=8)
    assert join.limit == 4
    for k in range(6):
        join.store(0, k * T, _row(k), floor_ns=-1)
        join.decide(k * T, f'd{k}', stale=[], now=0.0)
        join.hold_early(k, f'e{k}', stale=[], now=float(k))
    join.bound()
    assert sorted(join.rows) == sorted(join.decisions) == [2 * T, 3 * T, 4 * T, 5 * T]
    assert sorted(join.early) == [3, 4, 5]
    join.forget_early(now=5.0, hold_s=1.0)
    assert sorted(join.early) == [4, 5]
    join.next_run()
    assert join.rows == {} and sorted(join.decisions) == [4, 5] and join.early == {}
    assert join.robot_newest.tolist() == [np.iinfo(np.int64).min] * 2


def test_the_run_ends_once_every_topic_holds_its_last_step():
    end = RunEnd({'/a': True, '/b': False}, '/swarm/simulator_info')
    end.extent = RunExtent(period_ns=T, final_step=1)
    for k in (0, 1):
        end.tally('/a', k * T, T)
    end.tally('/b', None, T)
    assert 'waiting for steps up to 1 of 1 topics: /b (has 1)' == end.waiting_for()
    assert end.check(0.0, True, end_timeout=1.0, clock_ns=lambda: 0) is None
    end.tally('/b', None, T)
    assert end.waiting_for() == 'holding all 2 steps'
    # Complete: the plant's last description may still come, for end_timeout.
    assert end.check(1.0, True, end_timeout=1.0, clock_ns=lambda: 0) is None
    assert end.check(2.5, True, end_timeout=1.0, clock_ns=lambda: 0).ended == 'complete'
    assert end.completeness('complete', T)['missed'] == {}


def test_a_run_whose_plant_left_ends_early_with_what_it_missed():
    end = RunEnd({'/a': True}, '/swarm/simulator_info')
    end.extent = RunExtent(period_ns=T, final_step=9)
    end.tally('/a', 0, T)
    assert end.check(0.0, True, 1.0, lambda: 0) is None
    assert end.check(1.0, False, 1.0, lambda: 0) is None  # gone: for end_timeout
    ending = end.check(2.5, False, 1.0, lambda: 0)
    assert ending is not None and ending.ended == 'the plant stopped before its last step'
    assert ending.error == ('the plant left before the last step 9: no publisher on '
                            '/swarm/simulator_info for 1.0 s')
    record = end.completeness(ending.ended, T)
    assert missed_text(record) == '/a 1 of 10 (steps 1-9)'


def test_a_realtime_run_is_due_on_the_clock():
    end = RunEnd({'/a': True}, '/p')
    end.extent = RunExtent(period_ns=T, final_step=3, first_stamp_ns=100, lockstep=False)
    assert end.check(0.0, True, 1.0, lambda: 100 + 3 * T) is None
    assert end.check(0.5, True, 1.0, lambda: 100 + 4 * T) is None  # due now
    assert end.check(1.6, True, 1.0, lambda: 100 + 4 * T).ended == 'complete'


def test_extent_from_info():
    assert extent_from_info({'period_ns': T, 'final_step': 4, 'timing': 'lockstep',
                             'first_stamp_ns': 0}) == RunExtent(T, 4, 0, True, None)
    assert extent_from_info({'final_step': 4}) is None
    assert extent_from_info({'period_ns': 'x'}) is None


def test_a_new_run_id_is_taken_only_when_the_poses_paused():
    flow = PoseFlow(resume_window_s=3.0)
    assert flow.paused(0.0, timeout=0.5)  # no poses yet
    flow.arrived(0.0, 0.5)
    flow.arrived(0.1, 0.5)
    assert not flow.paused(0.2, 0.5)
    assert flow.paused(1.0, 0.5)  # stopped
    flow.arrived(1.0, 0.5)  # resumed after a pause: a new plant may run
    assert flow.paused(1.1, 0.5)
    for t in np.arange(1.25, 4.01, 0.25):
        flow.arrived(float(t), 0.5)
    assert not flow.paused(4.1, 0.5)  # flowing for longer than the window


class _Bag:
    failed = None

    def __init__(self):
        self.written, self.info = [], {}

    def write(self, topic, t_ns, data):
        self.written.append((topic, t_ns, data))

    def update_run_info(self, extra):
        self.info.update(extra)

    def close(self):
        pass


class _Log:
    def __init__(self):
        self.lines = []

    def info(self, message, **kwargs):
        self.lines.append(message)

    warn = error = info


def test_messages_are_held_until_the_run_record_then_logged_at_their_stamps():
    rec = Recording(_Log(), on_failure=lambda exc: None)
    rec.bag = bag = _Bag()
    rec.record('/a', 30, 1000, b'x', now=5.0)
    rec.record('/m', None, 1001, b'y', now=6.0)
    assert bag.written == [] and rec.held_longer(7.5, 2.0) and not rec.held_longer(6.5, 2.0)
    rec.release('lockstep')
    assert rec.log_time == 'header_stamp' == bag.info['log_time']
    assert bag.written == [('/a', 30, b'x'), ('/m', 30, b'y')]  # unstamped: newest stamp
    rec.next_run()
    rec.release('realtime')
    rec.record('/a', 40, 2000, b'z', now=8.0)
    assert rec.log_time == 'receive_time' and bag.written[-1] == ('/a', 2000, b'z')
