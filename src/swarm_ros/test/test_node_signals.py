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

"""run_node answers SIGINT and SIGTERM in every phase: start-up, running, closing.

Each case runs a small node through run_node in a subprocess, waits for the line that
says it reached the phase, signals it and checks that it exits, with one clear line,
within a bound that is generous for a loaded machine (an assertion of behaviour, not a
benchmark: before the fix a start-up never answered at all).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

#: Wall time within which a signalled process must be gone [s].
BOUND_S = 5.0

HEADER = textwrap.dedent("""
    import ctypes, sys, time
    from rclpy.node import Node
    from std_msgs.msg import Bool
    from swarm_ros import node_main

    def run(cls):
        sys.exit(node_main.run_node(cls, package='p', name='probe', doc='', specs={},
                                    args=['probe']))
""")

#: Start-up that builds subscriptions without end, as 100000 per-robot topics would.
ENDLESS_START = HEADER + textwrap.dedent("""
    class Endless(Node):
        def __init__(self):
            super().__init__('endless')
            print('building', flush=True)
            subs = []
            while True:
                subs.append(self.create_subscription(Bool, f'r_{len(subs)}', print, 1))
                time.sleep(0.005)

    run(Endless)
""")

#: Start-up stuck in one C call that no signal interrupts (a mutex locked twice).
STUCK_START = HEADER + textwrap.dedent("""
    class Stuck(Node):
        def __init__(self):
            super().__init__('stuck')
            libc = ctypes.CDLL(None)
            mutex = ctypes.create_string_buffer(64)  # zeros: PTHREAD_MUTEX_INITIALIZER
            libc.pthread_mutex_lock(mutex)
            print('building', flush=True)
            libc.pthread_mutex_lock(mutex)  # never returns, whatever the signal

    run(Stuck)
""")

#: Start-up that takes long: progress lines, every PROGRESS_S.
SLOW_START = HEADER + textwrap.dedent("""
    node_main.PROGRESS_S = 0.3

    class Slow(Node):
        def __init__(self):
            super().__init__('slow')
            print('building', flush=True)
            time.sleep(1.5)
            self.done = True

    run(Slow)
""")

#: A running node whose callback does not return; close() says it ran.
STUCK_CALLBACK = HEADER + textwrap.dedent("""
    class Busy(Node):
        def __init__(self):
            super().__init__('busy')
            self.create_timer(0.01, self.work)

        def work(self):
            print('building', flush=True)  # i.e. running, in the callback
            while True:
                time.sleep(0.01)

        def close(self):
            print('closed', flush=True)

    run(Busy)
""")

#: A running node whose close() hangs.
STUCK_CLOSE = HEADER + textwrap.dedent("""
    class Closing(Node):
        def __init__(self):
            super().__init__('closing')
            self.create_timer(0.01, lambda: print('building', flush=True))

        def close(self):
            print('closing', flush=True)
            time.sleep(60.0)

    run(Closing)
