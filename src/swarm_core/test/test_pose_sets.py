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

"""PoseCollector: sets, time-outs, stale robots, duplicates, skewed clocks, forged frames."""

from __future__ import annotations

import numpy as np
import pytest
from swarm_core.pose_sets import Offer, PoseCollector, StampGuard


def row(i: float) -> np.ndarray:
    return np.array([i, 0.0, 0.0, 0.0, 0.0, 1.0])


def test_set_closes_when_every_robot_delivered():
    c = PoseCollector(3, timeout=1.0)
    assert c.offer(0, 100, row(0), 0.0) == (Offer.ACCEPTED, [])
    assert c.offer(2, 100, row(2), 0.0) == (Offer.ACCEPTED, [])
    fate, closed = c.offer(1, 100, row(1), 0.0)
    assert fate is Offer.ACCEPTED and len(closed) == 1
    pose_set = closed[0]
    assert pose_set.stamp_ns == 100
    assert pose_set.present.tolist() == [0, 1, 2]
    assert pose_set.rows[:, 0].tolist() == [0.0, 1.0, 2.0]
    assert pose_set.stale.size == 0


def test_missing_robot_times_out_then_others_go_on_at_full_rate():
    c = PoseCollector(3, timeout=0.5)
    c.offer(0, 100, row(0), 0.0)
    c.offer(1, 100, row(1), 0.0)
    assert c.poll(0.4) is None
    pose_set = c.poll(0.6)
    assert pose_set.present.tolist() == [0, 1]
    assert pose_set.stale.tolist() == [2] and pose_set.newly_absent == (2,)
    assert c.absent == [2]
    # Robot 2 is now absent: the next set completes without it, no waiting.
    c.offer(0, 200, row(0), 1.0)
    _fate, closed = c.offer(1, 200, row(1), 1.0)
    assert [s.stamp_ns for s in closed] == [200]
    assert closed[0].stale.tolist() == [2] and closed[0].newly_absent == ()
    # It comes back and is expected again, once its stamp is a step.
    c.offer(2, 300, row(2), 2.0)
    c.offer(0, 300, row(0), 2.0)
    assert c.absent == []
    _fate, closed = c.offer(1, 300, row(1), 2.0)
    assert closed[0].present.tolist() == [0, 1, 2]


def test_a_newer_stamp_agreed_on_closes_an_incomplete_set():
    c = PoseCollector(3, timeout=10.0)
    c.offer(0, 100, row(0), 0.0)
    c.offer(2, 100, row(2), 0.0)
    # One robot ahead does not move the swarm's time ...
    assert c.offer(0, 200, row(0), 0.1) == (Offer.ACCEPTED, [])
    # ... a second one with the same stamp does: 100 closes without robot 1, and robot 1
    # being absent now, 200 is complete with robots 0 and 2.
    fate, closed = c.offer(2, 200, row(2), 0.1)
    assert fate is Offer.ACCEPTED
    assert [s.stamp_ns for s in closed] == [100, 200]
    assert closed[0].stale.tolist() == [1] and closed[1].stale.tolist() == [1]
    assert closed[1].rows[:, 0].tolist() == [0.0, 2.0]


def test_backwards_duplicate_and_late_poses():
    c = PoseCollector(3, timeout=10.0)
    for i in range(3):
        _fate, closed = c.offer(i, 200, row(i), 0.0)
    assert closed
    assert c.offer(0, 100, row(0), 0.0)[0] is Offer.BACKWARDS
    assert c.offer(0, 200, row(0), 0.0)[0] is Offer.DUPLICATE
    c.offer(0, 300, row(0), 0.0)
    c.offer(2, 300, row(2), 0.0)
    assert c.offer(0, 400, row(0), 0.0) == (Offer.ACCEPTED, [])
    _fate, closed = c.offer(2, 400, row(2), 0.0)   # 300 closes without robot 1
    assert [s.stamp_ns for s in closed] == [300, 400]
    assert c.offer(1, 300, row(1), 0.0)[0] is Offer.LATE


def test_a_lone_robot_cannot_make_a_step():
    c = PoseCollector(2, timeout=0.5)
    c.offer(0, 100, row(0), 0.0)
    lone = c.poll(1.0)
    assert lone.present.tolist() == [0] and c.last_closed is None
    assert c.absent == []


