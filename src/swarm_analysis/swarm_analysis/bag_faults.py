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

"""What a bag lost: damaged chunks, mistyped topics, the recorder's missed steps, verdict.

Reading (`scan_mcap`)
---------------------
An .mcap file is read with the mcap library chunk by chunk, each chunk's CRC checked.
When the file has its summary (and the summary's own CRC holds), the chunk indexes say
where every chunk is, so one bad chunk costs only its own messages: it is skipped, and
its time range and its messages per topic (from the message index records after it)
are reported as a `LostChunk`. Without a summary (a writer that never closed the file)
the file is read record by record; a chunk whose CRC fails is skipped there too, and
reading stops only where the record framing itself is broken or the file ends.

The verdict (`bag_status`)
--------------------------
A bag is *complete* when nothing was lost on reading, it holds at least one sample (a
/swarm/metrics message or a complete pose set), and its recorder's completeness record
(``run_info["completeness"]``, written by metrics_node) says ``"ended": "complete"``
with nothing missed. Without that record (bags recorded before it existed) the
completeness is *unknown*: such a bag is used as before. Anything else is *incomplete*.

The record: ``{"final_step": K or null, "expected_steps": K + 1 or null, "log_time": ..,
"ended": "complete" | "missed steps" | "stopped" | "write failed: <reason>", "missed":
{"<topic>": {"expected": E, "recorded": R, "steps": [[a, b], ...], "estimated": bool}}}``,
``steps`` being inclusive ranges of the step indices missing on that topic (estimated
from time gaps in realtime), listed only for topics with R < E.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import Any, Iterable, Mapping
import zlib

__all__ = [
    'BagStatus',
    'LostChunk',
    'McapScan',
    'RESERVE_NAME',
    'bag_status',
    'drop_mistyped',
    'grow_reserve',
    'record_problems',
    'release_reserve',
    'scan_mcap',
]

#: File in a bag directory that holds disk space for metadata.yaml while recording.
RESERVE_NAME = 'metadata.yaml.reserve'
_SHOWN_RANGES = 4
_SHOWN_TOPICS = 4


# -- reading ----------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class LostChunk:
    """One MCAP chunk whose messages could not be read.

    Attributes:
        index: 0-based position of the chunk in the file (None: unknown).
        total: Number of chunks in the file (None: unknown, no summary).
        start_ns: Log time of its first message [ns] (None: unknown).
        end_ns: Log time of its last message [ns] (None: unknown).
        messages: Topic -> messages lost, from the message indexes (None: unknown).
        reason: Why it could not be read (e.g. the CRC check failed).

    """

    index: int | None
    total: int | None
    start_ns: int | None
    end_ns: int | None
    messages: Mapping[str, int] | None
    reason: str

    def describe(self, t0_ns: int = 0) -> str:
        """Return e.g. ``chunk 7 of 13 (log time 0.825-0.957 s, 40 messages: ...)``.

        Args:
            t0_ns: Log time that the printed times count from (the bag's first).

        """
        name = 'a chunk' if self.index is None else f'chunk {self.index + 1}'
        if self.total is not None:
            name += f' of {self.total}'
        parts = []
        if self.start_ns is not None and self.end_ns is not None:
            parts.append(f'log time {(self.start_ns - t0_ns) * 1e-9:.3f}-'
                         f'{(self.end_ns - t0_ns) * 1e-9:.3f} s')
        if self.messages:
            shown = sorted(self.messages.items(), key=lambda kv: (-kv[1], kv[0]))
            text = ', '.join(f'{t} {c}' for t, c in shown[:_SHOWN_TOPICS])
            if len(shown) > _SHOWN_TOPICS:
                text += f', {len(shown) - _SHOWN_TOPICS} more topics'
            parts.append(f'{sum(self.messages.values())} messages: {text}')
        return f'{name}' + (f' ({"; ".join(parts)})' if parts else '') + \
            f': {self.reason}'


@dataclasses.dataclass(frozen=True, eq=False)
class McapScan:
    """What `scan_mcap` read from one .mcap file.

    Attributes:
        messages: (topic, schema name, log time [ns], data) of every readable message.
        schemas: The file's Schema records by id (to decode the messages).
        finished: True if the file's data section is whole (the writer closed it).
        indexed: True if it was read through its summary's chunk indexes.
        lost: The chunks that could not be read.
        cut: Why reading stopped before the end of the file ('' if it did not).
        start_ns: Log time of the file's first message (None if unknown).

    """

    messages: list[tuple[str, str, int, bytes]]
    schemas: dict[int, Any]
    finished: bool
    indexed: bool
    lost: tuple[LostChunk, ...]
    cut: str
    start_ns: int | None


def _reason(err: Exception) -> str:
    from mcap.stream_reader import CRCValidationError
    if isinstance(err, CRCValidationError):
        return 'its CRC check failed (corrupt bytes); skipped'
    return f'unreadable ({type(err).__name__}: {err}); skipped'


def _summary(stream: Any, size: int) -> tuple[Any, str]:
    """Return (the file's summary or None, why it is not used)."""
    from mcap.records import Footer
    from mcap.reader import FOOTER_SIZE
    from mcap.stream_reader import MAGIC_SIZE, StreamReader
    if size < 2 * MAGIC_SIZE + FOOTER_SIZE:
        return None, 'too short for a footer'
    footer_at = size - MAGIC_SIZE - FOOTER_SIZE
    try:
        stream.seek(footer_at)
        footer = next(StreamReader(stream, skip_magic=True,
                                   record_size_limit=size + 1).records)
    except Exception:  # noqa: BLE001 (no footer: a cut file)
        return None, 'no footer'
    if not isinstance(footer, Footer) or not 0 < footer.summary_start < footer_at:
        return None, 'no summary'
    if footer.summary_crc:
        stream.seek(footer.summary_start)
        covered = stream.read(footer_at + FOOTER_SIZE - 4 - footer.summary_start)
        if zlib.crc32(covered) != footer.summary_crc:
            return None, 'the summary fails its CRC check'
    from mcap.reader import SeekingReader
    try:
        stream.seek(0)
        return SeekingReader(stream, record_size_limit=size + 1).get_summary(), ''
    except Exception as err:  # noqa: BLE001
        return None, f'the summary is unreadable ({type(err).__name__})'


def _index_counts(stream: Any, offsets: Mapping[int, int], channels: Mapping[int, Any],
                  size: int) -> dict[str, int] | None:
    """Return topic -> messages of a chunk, from its message index records."""
    from mcap.data_stream import ReadDataStream
    from mcap.records import MessageIndex
    counts: dict[str, int] = {}
    try:
        for channel_id, offset in offsets.items():
            stream.seek(offset + 9)  # opcode and record length
            index = MessageIndex.read(ReadDataStream(stream))
            chan = channels.get(channel_id)
            topic = chan.topic if chan is not None else f'channel {channel_id}'
            counts[topic] = counts.get(topic, 0) + len(index.records)
    except Exception:  # noqa: BLE001 (damaged index: counts unknown)
        return None
    return counts or None


def _scan_indexed(stream: Any, summary: Any, size: int) -> McapScan:
    from mcap.data_stream import ReadDataStream
    from mcap.records import Chunk, Message
    from mcap.stream_reader import breakup_chunk
    messages = []
    lost = []
    chunks = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    for i, index in enumerate(chunks):
        try:
            stream.seek(index.chunk_start_offset + 9)
            records = breakup_chunk(Chunk.read(ReadDataStream(stream)), validate_crc=True)
        except Exception as err:  # noqa: BLE001 (one bad chunk costs only itself)
            lost.append(LostChunk(
                i, len(chunks), index.message_start_time, index.message_end_time,
                _index_counts(stream, index.message_index_offsets, summary.channels, size),
                _reason(err)))
            continue
        for record in records:
            if isinstance(record, Message):
                chan = summary.channels.get(record.channel_id)
                if chan is None:
                    continue
                schema = summary.schemas.get(chan.schema_id)
                messages.append((chan.topic, schema.name if schema else '',
                                 int(record.log_time), bytes(record.data)))
    stats = summary.statistics
    start = stats.message_start_time if stats is not None and stats.message_count else None
    return McapScan(messages, dict(summary.schemas), True, True, tuple(lost), '', start)


def _scan_stream(stream: Any, size: int) -> McapScan:
    from mcap.exceptions import EndOfFile, InvalidMagic
    from mcap.records import Channel, Chunk, DataEnd, Footer, Message, MessageIndex, Schema
    from mcap.stream_reader import breakup_chunk, StreamReader
    schemas: dict[int, Any] = {}
    channels: dict[int, Any] = {}
    messages = []
    lost: list[LostChunk] = []
    pending: dict[str, int] | None = None  # message counts of the last lost chunk
    finished = False
    cut = ''
    chunk_no = 0

    def take(records: Iterable[Any]) -> None:
        for record in records:
            if isinstance(record, Message):
                chan = channels.get(record.channel_id)
                if chan is None:
                    continue
                schema = schemas.get(chan.schema_id)
                messages.append((chan.topic, schema.name if schema else '',
                                 int(record.log_time), bytes(record.data)))
            elif isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record

    def close_lost() -> None:
        nonlocal pending
        if pending is not None and lost:
            lost[-1] = dataclasses.replace(lost[-1], messages=pending or None)
        pending = None

    stream.seek(0)
    boundary = 0  # where the last whole record ended
    try:
        for record in StreamReader(stream, emit_chunks=True,
                                   record_size_limit=size + 1).records:
            boundary = stream.tell()
            if isinstance(record, MessageIndex):
                if pending is not None:
                    chan = channels.get(record.channel_id)
                    topic = chan.topic if chan else f'channel {record.channel_id}'
                    pending[topic] = pending.get(topic, 0) + len(record.records)
                continue
            close_lost()
            if isinstance(record, Chunk):
                chunk_no += 1
                try:
                    take(breakup_chunk(record, validate_crc=True))
                except Exception as err:  # noqa: BLE001 (skip it, read on)
                    lost.append(LostChunk(chunk_no - 1, None, record.message_start_time,
                                          record.message_end_time, None, _reason(err)))
                    pending = {}
            elif isinstance(record, (DataEnd, Footer)):
                finished = True  # the data section is whole; the summary only indexes it
                break
            else:
                take((record,))
    except EndOfFile:
        cut = (f'it ends after {size} bytes, in the middle of a record' if boundary < size
               else f'it ends after {size} bytes, after a whole record')
    except InvalidMagic as err:
        if not schemas and not channels:
            raise ValueError(f'bad MCAP magic: {err}') from None
        cut = f'bad magic at the end ({err})'
    except Exception as err:  # noqa: BLE001 (broken framing: nothing after it is readable)
        if stream.tell() >= size:  # a short last record
            cut = f'it ends after {size} bytes, in the middle of a record'
        else:
            cut = (f'a record after chunk {chunk_no} is unreadable ({type(err).__name__}: '
                   f'{err}), so nothing after it could be read')
    close_lost()
    start = min((m[2] for m in messages), default=None)
    return McapScan(messages, schemas, finished, False, tuple(lost), cut, start)


def scan_mcap(path: str | Path) -> McapScan:
    """Read every readable message of an .mcap file, chunk by chunk (module docstring).

    Raises:
        ValueError: Not an MCAP file (bad magic before any record).
        OSError: The file cannot be opened.

    """
    path = Path(path)
    size = path.stat().st_size
    with path.open('rb') as stream:
        summary, _ = _summary(stream, size)
        if summary is not None and summary.chunk_indexes:
            return _scan_indexed(stream, summary, size)
        return _scan_stream(stream, size)


def drop_mistyped(msgs: list[Any], expected: Mapping[str, tuple[str, ...]],
                  warnings: list[str], path: Path) -> tuple[list[Any], list[str]]:
    """Leave out the messages of a known topic that have another type.

    Args:
        msgs: Messages with ``topic`` and ``msgtype`` attributes.
        expected: Topic -> the types the reader can use (other topics are kept).
        warnings: Gets one line per mistyped topic (its name, both types, the count).
        path: The bag, for the warnings.

    Returns:
        (the other messages, one phrase per mistyped topic: its name and both types).

    """
    bad: dict[tuple[str, str], int] = {}
    kept = []
    for m in msgs:
        allowed = expected.get(m.topic)
        if allowed is None or m.msgtype in allowed:
            kept.append(m)
        else:
            bad[m.topic, m.msgtype] = bad.get((m.topic, m.msgtype), 0) + 1
    phrases = []
    for (topic, found), count in sorted(bad.items()):
        phrase = f'{topic} has type {found}, expected {" or ".join(expected[topic])}'
        phrases.append(phrase)
        warnings.append(f'{path}: {phrase}; its {count} messages were left out')
    return kept, phrases


# -- the verdict ------------------------------------------------------------------------


def _ranges(steps: Any) -> str:
    try:
        pairs = [(int(a), int(b)) for a, b in steps]
    except (TypeError, ValueError):
        return 'steps not listed'
    if not pairs:
        return 'steps not listed'
    text = ', '.join(f'{a}' if a == b else f'{a}-{b}' for a, b in pairs[:_SHOWN_RANGES])
    if len(pairs) > _SHOWN_RANGES:
        text += f' and {len(pairs) - _SHOWN_RANGES} more ranges'
    return ('step ' if len(pairs) == 1 and pairs[0][0] == pairs[0][1] else 'steps ') + text


def _missed_topic(topic: str, entry: Any) -> str:
    if not isinstance(entry, Mapping):
        return f'{topic}: missed steps (not listed)'
    expected, recorded = entry.get('expected'), entry.get('recorded')
    if isinstance(expected, int) and isinstance(recorded, int):
        text = f'{topic}: {expected - recorded} of {expected} steps missed'
    else:
        text = f'{topic}: steps missed'
    text += f' ({_ranges(entry.get("steps", ()))}'
    return text + (', estimated from time gaps)' if entry.get('estimated') else ')')


def record_problems(record: Any) -> list[str]:
    """Return what a recorder's completeness record says is missing ([] if nothing).

    Args:
        record: ``run_info["completeness"]`` (see the module docstring).

    """
    if not isinstance(record, Mapping):
        return ["the recorder's completeness record is not a JSON object"]
    out = []
    ended = record.get('ended')
    final = record.get('final_step')
    if not isinstance(ended, str):
        out.append("the recorder's completeness record does not say how recording ended")
    elif ended == 'stopped':
        # A run with no planned end (real robots, duration 0) ends when it is stopped.
        if isinstance(final, int):
            out.append(f'recording was stopped before the last step (step {final})')
    elif ended.startswith('write failed'):
        out.append(f'recording ended early: {ended}')
    elif ended not in ('complete', 'missed steps'):
        out.append(f'recording ended: {ended}')
    missed = record.get('missed') or {}
    if isinstance(missed, Mapping):
        shown = sorted(missed)
        out += [_missed_topic(t, missed[t]) for t in shown[:_SHOWN_TOPICS]]
        if len(shown) > _SHOWN_TOPICS:
            out.append(f'and {len(shown) - _SHOWN_TOPICS} more topics missed steps')
    else:
        out.append("the recorder's list of missed steps is not a JSON object")
    if ended == 'missed steps' and not missed:
        out.append('the recorder missed steps (not listed)')
    return out


@dataclasses.dataclass(frozen=True)
class BagStatus:
    """Whether a bag holds the whole run.

    Attributes:
        state: 'complete', 'incomplete', or 'unknown' (no completeness record by the
            recorder, and nothing lost on reading).
        problems: What is missing, one short phrase each (empty unless incomplete).

    """

    state: str
    problems: tuple[str, ...]

    @property
    def complete(self) -> bool:
        """Return False only for an incomplete bag ('unknown' counts as complete)."""
        return self.state != 'incomplete'

    def describe(self) -> str:
        """Return one line: ``complete bag``, ``INCOMPLETE bag: ...`` or unknown."""
        if self.state == 'complete':
            return 'complete bag'
        if self.state == 'unknown':
            return ('completeness unknown (no completeness record by the recorder; '
                    'nothing lost on reading)')
        return 'INCOMPLETE bag: ' + '; '.join(self.problems)


def bag_status(record: Any, damage: Iterable[str], samples: int) -> BagStatus:
    """Return the verdict on a bag (see the module docstring).

    Args:
        record: The recorder's completeness record, None if the bag has none.
        damage: What was lost on reading (lost chunks, a cut file, mistyped topics).
        samples: Metrics messages, else complete pose sets, read from the bag.

    """
    problems = list(damage)
    if not samples:
        problems.append('no sample (no metrics message and no complete pose set)')
    if record is not None:
        problems = record_problems(record) + problems
    if problems:
        return BagStatus('incomplete', tuple(problems))
    return BagStatus('unknown' if record is None else 'complete', ())


# -- the writer's reserve ---------------------------------------------------------------


def grow_reserve(bag: Path, size: int, reserved: int) -> int:
    """Make the bag's reserve file hold `size` bytes (if it holds fewer); return its size.

    The bytes are random, so that no file system stores them sparse or compressed: the
    space is really taken, and freed again by `release_reserve` when metadata.yaml is
    written.

    Raises:
        OSError: The disk has no room for it.

    """
    if size <= reserved:
        return reserved
    with (bag / RESERVE_NAME).open('ab') as f:
        f.write(os.urandom(size - reserved))
        f.flush()
    return size


def release_reserve(bag: Path) -> None:
    """Delete the bag's reserve file (if any), freeing its space."""
    try:
        (bag / RESERVE_NAME).unlink()
    except FileNotFoundError:
        pass
