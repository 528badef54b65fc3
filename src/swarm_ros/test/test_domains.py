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

"""Domain ids held by lock files: exclusive, reused once released, skipped when in use.

Each test holds its lock files in its own folder (tmp_path), so other holders on the
machine cannot take its ids from it. Where a test lets the wrapper check DDS ports (the
wrapper always does), it tests ids that `reserve` found free at the time and holds in the
machine's lock folder for the whole test: no other holder starts a graph on them, and no
process had bound their ports.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys

import pytest
from swarm_ros import domains
from swarm_ros.domains import hold_domain, is_held, NoFreeDomainError

# Prints the ROS_DOMAIN_ID it got, then waits until its stdin closes.
REPORT_AND_WAIT = ('import os, sys; print(os.environ["ROS_DOMAIN_ID"], flush=True); '
                   'sys.stdin.read()')


def wrapper(lock_dir, *args: str) -> list[str]:
    return [sys.executable, '-m', 'swarm_ros.domains', '--lock-dir', str(lock_dir), *args]


def run_wrapper(lock_dir, *args: str, env=None) -> subprocess.CompletedProcess:
    return subprocess.run(wrapper(lock_dir, *args), capture_output=True, text=True,
                          timeout=60, env=env)


def env_without_domain() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if k != 'ROS_DOMAIN_ID'}


@pytest.fixture
def reserve():
    """Give the test a function of count: that many consecutive ids, free now, held to its end.

    Held through swarm_ros.domains in the machine's lock folder, with its port check, from
    the top of the range down (other holders take the lowest free id first).
    """
    held: list[domains.DomainLease] = []

    def take(count: int) -> list[int]:
        for start in range(domains.LAST_DOMAIN - count + 1, domains.FIRST_DOMAIN - 1, -1):
            leases = []
            for d in range(start, start + count):
                try:
                    leases.append(hold_domain(first=d, last=d))
                except NoFreeDomainError:
                    break
            if len(leases) == count:
                held.extend(leases)
                return [lease.domain_id for lease in leases]
            for lease in leases:
                lease.release()
        pytest.fail(f'no {count} consecutive ROS domains are free on this machine')

    yield take
    for lease in held:
        lease.release()


def test_two_holders_never_get_the_same_id(tmp_path):
    leases = [hold_domain(lock_dir=tmp_path, check_ports=False) for _ in range(5)]
    ids = [lease.domain_id for lease in leases]
    assert ids == [1, 2, 3, 4, 5]
    assert all(is_held(i, lock_dir=tmp_path) for i in ids)
    for lease in leases:
        lease.release()


def test_a_released_id_is_reused(tmp_path):
    first = hold_domain(lock_dir=tmp_path, check_ports=False)
    second = hold_domain(lock_dir=tmp_path, check_ports=False)
    first.release()
    assert not first.held and not is_held(first.domain_id, lock_dir=tmp_path)
    with hold_domain(lock_dir=tmp_path, check_ports=False) as again:
        assert again.domain_id == first.domain_id != second.domain_id
    assert not is_held(first.domain_id, lock_dir=tmp_path)
    second.release()


def test_a_full_range_is_refused_by_name(tmp_path):
    with hold_domain(first=7, last=7, lock_dir=tmp_path, check_ports=False):
        with pytest.raises(NoFreeDomainError, match=r'7\.\.7 is held'):
            hold_domain(first=7, last=7, lock_dir=tmp_path, check_ports=False)
    with pytest.raises(ValueError, match='0 <= first <= last <= 232'):
        hold_domain(first=5, last=4, lock_dir=tmp_path)
    with pytest.raises(ValueError):
        hold_domain(first=0, last=233, lock_dir=tmp_path)


def test_an_id_held_by_another_process_is_skipped_until_it_ends(tmp_path, reserve):
    (d,) = reserve(1)
    holder = subprocess.Popen(
        wrapper(tmp_path, '--first', str(d), '--last', str(d), '--', sys.executable, '-c',
                REPORT_AND_WAIT),
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env_without_domain())
    try:
        assert holder.stdout.readline().strip() == str(d)
        assert is_held(d, lock_dir=tmp_path)
        with hold_domain(first=d, last=d + 1, lock_dir=tmp_path, check_ports=False) as lease:
            assert lease.domain_id == d + 1
        # SIGKILL, the end no code of its own sees: the kernel drops the lock.
        holder.send_signal(signal.SIGKILL)
        holder.wait(timeout=30)
        assert not is_held(d, lock_dir=tmp_path)
        with hold_domain(first=d, last=d + 1, lock_dir=tmp_path, check_ports=False) as lease:
            assert lease.domain_id == d
    finally:
        holder.kill()
        holder.wait(timeout=30)
        holder.stdin.close()
        holder.stdout.close()


def test_an_id_whose_dds_ports_are_bound_is_skipped(tmp_path, reserve):
    d, _ = reserve(2)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        # A participant's unicast port, as a ROS process that took no lock binds it.
        sock.bind(('127.0.0.1', domains.domain_ports(d)[10]))
        with hold_domain(first=d, last=d + 1, lock_dir=tmp_path) as lease:
            assert lease.domain_id == d + 1
        with hold_domain(first=d, last=d + 1, lock_dir=tmp_path, check_ports=False) as lease:
            assert lease.domain_id == d
    with hold_domain(first=d, last=d + 1, lock_dir=tmp_path) as lease:
        assert lease.domain_id == d


def test_the_wrapper_exports_the_held_id_and_passes_the_exit_status(tmp_path, reserve):
    d, e = reserve(2)
    env = dict(os.environ, ROS_DOMAIN_ID='42')
    with hold_domain(first=d, last=d, lock_dir=tmp_path, check_ports=False):
        # A caller's ROS_DOMAIN_ID does not count without --if-unset: a free id is held.
        done = run_wrapper(tmp_path, '--first', str(d), '--last', str(e), '--',
                           sys.executable, '-c',
                           'import os; print(os.environ["ROS_DOMAIN_ID"]); exit(3)', env=env)
    assert (done.returncode, done.stdout.strip()) == (3, str(e))
    assert not is_held(e, lock_dir=tmp_path)


def test_the_wrapper_keeps_a_callers_id_with_if_unset(tmp_path, reserve):
    (d,) = reserve(1)
    code = 'import os; print(os.environ["ROS_DOMAIN_ID"])'
    env = dict(os.environ, ROS_DOMAIN_ID='42')
    done = run_wrapper(tmp_path, '--if-unset', '--', sys.executable, '-c', code, env=env)
    assert (done.returncode, done.stdout.strip()) == (0, '42')
    assert not (tmp_path / '42.lock').exists() and not list(tmp_path.glob('*.lock'))
    done = run_wrapper(tmp_path, '--if-unset', '--first', str(d), '--', sys.executable,
                       '-c', code, env=env_without_domain())
    assert (done.returncode, done.stdout.strip()) == (0, str(d))


def test_the_wrapper_refuses_what_it_cannot_run(tmp_path, reserve):
    (d,) = reserve(1)
    only_d = ('--first', str(d), '--last', str(d))
    done = run_wrapper(tmp_path)
    assert done.returncode == 2 and 'no COMMAND' in done.stderr
    done = run_wrapper(tmp_path, *only_d, '--', str(tmp_path / 'no_such_program'))
    assert done.returncode == 127 and 'cannot run' in done.stderr
    with hold_domain(first=d, last=d, lock_dir=tmp_path, check_ports=False):
        done = run_wrapper(tmp_path, *only_d, '--', 'true')
    assert done.returncode == 2 and f'{d}..{d} is held' in done.stderr


def test_hold_process_domain_exports_the_id_unless_the_caller_chose_one(
        tmp_path, monkeypatch):
    monkeypatch.setenv('ROS_DOMAIN_ID', '42')
    assert domains.hold_process_domain(lock_dir=tmp_path, check_ports=False) is None
    assert os.environ['ROS_DOMAIN_ID'] == '42'
    lease = domains.hold_process_domain(keep_caller=False, lock_dir=tmp_path,
                                        check_ports=False)
    try:
        assert os.environ['ROS_DOMAIN_ID'] == str(lease.domain_id) == '1'
        assert is_held(1, lock_dir=tmp_path)
    finally:
        lease.release()