def test_a_pose_from_the_future_cannot_stall_the_others():
    c = PoseCollector(3, timeout=0.5, max_ahead_ns=10_000)
    for i in range(3):
        c.offer(i, 100, row(i), 0.0)
    assert c.last_closed == 100
    assert c.offer(0, 2**62, row(0), 0.1)[0] is Offer.FUTURE
    for i in range(3):
        fate, closed = c.offer(i, 200, row(i), 0.2)
        assert fate is Offer.ACCEPTED
    assert [s.stamp_ns for s in closed] == [200] and closed[0].present.tolist() == [0, 1, 2]


def test_a_lone_robot_set_is_forgotten_not_decided():
    c = PoseCollector(3, timeout=0.5, max_ahead_ns=10_000)
    c.offer(0, 2**62, row(0), 0.0)          # the very first pose, from a bad clock
    lone = c.poll(1.0)
    assert lone.present.tolist() == [0] and c.last_closed is None and c.absent == []
    # The real poses, robot 0's included, make a set as usual.
    for i in range(3):
        fate, closed = c.offer(i, 100, row(i), 1.1)
        assert fate is Offer.ACCEPTED
    assert closed[0].stamp_ns == 100 and closed[0].present.tolist() == [0, 1, 2]


def test_a_rejection_never_freezes_the_join_when_the_swarm_moved_on():
    c = PoseCollector(3, timeout=10.0, max_ahead_ns=10_000)
    for i in range(3):
        c.offer(i, 100, row(i), 0.0)
    # Every robot is now far ahead (the reader missed a stretch): the first pose is
    # rejected, the second robot's confirms it, and the join goes on from there.
    assert c.offer(0, 1_000_000, row(0), 0.1)[0] is Offer.FUTURE
    assert c.offer(1, 1_000_000, row(1), 0.1)[0] is Offer.ACCEPTED
    assert c.offer(2, 1_000_000, row(2), 0.1)[0] is Offer.ACCEPTED
    for i in range(3):
        fate, closed = c.offer(i, 1_000_100, row(i), 0.2)
        assert fate is Offer.ACCEPTED
    assert [s.stamp_ns for s in closed] == [1_000_100]
    assert closed[0].present.tolist() == [0, 1, 2] and c.last_closed == 1_000_100


def test_one_bad_clock_never_confirms_itself():
    c = PoseCollector(3, timeout=10.0, max_ahead_ns=10_000)
    for stamp in (100, 200, 300):
        for i in (0, 1, 2):
            fate, _closed = c.offer(i, stamp, row(i), 0.0)
            assert fate is Offer.ACCEPTED
        # Robot 0's second clock runs far ahead, steadily: always rejected.
        assert c.offer(0, 10**9 + stamp, row(0), 0.0)[0] is Offer.FUTURE
    assert c.last_closed == 300


def test_stamp_guard_of_one_stream():
    guard = StampGuard(10)
    assert guard.admits(5, None) and guard.admits(110, 100)
    assert not guard.admits(500, 100)          # one jump is rejected ...
    assert guard.admits(120, 110)              # ... and does not block the stream,
    assert not guard.admits(900, 120)
    assert guard.admits(905, 120)              # but a second stamp near it confirms it.
    other = StampGuard(10, distinct_sources=True)
    assert not other.admits(500, 100, source=0)
    assert not other.admits(505, 100, source=0)
    assert other.admits(503, 100, source=1)


def test_poses_going_back_together_begin_a_new_run():
    """A restarted simulator publishes step 0 again: a new run, not backwards poses."""
    c = PoseCollector(3, timeout=1.0)
    for stamp in (0, 100, 200):
        for i in range(3):
            c.offer(i, stamp, row(i), 0.0)
    assert c.last_closed == 200
    # Robot 1 goes back first: alone, that is a bad clock.
    assert c.offer(1, 0, row(11), 1.0) == (Offer.BACKWARDS, [])
    assert c.restarts == 0
    # Robot 0 goes back to the same stamp: a new run, with robot 1's pose kept.
    fate, closed = c.offer(0, 0, row(10), 1.0)
    assert fate is Offer.RESTART and closed == [] and c.restarts == 1
    assert c.last_closed is None
    fate, closed = c.offer(2, 0, row(12), 1.0)
    assert fate is Offer.ACCEPTED and len(closed) == 1
    assert closed[0].stamp_ns == 0 and closed[0].present.tolist() == [0, 1, 2]
    assert closed[0].rows[:, 0].tolist() == [10.0, 11.0, 12.0]
    # The new run goes on as any run.
    for i in range(3):
        fate, closed = c.offer(i, 100, row(i), 1.0)
    assert fate is Offer.ACCEPTED and closed[0].stamp_ns == 100


