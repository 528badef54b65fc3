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

"""ROS domain ids that no other process on this machine uses, each held by a lock file.

A holder takes an exclusive ``flock`` on ``/tmp/swarm_clf_ros_domains/<id>.lock`` and
keeps it for as long as its file descriptor is open: until `DomainLease.release` or the
end of the process, however it ends (the kernel drops the lock of a killed process, so
no lock outlives its holder). Ids are tried from `FIRST_DOMAIN` to `LAST_DOMAIN`; an id
that another holder has locked is skipped, and so is an id whose DDS ports some process
on this machine has bound without taking a lock (a ROS process started by hand).

From the command line, hold a domain and run a command on it::

    python -m swarm_ros.domains -- python -m pytest test
    python -m swarm_ros.domains --if-unset -- make demo   # a caller's ROS_DOMAIN_ID wins

The command replaces the wrapper (exec) and inherits the lock, so the domain is held for
exactly as long as the command runs. Pure Python: no rclpy import.
"""

from __future__ import annotations

import argparse
import fcntl
import os
from pathlib import Path
import sys
from typing import Any, Sequence

__all__ = [
    'DOMAIN_PORT_GAIN', 'DomainLease', 'FIRST_DOMAIN', 'LAST_DOMAIN', 'LOCK_DIR',
    'NoFreeDomainError', 'domain_ports', 'hold_domain', 'hold_process_domain', 'is_held',
    'main', 'udp_ports_in_use',
]

#: Folder of the lock files, shared by every user of the machine (like /tmp itself).
LOCK_DIR = Path('/tmp/swarm_clf_ros_domains')

#: First id tried: 0 is the domain of every ROS process that sets none.
FIRST_DOMAIN = 1

#: Last id tried. With the default DDS ports, ids 0..101 keep every port below Linux's
#: ephemeral range (32768..60999), as the ROS 2 Jazzy docs' "About Domain ID" derives.
LAST_DOMAIN = 101

#: The RTPS default port mapping (port base PB, domain gain DG): domain d owns the ports
#: PB + DG * d ... PB + DG * (d + 1) - 1 (discovery and user traffic of its participants).
DOMAIN_PORT_BASE = 7400
DOMAIN_PORT_GAIN = 250

ENV_VAR = 'ROS_DOMAIN_ID'

# Leases that `hold_process_domain` keeps for the lifetime of the process.
_PROCESS_LEASES: list[DomainLease] = []


class NoFreeDomainError(RuntimeError):
    """Every domain id of the range is held or in use."""


class DomainLease:
    """A domain id held through an exclusive lock on its lock file.

    Attributes:
        domain_id: The held id.
        path: The lock file.
        fd: The open descriptor that holds the lock (-1 once released).

    """

    def __init__(self, domain_id: int, path: Path, fd: int) -> None:
        """Wrap an open, locked descriptor (use `hold_domain` to get one)."""
        self.domain_id = domain_id
        self.path = path
        self.fd = fd

    @property
    def held(self) -> bool:
        """Return True until the lease is released."""
        return self.fd >= 0

    def release(self) -> None:
        """Give the id back (a second call does nothing)."""
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1

    def __enter__(self) -> DomainLease:
        """Return the lease itself."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Release the lease."""
        self.release()

    def __repr__(self) -> str:
        """Return the id, the file and whether it is still held."""
        state = 'held' if self.held else 'released'
        return f'DomainLease({self.domain_id}, {str(self.path)!r}, {state})'


def domain_ports(domain_id: int) -> range:
    """Return the UDP ports that DDS uses for `domain_id` with the default port mapping."""
    start = DOMAIN_PORT_BASE + DOMAIN_PORT_GAIN * domain_id
    return range(start, start + DOMAIN_PORT_GAIN)


def udp_ports_in_use() -> set[int]:
    """Return the local UDP ports bound in this network namespace (Linux /proc/net).

    An empty set where /proc/net is not readable.
    """
    ports: set[int] = set()
    for table in ('/proc/net/udp', '/proc/net/udp6'):
        try:
            lines = Path(table).read_text(encoding='ascii').splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            if len(fields) > 1 and ':' in fields[1]:
                ports.add(int(fields[1].rsplit(':', 1)[1], 16))
    return ports


def _lock_dir(lock_dir: Path | str | None) -> Path:
    folder = Path(LOCK_DIR if lock_dir is None else lock_dir)
    if not folder.is_dir():
        try:
            folder.mkdir(parents=True)
            # Every user of the machine may add lock files, none may remove another's.
            os.chmod(folder, 0o1777)
        except FileExistsError:
            pass
    return folder


def _try_lock(folder: Path, domain_id: int) -> DomainLease | None:
    path = folder / f'{domain_id}.lock'
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o666)
    except PermissionError:
        # Another user's file: flock needs no write access.
        try:
            fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW)
        except OSError:
            return None
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return None
    try:
        os.fchmod(fd, 0o666)  # Other users may write their pid next time (umask aside).
    except OSError:
        pass
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f'{os.getpid()}\n'.encode(), 0)
    except OSError:
        pass  # The lock is what counts; the pid is only for people looking.
    return DomainLease(domain_id, path, fd)


