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

"""The recorder's bag: one per run, its topics, its run record and its messages' log times.

No ROS: messages come as raw CDR with their stamp and receive time, and the node's
logger is used through its info/warn/error methods only. The run record (the bag's
first message) waits for the simulator's description and the controller's first
decision; until then every message is held. Then, in lockstep, each is logged at its
header stamp (one without a header at the newest stamp seen), so the bag's timing is
exactly the simulated time; otherwise at its receive time, as rosbag2 logs.
"""

from __future__ import annotations

import os
from typing import Any, Callable, Mapping, Protocol

from swarm_analysis.bag_errors import BagError, BagWriteError
from swarm_analysis.bag_writer import BagWriter


class Log(Protocol):
    """The part of a node's logger the recording uses."""

    def info(self, message: str, **kwargs: Any) -> Any:
        """Log `message` as information."""

    def warn(self, message: str, **kwargs: Any) -> Any:
        """Log `message` as a warning."""

    def error(self, message: str, **kwargs: Any) -> Any:
        """Log `message` as an error."""


def free_path(path: str) -> str:
    """Return `path` if nothing is there, else the first free `path`_<k>, k = 2, 3, ..."""
    free, k = path, 1
    while os.path.exists(free):
        k += 1
        free = f'{path}_{k}'
    return free


class Recording:
    """The bag of the current run, if any, and when each of its messages is logged.

    Attributes:
        bag: The open bag, or None (not recording, or it could not be opened).
        path: Where the current (or last) bag is.
        topics: Every topic recorded: (name, type, offered QoS as rosbag2 writes it).
        log_time: 'header_stamp' or 'receive_time' once the run record is complete.
        last_stamp_ns: The newest header stamp logged in this run [ns].

    """

    def __init__(self, log: Log, on_failure: Callable[[BagWriteError], None]) -> None:
        """Record nothing yet; report a failed write to `on_failure`."""
        self._log = log
        self._on_failure = on_failure
        self.bag: BagWriter | None = None
        self.path: str | None = None
        self.topics: list[tuple[str, str, str]] = []
        self.next_run()

    def next_run(self) -> None:
        """Begin a run: its record is incomplete, and nothing is held."""
        self.log_time: str | None = None
        self.last_stamp_ns = 0
        self._held: list[tuple[str, int | None, int, bytes]] = []
        self._hold_since = 0.0

    def open_bag(self, path: str, run_info: Mapping[str, Any]) -> None:
        """Record from now on to a new bag at `path`, else at the first free `path`_<k>."""
        free = free_path(path)
        if free != path:
            self._log.warn(f'{path} exists (a bag is never overwritten): recording to {free}')
        self.path = free
        try:
            self.bag = BagWriter(free, run_info=run_info)
            for topic, msgtype, qos in self.topics:
                self.bag.add_topic(topic, msgtype, offered_qos_profiles=qos)
        except BagError as exc:  # e.g. a full disk: no bag, but the metrics go on
            self._log.error(f'cannot record to {free}: {exc}; metrics go on being published')
            self.bag = None

    def add_topic(self, name: str, msgtype: str, qos: str) -> None:
        """Record `name` of `msgtype` (offered `qos`, as rosbag2 writes it) from now on."""
        self.topics.append((name, msgtype, qos))
        if self.bag is not None:
            try:
                self.bag.add_topic(name, msgtype, offered_qos_profiles=qos)
            except BagWriteError as exc:
                self._failed(exc)

    def held_longer(self, now: float, hold_s: float) -> bool:
        """Return whether a message is held longer than `hold_s` (seconds of `now`)."""
        return bool(self._held) and now - self._hold_since > hold_s

    @property
    def tallying(self) -> bool:
        """Whether what arrives counts as recorded: not once the bag failed to write."""
        return self.bag is None or not self.bag.failed

    def _failed(self, exc: BagWriteError) -> None:
        """Stop recording with one clear error (and tell `on_failure`)."""
        self._on_failure(exc)
        self._log.error(
            f'recording stopped: {exc}. {self.path} keeps what was written up to its '
            'last complete chunk, its metadata.yaml says why it ended, and /swarm/metrics '
            'goes on being published')

    def record(self, topic: str, stamp: int | None, received_ns: int, data: bytes,
               now: float) -> None:
        """Write a message at its log time, or hold it until the run record is complete.

        Args:
            topic: The topic's fully qualified name.
            stamp: The message's header stamp [ns], None if it has none.
            received_ns: When it came, on the node's clock [ns].
            data: Its raw CDR.
            now: Wall time, monotonic [s].

        """
        if self.log_time is None:
            if not self._held:
                self._hold_since = now
            self._held.append((topic, stamp, received_ns, data))
            return
        if self.log_time == 'receive_time':
            t_ns = max(0, received_ns)
        elif stamp is None:
            t_ns = self.last_stamp_ns
        else:
            t_ns = max(0, stamp)
            self.last_stamp_ns = max(self.last_stamp_ns, t_ns)
        if self.bag is None:  # pragma: no cover - only a recorder with a bag records
            return
        try:
            self.bag.write(topic, t_ns, data)
        except BagWriteError as exc:
            self._failed(exc)

    def release(self, timing: str | None) -> None:
        """Complete the run record, then write what was held.

        The plant's `timing` sets the log time: 'lockstep' logs at header stamps.
        """
        if self.bag is None or self.log_time is not None:
            return
        self.log_time = 'header_stamp' if timing == 'lockstep' else 'receive_time'
        self.bag.update_run_info({'log_time': self.log_time})
        held, self._held = self._held, []
        for topic, stamp, received_ns, data in held:
            self.record(topic, stamp, received_ns, data, 0.0)

    def close(self, timing: str | None, completeness: Mapping[str, Any],
              metrics: int) -> None:
        """Write what is held and the run's `completeness`, and close the bag (if any).

        Args:
            timing: The plant's timing, for a run record still incomplete.
            completeness: The run's completeness record, into metadata.yaml.
            metrics: Metrics messages written to the bag, for the log.

        """
        if self.bag is None:
            return
        try:
            self.release(timing)
            self.bag.update_run_info({'completeness': completeness})
            failed: str | bool | None = self.bag.failed
            self.bag.close()
        except BagWriteError as exc:
            self._failed(exc)
            failed = True
        if not failed:
            self._log.info(f'bag closed: {self.path} ({metrics} metrics messages)')
        self.bag = None