def test_robots_going_back_to_different_stamps_stay_rejected():
    c = PoseCollector(2, timeout=1.0)
    for stamp in (0, 100, 200):
        c.offer(0, stamp, row(0), 0.0)
        c.offer(1, stamp, row(1), 0.0)
    assert c.offer(0, 50, row(0), 1.0)[0] is Offer.BACKWARDS
    assert c.offer(1, 60, row(1), 1.0)[0] is Offer.BACKWARDS
    assert c.offer(0, 60, row(0), 1.0)[0] is Offer.RESTART  # now two robots agree on 60
    assert c.restarts == 1


def test_a_frame_taken_at_once_equals_its_poses_joined_one_by_one():
    """offer_frame takes a frame in one step where it can, and pose by pose otherwise."""
    rng = np.random.default_rng(5)
    for trial in range(200):
        n = int(rng.integers(2, 7))
        a = PoseCollector(n, timeout=0.5, max_ahead_ns=1000)
        b = PoseCollector(n, timeout=0.5, max_ahead_ns=1000)
        b._fast = False
        for k in range(12):
            stamp = int(rng.choice([k * 100, k * 100 - 150, 5000 + k, k * 100]))
            robots = np.sort(rng.choice(n, size=int(rng.integers(1, n + 1)), replace=False))
            rows = rng.normal(size=(robots.size, 6))
            now = 0.1 * k
            fates, closed = a.offer_frame(robots, stamp, rows, now)
            want_fates, want_closed = b.offer_frame(robots, stamp, rows, now)
            assert fates == want_fates, (trial, k)
            assert [(c.stamp_ns, c.present.tolist(), c.stale.tolist(), c.newly_absent)
                    for c in closed] == \
                [(c.stamp_ns, c.present.tolist(), c.stale.tolist(), c.newly_absent)
                 for c in want_closed], (trial, k)
            for c, w in zip(closed, want_closed):
                np.testing.assert_array_equal(c.rows, w.rows)
            if rng.random() < 0.3:
                pa, pb = a.poll(now + 1.0), b.poll(now + 1.0)
                assert (pa is None) == (pb is None)
                if pa is not None:
                    assert pa.present.tolist() == pb.present.tolist()
            assert a.absent == b.absent and a.last_closed == b.last_closed


def test_offline_a_frame_equals_its_poses_offered_one_by_one():
    rng = np.random.default_rng(6)
    for _trial in range(50):
        n = int(rng.integers(2, 7))
        a = PoseCollector(n, timeout=0.0, max_ahead_ns=2**62, skip_absent=False)
        b = PoseCollector(n, timeout=0.0, max_ahead_ns=2**62, skip_absent=False)
        for k in range(12):
            stamp = int(rng.choice([k * 100, k * 100 - 150, k * 100]))
            robots = np.sort(rng.choice(n, size=int(rng.integers(1, n + 1)), replace=False))
            rows = rng.normal(size=(robots.size, 6))
            fates, closed = a.offer_frame(robots, stamp, rows, 0.0)
            want = [b.offer(i, stamp, r, 0.0) for i, r in zip(robots.tolist(), rows)]
            assert fates == [f for f, _ in want]
            assert [c.stamp_ns for c in closed] == [c.stamp_ns for _, m in want for c in m]


def test_negative_stamps_are_stamps_like_any_other():
    # A stamp before 1970 (negative sec) must not look older than "no pose yet".
    c = PoseCollector(2, timeout=1.0)
    assert c.offer(0, -150, row(0), 0.0)[0] is Offer.ACCEPTED
    fate, closed = c.offer(1, -150, row(1), 0.0)
    assert fate is Offer.ACCEPTED and closed[0].stamp_ns == -150
    # Going back together to an earlier negative stamp is a new run, not a loop.
    assert c.offer(0, -300, row(0), 0.0)[0] is Offer.BACKWARDS
    assert c.offer(1, -300, row(1), 0.0)[0] is Offer.RESTART


