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

"""Domain ids held by lock files: exclusive, reused once released, skipped when in use."""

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


def test_an_id_held_by_another_process_is_skipped_until_it_ends(tmp_path):
    holder = subprocess.Popen(
        wrapper(tmp_path, '--first', '3', '--last', '3', '--', sys.executable, '-c',
                REPORT_AND_WAIT),
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env_without_domain())
    try:
        assert holder.stdout.readline().strip() == '3'
        assert is_held(3, lock_dir=tmp_path)
        with hold_domain(first=3, last=4, lock_dir=tmp_path, check_ports=False) as lease:
            assert lease.domain_id == 4
        # SIGKILL, the end no code of its own sees: the kernel drops the lock.
        holder.send_signal(signal.SIGKILL)
        holder.wait(timeout=30)
        assert not is_held(3, lock_dir=tmp_path)
        with hold_domain(first=3, last=4, lock_dir=tmp_path, check_ports=False) as lease:
            assert lease.domain_id == 3
    finally:
        holder.kill()
        holder.wait(timeout=30)
        holder.stdin.close()
        holder.stdout.close()


def test_an_id_whose_dds_ports_are_bound_is_skipped(tmp_path):
    busy = domains.udp_ports_in_use()
    free = [d for d in range(1, 100)
            if busy.isdisjoint(domains.domain_ports(d))
            and busy.isdisjoint(domains.domain_ports(d + 1))]
    d = free[0]
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        # A participant's unicast port, as a ROS process that took no lock binds it.
        sock.bind(('127.0.0.1', domains.domain_ports(d)[10]))
        with hold_domain(first=d, last=d + 1, lock_dir=tmp_path) as lease:
            assert lease.domain_id == d + 1
        with hold_domain(first=d, last=d + 1, lock_dir=tmp_path, check_ports=False) as lease:
            assert lease.domain_id == d
    with hold_domain(first=d, last=d + 1, lock_dir=tmp_path) as lease:
        assert lease.domain_id == d


def test_the_wrapper_exports_the_held_id_and_passes_the_exit_status(tmp_path):
    env = dict(os.environ, ROS_DOMAIN_ID='42')
    with hold_domain(first=1, last=1, lock_dir=tmp_path, check_ports=False):
        # A caller's ROS_DOMAIN_ID does not count without --if-unset: a free id is held.
        done = run_wrapper(tmp_path, '--first', '1', '--last', '2', '--', sys.executable,
                           '-c', 'import os; print(os.environ["ROS_DOMAIN_ID"]); exit(3)',
                           env=env)
    assert (done.returncode, done.stdout.strip()) == (3, '2')
    assert not is_held(2, lock_dir=tmp_path)


def test_the_wrapper_keeps_a_callers_id_with_if_unset(tmp_path):
    code = 'import os; print(os.environ["ROS_DOMAIN_ID"])'
    env = dict(os.environ, ROS_DOMAIN_ID='42')
    done = run_wrapper(tmp_path, '--if-unset', '--', sys.executable, '-c', code, env=env)
    assert (done.returncode, done.stdout.strip()) == (0, '42')
    assert not (tmp_path / '42.lock').exists() and not list(tmp_path.glob('*.lock'))
    done = run_wrapper(tmp_path, '--if-unset', '--first', '9', '--', sys.executable, '-c',
                       code, env=env_without_domain())
    assert (done.returncode, done.stdout.strip()) == (0, '9')


def test_the_wrapper_refuses_what_it_cannot_run(tmp_path):
    done = run_wrapper(tmp_path)
    assert done.returncode == 2 and 'no COMMAND' in done.stderr
    done = run_wrapper(tmp_path, '--', str(tmp_path / 'no_such_program'))
    assert done.returncode == 127 and 'cannot run' in done.stderr
    with hold_domain(first=5, last=5, lock_dir=tmp_path, check_ports=False):
        done = run_wrapper(tmp_path, '--first', '5', '--last', '5', '--', 'true')
    assert done.returncode == 2 and 'is held' in done.stderr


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