""")


def start(script):
    proc = subprocess.Popen([sys.executable, '-c', script], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()  # blocks until the node reached its phase
    assert line.strip() == 'building', proc.communicate()[1]
    return proc


def stop(proc, signum):
    """Send `signum`; return (seconds until exit, stdout after the first line, stderr)."""
    start = time.monotonic()
    proc.send_signal(signum)
    try:
        out, err = proc.communicate(timeout=30.0)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        pytest.fail(f'still running 30 s after {signal.Signals(signum).name}: {err}')
    return time.monotonic() - start, out, err


@pytest.mark.parametrize('signum', [signal.SIGTERM, signal.SIGINT])
def test_a_signal_during_start_up_stops_it_with_one_line(signum):
    proc = start(ENDLESS_START)
    time.sleep(0.5)  # well inside the construction
    took, _, err = stop(proc, signum)
    name = signal.Signals(signum).name
    assert proc.returncode == 0, err
    assert f'probe: stopped by {name} during start-up, after' in err
    assert 'Traceback' not in err
    assert took < BOUND_S


def test_a_start_up_stuck_in_one_call_exits_all_the_same():
    proc = start(STUCK_START)
    time.sleep(0.5)  # into the call that never returns
    took, _, err = stop(proc, signal.SIGTERM)
    assert proc.returncode == 0, err
    assert 'stopped by SIGTERM during start-up; the start-up did not return within 2 s' \
        in err
    assert took < BOUND_S


def test_a_long_start_up_says_it_is_still_starting():
    out = subprocess.run([sys.executable, '-c', SLOW_START], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    lines = [x for x in out.stderr.splitlines() if 'still starting after' in x]
    assert len(lines) >= 2, out.stderr
    assert lines[0].startswith('probe: still starting after') and ' MB)' in lines[0]
    assert 'SIGINT or SIGTERM stops it' in lines[0]


def test_a_second_signal_interrupts_a_callback_that_does_not_return():
    proc = start(STUCK_CALLBACK)
    proc.send_signal(signal.SIGTERM)  # the first only asks the loop to stop ...
    time.sleep(0.5)
    assert proc.poll() is None  # ... which cannot, while the callback runs
    took, out, err = stop(proc, signal.SIGTERM)
    assert proc.returncode == 0, err
    assert 'probe: stopped by a second SIGTERM during a callback' in err
    assert out.strip() == 'closed'  # close() still ran
    assert took < BOUND_S


def test_a_second_signal_while_closing_exits_at_once():
    proc = start(STUCK_CLOSE)
    proc.send_signal(signal.SIGINT)
    line = None
    while line != 'closing':  # the timer's lines, then close() starts
        line = proc.stdout.readline()
        assert line, 'the node exited before close()'
        line = line.strip()
    took, _, err = stop(proc, signal.SIGINT)
    assert 'probe: SIGINT again while closing: exiting now' in err
    assert took < BOUND_S


def test_after_a_signal_a_slow_teardown_is_cut_short():
    # Destroying thousands of DDS entities takes seconds; after a signal it gets 2 s.
    script = HEADER + textwrap.dedent("""
        class SlowTeardown(Node):
            def __init__(self):
                super().__init__('slow_teardown')
                self.create_timer(0.01, lambda: print('building', flush=True))

            def close(self):
                print('closed', flush=True)

            def destroy_node(self):
                time.sleep(30.0)

        run(SlowTeardown)
    """)
    proc = start(script)
    took, out, err = stop(proc, signal.SIGTERM)
    assert proc.returncode == 0, err
    assert 'closed' in out  # close() ran before the teardown was cut
    assert 'probe: the DDS teardown did not finish within 2 s' in err
    assert took < BOUND_S


def test_a_single_signal_while_closing_lets_close_finish(tmp_path):
    # The node is done on its own; a signal that comes while close() writes does not
    # cut it short (one signal never exits mid-close).
    marker = tmp_path / 'closed'
    script = HEADER + textwrap.dedent(f"""
        class Done(Node):
            done = True

            def __init__(self):
                super().__init__('done')

            def close(self):
                print('building', flush=True)
                time.sleep(1.0)
                open({str(marker)!r}, 'w').write('ok')

        run(Done)
    """)
    proc = start(script)
    took, _, err = stop(proc, signal.SIGTERM)
    assert proc.returncode == 0, err
    assert marker.read_text() == 'ok'


def test_the_handlers_are_put_back_after_run_node():
    script = HEADER.replace('sys.exit(node_main', 'return (node_main') + textwrap.dedent("""
        import signal

        class Done(Node):
            done = True

            def __init__(self):
                super().__init__('done')

        before = signal.getsignal(signal.SIGTERM), signal.set_wakeup_fd(-1)
        signal.set_wakeup_fd(before[1])
        run(Done)
        after = signal.getsignal(signal.SIGTERM), signal.set_wakeup_fd(-1)
        print(before == after, flush=True)
    """)
    out = subprocess.run([sys.executable, '-c', script], capture_output=True, text=True,
                         timeout=60, env=dict(os.environ))
    assert out.stdout.strip() == 'True', out.stderr
