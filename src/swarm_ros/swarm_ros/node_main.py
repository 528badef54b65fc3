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

"""The one console entry point of every swarm node (thin glue).

``--help`` explains the node; a bad parameter or a bad ROS argument stops it with one
line naming what was wrong (exit status 2). SIGINT and SIGTERM stop it in every phase:

- during start-up (``rclpy.init``, building the node, e.g. its subscriptions) the signal
  interrupts it at once with one line, and the process exits without collecting the
  half-built node; if the start-up is stuck in a call that does not return, it exits
  `STARTUP_EXIT_S` after the signal anyway;
- while it runs, the node stops after the callback in progress, and its ``close()`` (if
  it has one, e.g. the recorder's bag) runs before the node is destroyed; a node with a
  ``linger_after_signal()`` first goes on for the seconds it returns, until it is done
  (the recorder, once its plant finished, to complete the bag); a second signal
  interrupts a callback that does not return, or that lingering;
- while it closes, a second signal exits at once.

After ``close()`` the DDS teardown gets `TEARDOWN_S` (`SIGNAL_TEARDOWN_S` once a signal
asked the node to stop): destroying thousands of entities takes seconds, and a Fast DDS
2.14 shutdown lock (seen here once in the restart tests) can hang it; the process then
exits without it.

A start-up that takes longer than `PROGRESS_S` says every `PROGRESS_S` that it is still
starting, with the process's memory.
"""

from __future__ import annotations

import os
import signal
import socket
import sys
import threading
import time
from typing import Callable, Sequence

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from swarm_core.params import SwarmClfError
from swarm_ros.executors import make_executor
from swarm_ros.ros_params import help_text, Spec, wants_help

__all__ = ['PROGRESS_S', 'SIGNAL_TEARDOWN_S', 'STARTUP_EXIT_S', 'StopRequested',
           'TEARDOWN_S', 'run_node']

#: Wall time the ROS teardown (destroying the node, shutting rclpy down) may take [s].
TEARDOWN_S = 10.0
#: The same once a signal asked the node to stop [s].
SIGNAL_TEARDOWN_S = 2.0
#: Wall time after a signal during start-up by which the process has exited [s].
STARTUP_EXIT_S = 2.0
#: Period of the "still starting" line during a long start-up [s].
PROGRESS_S = 5.0

_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequested(KeyboardInterrupt):
    """SIGINT or SIGTERM, raised where the node cannot just be asked to stop.

    Attributes:
        signum: The signal.

    """

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _memory_mb() -> str:
    """Return the resident memory of this process, e.g. ``'812 MB'`` ('' if unknown)."""
    try:
        with open('/proc/self/statm', encoding='ascii') as statm:
            pages = int(statm.read().split()[1])
    except (OSError, ValueError, IndexError):
        return ''
    return f'{pages * os.sysconf("SC_PAGE_SIZE") / 2**20:.0f} MB'


class _Signals:
    """SIGINT and SIGTERM by phase (see the module docstring).

    The Python handler runs in the main thread between two bytecodes; the C handler
    also writes each signal to a socket (``signal.set_wakeup_fd``) that a watcher
    thread reads, so the process answers even while the main thread is stuck in one
    call. The watcher also prints the progress of a long start-up.
    """

    def __init__(self, name: str) -> None:
        self.name = name
        self.phase = 'starting'
        self.received: list[int] = []
        self.code = 0
        self._started = time.monotonic()
        self._seen = 0
        #: True once a signal stopped the start-up.
        self.startup_stopped = False
        self._armed = False
        self._closing_from = 0
        self._previous = {s: signal.getsignal(s) for s in _SIGNALS}
        self._reader, self._writer = socket.socketpair()
        self._writer.setblocking(False)
        self._previous_fd = signal.set_wakeup_fd(self._writer.fileno(),
                                                 warn_on_full_buffer=False)
        for signum in _SIGNALS:
            signal.signal(signum, self._handler)
        self._watcher = threading.Thread(target=self._watch, name='signals', daemon=True)
        self._watcher.start()

    def _handler(self, signum: int, _frame: object) -> None:
        self.received.append(signum)
        if self.phase == 'starting':
            self.startup_stopped = True
            self.phase = 'stopping'  # a further signal must not interrupt the teardown
            raise StopRequested(signum)
        if self.phase == 'running' and len(self.received) > 1:
            self.phase = 'stopping'
            raise StopRequested(signum)

    def _watch(self) -> None:
        self._reader.settimeout(PROGRESS_S)
        while True:
            try:
                data = self._reader.recv(16)
            except socket.timeout:
                if self.phase == 'starting':
                    self._say(f'still starting after {time.monotonic() - self._started:.0f} s'
                              f' ({_memory_mb()}); SIGINT or SIGTERM stops it')
                continue
            except OSError:
                return  # closed
            if not data:
                return
            for signum in data:
                if signum not in _SIGNALS:
                    continue
                self._seen += 1
                if (self.phase == 'starting' or self.startup_stopped) and not self._armed:
                    # Whatever the main thread is doing, the process is gone by then.
                    self._armed = True
                    timer = threading.Timer(STARTUP_EXIT_S, self._exit_stuck_startup,
                                            (signum,))
                    timer.daemon = True
                    timer.start()
                elif self.phase == 'closing' and self._seen > max(1, self._closing_from):
                    # A second signal, and one that came after the closing began.
                    self._say(f'{signal.Signals(signum).name} again while closing: exiting now')
                    os._exit(self.code)

    def _exit_stuck_startup(self, signum: int) -> None:
        self._say(f'stopped by {signal.Signals(signum).name} during start-up; the start-up '
                  f'did not return within {STARTUP_EXIT_S:g} s: exiting without it')
        os._exit(self.code)

    def _say(self, text: str) -> None:
        print(f'{self.name}: {text}', file=sys.stderr, flush=True)

    def started(self) -> None:
        """Enter the running phase: a first signal now only asks the loop to stop."""
        self.phase = 'running'

    def closing(self, code: int) -> None:
        """Enter the closing phase, which exits with `code` if hurried."""
        self.code = code
        self._closing_from = len(self.received)  # their handlers have all run by now
        self.phase = 'closing'

    def interrupted(self, stop: StopRequested) -> None:
        """Say why the node stopped before it ran, or while a callback did not return."""
        what = signal.Signals(stop.signum).name
        if self.startup_stopped:
            self._say(f'stopped by {what} during start-up, after '
                      f'{time.monotonic() - self._started:.1f} s')
        else:
            self._say(f'stopped by a second {what} during a callback')

    def restore(self) -> None:
        """Put back the handlers and the wakeup fd that were there before."""
        signal.set_wakeup_fd(self._previous_fd)
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._reader.shutdown(socket.SHUT_RDWR)  # wakes the watcher, which then returns
        self._watcher.join(timeout=1.0)
        self._writer.close()
        self._reader.close()