T_NS = 33_000_000


def _steps(c, k_range, skew, rng, skewed=(3,)):
    """Offer per-robot poses of steps k, robots in random order, `skewed` ones `skew` ahead.

    Return the sets closed and the skewed robots' fates.
    """
    sets, fates = [], []
    for k in k_range:
        for i in rng.permutation(c.num_robots).tolist():
            stamp = k * T_NS + (skew if i in skewed else 0)
            fate, closed = c.offer(i, stamp, row(i), 0.001 * k)
            sets += closed
            if i in skewed:
                fates.append(fate)
    return sets, fates


@pytest.mark.parametrize('skew_s', [1.0, 5.0, 0.5 * T_NS * 1e-9])
def test_one_robots_clock_ahead_costs_only_that_robot(skew_s):
    """Item 1 of issue 19: robot 3's stamps 1 s or 5 s ahead (inside max_ahead)."""
    rng = np.random.default_rng(1)
    c = PoseCollector(6, timeout=0.2, max_ahead_ns=10_000_000_000)
    skew = int(round(skew_s * 1e9))
    # No time-out ever fires (no poll): the sets close by completion or supersession.
    sets, fates = _steps(c, range(1, 61), skew, rng)
    steps = [s for s in sets if s.present.size >= 2]
    good = [0, 1, 2, 4, 5]
    assert [s.stamp_ns for s in steps][-59:] == [k * T_NS for k in range(2, 61)]
    assert all(s.present.tolist() == good and s.stale.tolist() == [3] for s in steps[1:])
    assert c.absent == [3]
    # The skewed robot is named once the swarm overtook its first pose ahead.
    assert set(fates[5:]) == {Offer.SKEWED}


def test_two_robots_on_one_wrong_clock_cannot_move_the_swarm():
    """Stamps forged on two robots at once (the same skew) are two of six: no quorum."""
    rng = np.random.default_rng(2)
    c = PoseCollector(6, timeout=0.2)
    sets, fates = _steps(c, range(1, 31), 5_000_000_000, rng, skewed=(3, 4))
    steps = [s for s in sets if s.present.size >= 2]
    assert [s.stamp_ns for s in steps][-29:] == [k * T_NS for k in range(2, 31)]
    assert all(s.present.tolist() == [0, 1, 2, 5] for s in steps[1:])
    assert Offer.SKEWED in fates and c.restarts == 0


def test_two_robots_going_back_together_of_six_are_no_new_run():
    c = PoseCollector(6, timeout=0.2)
    for k in range(1, 4):
        for i in range(6):
            c.offer(i, k * T_NS, row(i), 0.0)
    assert c.last_closed == 3 * T_NS
    assert c.offer(3, T_NS, row(3), 0.0)[0] is Offer.BACKWARDS
    assert c.offer(4, T_NS, row(4), 0.0)[0] is Offer.BACKWARDS
    assert c.restarts == 0
    for i in range(6):
        fate, closed = c.offer(i, 4 * T_NS, row(i), 0.0)
    assert closed[-1].stamp_ns == 4 * T_NS and closed[-1].present.tolist() == list(range(6))
    # A quorum going back (a restarted simulator's step 0) is a new run.
    for i in range(3):
        assert c.offer(i, 0, row(i), 0.0)[0] is Offer.BACKWARDS
    assert c.offer(3, 0, row(3), 0.0)[0] is Offer.RESTART and c.restarts == 1


def test_a_minority_still_reporting_is_decided_on_after_the_time_out():
    c = PoseCollector(6, timeout=0.2)
    c.offer(0, T_NS, row(0), 0.0)
    c.offer(1, T_NS, row(1), 0.0)
    assert c.poll(0.1) is None
    pose_set = c.poll(0.3)
    assert pose_set.present.tolist() == [0, 1] and pose_set.newly_absent == (2, 3, 4, 5)
    # Now two of six report: they are the quorum.
    c.offer(0, 2 * T_NS, row(0), 0.35)
    _fate, closed = c.offer(1, 2 * T_NS, row(1), 0.35)
    assert [s.stamp_ns for s in closed] == [2 * T_NS]