def hold_domain(*, first: int = FIRST_DOMAIN, last: int = LAST_DOMAIN,
                lock_dir: Path | str | None = None, check_ports: bool = True) -> DomainLease:
    """Hold the lowest domain id in ``first..last`` that nobody holds or uses.

    Args:
        first: First id to try.
        last: Last id to try (inclusive).
        lock_dir: Folder of the lock files (default `LOCK_DIR`).
        check_ports: Also skip ids whose DDS ports a process has bound.

    Returns:
        The lease; the id stays held until it is released or the process ends.

    Raises:
        NoFreeDomainError: Every id of the range is held or in use.
        ValueError: The range is empty or outside 0..232.

    """
    if not 0 <= first <= last <= 232:
        raise ValueError(f'domain range {first}..{last}: need 0 <= first <= last <= 232')
    folder = _lock_dir(lock_dir)
    busy = udp_ports_in_use() if check_ports else set()
    for domain_id in range(first, last + 1):
        if busy and not busy.isdisjoint(domain_ports(domain_id)):
            continue
        lease = _try_lock(folder, domain_id)
        if lease is not None:
            return lease
    raise NoFreeDomainError(
        f'every ROS domain {first}..{last} is held (lock files in {folder}) or in use')


def is_held(domain_id: int, *, lock_dir: Path | str | None = None) -> bool:
    """Return True when some holder (this process included) has locked `domain_id`."""
    lease = _try_lock(_lock_dir(lock_dir), domain_id)
    if lease is None:
        return True
    lease.release()
    return False


def hold_process_domain(*, keep_caller: bool = True,
                        **kwargs: Any) -> DomainLease | None:
    """Hold a domain for the rest of this process and export it as ROS_DOMAIN_ID.

    Args:
        keep_caller: When ROS_DOMAIN_ID is already set (not empty), keep it and hold
            nothing.
        **kwargs: Passed to `hold_domain`.

    Returns:
        The lease, or None when the caller's ROS_DOMAIN_ID is kept.

    Raises:
        NoFreeDomainError: No id is free.

    """
    if keep_caller and os.environ.get(ENV_VAR, ''):
        return None
    lease = hold_domain(**kwargs)
    _PROCESS_LEASES.append(lease)
    os.environ[ENV_VAR] = str(lease.domain_id)
    return lease


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``python -m swarm_ros.domains``."""
    parser = argparse.ArgumentParser(
        prog='python -m swarm_ros.domains',
        description='Hold a ROS domain that no other process on this machine uses and run '
                    'COMMAND on it (ROS_DOMAIN_ID set); the domain is held until COMMAND '
                    'ends.',
        epilog='example: python -m swarm_ros.domains -- python -m pytest test')
    parser.add_argument('--if-unset', action='store_true',
                        help='when ROS_DOMAIN_ID is already set, run COMMAND with it as it '
                             'is and hold nothing')
    parser.add_argument('--first', type=int, default=FIRST_DOMAIN,
                        help=f'first domain id to try ({FIRST_DOMAIN})')
    parser.add_argument('--last', type=int, default=LAST_DOMAIN,
                        help=f'last domain id to try ({LAST_DOMAIN})')
    parser.add_argument('--lock-dir', default=str(LOCK_DIR),
                        help=f'folder of the lock files ({LOCK_DIR})')
    parser.add_argument('command', nargs=argparse.REMAINDER,
                        help='the command to run, after --')
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Hold a domain, then exec the command with ROS_DOMAIN_ID set (returns on error only).

    Returns:
        2 for bad arguments or no free domain, 127 when the command cannot be run.

    """
    parser = build_parser()
    args = parser.parse_args(argv)
    command = args.command[1:] if args.command[:1] == ['--'] else args.command
    if not command:
        parser.print_usage(sys.stderr)
        print(f'{parser.prog}: error: no COMMAND given (after --)', file=sys.stderr)
        return 2
    env = dict(os.environ)
    if not (args.if_unset and env.get(ENV_VAR, '')):
        try:
            lease = hold_domain(first=args.first, last=args.last, lock_dir=args.lock_dir)
        except (NoFreeDomainError, ValueError) as exc:
            print(f'{parser.prog}: {exc}', file=sys.stderr)
            return 2
        # The command inherits the locked descriptor: the lock lives as long as it does.
        os.set_inheritable(lease.fd, True)
        env[ENV_VAR] = str(lease.domain_id)
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        os.execvpe(command[0], command, env)
    except OSError as exc:
        print(f'{parser.prog}: cannot run {command[0]}: {exc}', file=sys.stderr)
        return 127
    return 0  # not reached: exec does not return


if __name__ == '__main__':
    sys.exit(main())