def run_node(make_node: Callable[[], Node], *, package: str, name: str, doc: str,
             specs: dict[str, Spec], args: Sequence[str] | None = None) -> int:
    """Run a node until it is done (``node.done``), stopped by a signal, or ROS ends.

    Args:
        make_node: Builds the node (after rclpy.init).
        package: Its package, for the usage line.
        name: Its executable name.
        doc: Its description (the module docstring).
        specs: Its parameters, for --help.
        args: Command-line arguments (default: sys.argv).

    Returns:
        The exit status: 0 (also when a signal stopped it), 2 when the node could not
        start, else the node's own ``exit_code`` if it has one (1: it finished but failed
        at its job).

    """
    if wants_help(args):
        print(help_text(package, name, doc, specs))
        return 0
    signals = _Signals(name)
    try:
        return _run(make_node, name, args, signals)
    finally:
        signals.restore()


def _run(make_node: Callable[[], Node], name: str, args: Sequence[str] | None,
         signals: _Signals) -> int:
    node = None
    executor = None
    code = 0
    try:
        try:
            rclpy.init(args=None if args is None else list(args),
                       signal_handler_options=SignalHandlerOptions.NO)
        except Exception as exc:  # noqa: BLE001 - e.g. a bad --params-file: say it, no trace
            print(f'{name}: cannot start ROS: {exc}', file=sys.stderr)
            return 2
        node = make_node()
        executor = make_executor()
        executor.add_node(node)
        signals.started()
        while rclpy.ok() and not signals.received and not getattr(node, 'done', False):
            executor.spin_once(timeout_sec=0.1)
        # A node with work that must not be cut (a recorder whose plant finished, stopped
        # by a launch that shuts down when the plant exits) finishes it first; a second
        # signal still stops it at once.
        linger = getattr(node, 'linger_after_signal', None)
        if signals.received and linger is not None:
            end = time.monotonic() + linger()
            while rclpy.ok() and not getattr(node, 'done', False) and time.monotonic() < end:
                executor.spin_once(timeout_sec=0.1)
    except StopRequested as stop:
        signals.interrupted(stop)
    except ExternalShutdownException:
        pass
    except (SwarmClfError, ValueError, ParameterException) as exc:
        print(f'{name}: {exc}', file=sys.stderr)
        code = 2
    finally:
        signals.closing(code)
        if node is not None:
            close = getattr(node, 'close', None)
            if close is not None:
                close()
        # A node that finished but failed at its job says so (e.g. a recorder that missed
        # steps).
        code = code or int(getattr(node, 'exit_code', 0) or 0)
        # What the node owns is closed; the DDS teardown can hang in a Fast DDS 2.14 lock
        # (destroy_participant spinning in set_listener while a discovery thread waits),
        # and destroying thousands of entities one by one takes seconds (about 4 s for
        # 8000 subscriptions): it gets TEARDOWN_S, or SIGNAL_TEARDOWN_S once a signal
        # asked the node to stop, before the process exits anyway.
        bound = SIGNAL_TEARDOWN_S if signals.received else TEARDOWN_S
        watchdog = threading.Timer(bound, _exit_after_hung_teardown, (name, code, bound))
        watchdog.daemon = True
        watchdog.start()
        if executor is not None:
            # Let go of the entities it holds, so that they are destroyed here, under the
            # watchdog, and not when the executor is collected.
            executor.shutdown(timeout_sec=0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        watchdog.cancel()
        if signals.startup_stopped:
            # The half-built node owns nothing to close, but collecting its thousands of
            # entities (at the latest when the interpreter ends) takes seconds: skip it.
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(code)
    return code


def _exit_after_hung_teardown(name: str, code: int, bound: float) -> None:
    print(f'{name}: the DDS teardown did not finish within {bound:g} s (thousands of '
          'entities, or a known Fast DDS shutdown lock); exiting without it',
          file=sys.stderr, flush=True)
    os._exit(code)