def _frames(c, stamps, now, n=6):
    out = []
    for stamp, t in zip(stamps, now):
        fates, closed = c.offer_frame(np.arange(n), stamp, np.tile(row(0), (n, 1)), t)
        out.append((fates[0], closed))
    return out


@pytest.mark.parametrize('forged', [10**15, 1_000_000_000, -10**15, 'backwards'])
def test_forged_frames_between_a_live_plants_never_move_its_time(forged):
    """Item 2 of issue 19: a frame's robots do not confirm its own jump."""
    c = PoseCollector(6, timeout=0.2)
    start = 1_800_000_000 * 10**9  # wall-clock stamps, as in realtime
    decided, fates = [], []
    for k in range(200):
        now = k * 0.033
        for fate, closed in _frames(c, [start + k * T_NS], [now]):
            decided += closed
            assert fate is Offer.ACCEPTED
        if k % 3 == 1:  # a forged frame after every third real one
            stamp = start + k * T_NS - 10 * T_NS * k if forged == 'backwards' else \
                start + forged if forged == 10**15 else forged
            for fate, closed in _frames(c, [stamp], [now + 0.01]):
                decided += closed
                fates.append(fate)
    assert [s.stamp_ns for s in decided] == [start + k * T_NS for k in range(200)]
    assert c.restarts == 0 and Offer.ACCEPTED not in fates


def test_one_frame_back_in_time_is_no_decision_and_no_new_run():
    c = PoseCollector(6, timeout=0.2)
    _frames(c, [k * T_NS + 10**18 for k in range(5)], [0.033 * k for k in range(5)])
    (fate, closed), = _frames(c, [-10**15], [0.2])
    assert fate is Offer.BACKWARDS and closed == [] and c.restarts == 0
    # Even once the plant is silent: one frame never confirms itself.
    (fate, closed), = _frames(c, [-10**15], [5.0])
    assert fate is Offer.BACKWARDS and c.restarts == 0


def test_a_restarted_plant_is_followed_once_its_frames_agree():
    """Lockstep: the new plant's step 0, published again after resend_period."""
    c = PoseCollector(6, timeout=5.0)
    _frames(c, [k * T_NS for k in range(100)], [0.01 * k for k in range(100)])
    assert c.last_closed == 99 * T_NS
    # The plant stopped at 1 s; its successor publishes step 0 from 3 s on, every 0.5 s.
    out = _frames(c, [0] * 8, [3.0 + 0.5 * j for j in range(8)])
    fates = [fate for fate, _ in out]
    # Taken once three agree and the old run has been silent for the time-out (> 6 s).
    assert fates == [Offer.BACKWARDS] * 6 + [Offer.RESTART, Offer.DUPLICATE]
    assert [s.stamp_ns for s in out[6][1]] == [0] and c.restarts == 1
    _frames(c, [T_NS], [7.1])
    assert c.last_closed == T_NS


def test_a_frame_far_ahead_inside_max_ahead_is_held_until_frames_agree():
    c = PoseCollector(6, timeout=0.2)
    start = 1_800_000_000 * 10**9
    _frames(c, [start + k * T_NS for k in range(10)], [0.033 * k for k in range(10)])
    assert c.frame_hold_ns == 8 * T_NS
    # A forged frame 5 s ahead while the plant is live: held, then dropped by the plant's.
    (fate, _), = _frames(c, [start + 5 * 10**9], [0.31])
    assert fate is Offer.HELD
    _frames(c, [start + 10 * T_NS], [0.33])
    assert c.last_closed == start + 10 * T_NS
    # The plant itself stalls 0.5 s: its next frames agree, and the swarm follows.
    later = [start + 25 * T_NS + j * T_NS for j in range(4)]
    out = _frames(c, later, [0.83 + 0.033 * j for j in range(4)])
    assert [f for f, _ in out] == [Offer.HELD, Offer.HELD, Offer.ACCEPTED, Offer.ACCEPTED]
    assert c.last_closed == later[-1]


def test_silent_says_whether_the_current_run_still_delivers():
    c = PoseCollector(6, timeout=0.2)
    assert c.silent(0.0)
    _frames(c, [T_NS], [1.0])
    assert not c.silent(1.1) and c.silent(1.3)
    _frames(c, [T_NS], [1.3])          # a duplicate: the plant is still there
    assert not c.silent(1.4)
