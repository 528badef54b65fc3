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

"""Read a swarm bag's raw messages, recovering what a killed writer left; the type store.

`iter_raw_messages` (and `read_bag`, which `swarm_analysis.run_data.read_run` builds
on) return every readable message of a bag as raw CDR bytes in log-time order:

- A complete rosbag2 bag (metadata.yaml and a finished .mcap file) is read with
  rosbags' ``AnyReader``.
- Without metadata.yaml (a writer that did not close the bag), or where rosbags fails,
  each .mcap file is read through its summary chunk by chunk, or, without a summary
  (a file cut short), record by record (`bag_faults.scan_mcap`). A chunk failing its
  CRC check is skipped alone, a cut file is read up to the cut, and the message
  definitions stored in the file decode it (else the local ones, `make_typestore`).
  Every such fallback adds a warning, and every loss a line of ``damage``
  (`BagContents`).

The bag layout is described in `swarm_analysis.bag_metadata`. `make_typestore` is the
type store of reading and writing: ROS 2 Jazzy plus the swarm_interfaces messages.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
import re
from typing import Any, Callable, Iterable, Iterator, Mapping

from rosbags.highlevel import AnyReader
from rosbags.typesys import get_types_from_msg, get_typestore, Stores
from swarm_analysis import bag_faults
from swarm_analysis.bag_errors import BagError
from swarm_analysis.bag_faults import LostChunk
from swarm_analysis.bag_metadata import read_custom_data
from swarm_ros import topics

__all__ = [
    'BagContents',
    'RawMessage',
    'interface_msg_dir',
    'iter_bag_topics',
    'iter_raw_messages',
    'make_typestore',
    'read_bag',
]

_INTERFACE_PACKAGE = 'swarm_interfaces'
_INTERFACE_TYPES = (topics.SWITCHING_STRING_TYPE, topics.METRICS_TYPE, topics.MODES_TYPE)


# -- type store -------------------------------------------------------------------------


def interface_msg_dir() -> Path:
    """Return the folder holding swarm_interfaces' .msg files.

    The installed share folder (ament_index) when the package is installed, else the
    source tree next to this package (``src/swarm_interfaces/msg``).

    Raises:
        BagError: If neither exists.

    """
    candidates = []
    try:
        from ament_index_python.packages import get_package_share_directory
        candidates.append(Path(get_package_share_directory(_INTERFACE_PACKAGE)) / 'msg')
    except Exception:  # noqa: BLE001 (not installed, or no ament_index: use the source)
        pass
    candidates.append(Path(__file__).resolve().parent.parent.parent / _INTERFACE_PACKAGE
                      / 'msg')
    for folder in candidates:
        if all((folder / f'{name.rsplit("/", 1)[1]}.msg').is_file()
               for name in _INTERFACE_TYPES):
            return folder
    raise BagError('cannot find the swarm_interfaces .msg files in '
                   + ' or '.join(str(c) for c in candidates))


def make_typestore() -> Any:
    """Return a rosbags Typestore: ROS 2 Jazzy plus the swarm_interfaces messages.

    Returns:
        A new ``rosbags.typesys.store.Typestore`` (callers may register more types).

    Raises:
        BagError: If the swarm_interfaces .msg files cannot be found.

    """
    store = get_typestore(Stores.ROS2_JAZZY)
    folder = interface_msg_dir()
    types: dict[str, Any] = {}
    for name in _INTERFACE_TYPES:
        text = (folder / f'{name.rsplit("/", 1)[1]}.msg').read_text(encoding='utf-8')
        types.update(get_types_from_msg(text, name))
    store.register(types)
    return store


# -- reading ----------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class RawMessage:
    """One recorded message: topic, type, log time [ns] and raw CDR bytes."""

    topic: str
    msgtype: str
    t_ns: int
    data: bytes


@dataclasses.dataclass(frozen=True)
class BagContents:
    """What reading a bag gave: its messages, the reader that worked, what was lost.

    Attributes:
        kind: The reader: 'rosbag2', 'mcap' (through the summary) or 'mcap-stream'
            (record by record), as in `RunData.source`.
        complete: False if part of the bag could not be read (see `damage`).
        warnings: One line per fallback and per loss.
        custom_data: metadata.yaml ``custom_data`` (empty without metadata.yaml).
        messages: Every readable message, in log-time order.
        deserialize: Decodes CDR bytes of a message type (the file's definitions when
            the .mcap was read chunk by chunk).
        damage: What was lost, one phrase each (lost chunks, a cut file).
        lost: The chunks that could not be read.

    """

    kind: str
    complete: bool
    warnings: tuple[str, ...]
    custom_data: Mapping[str, str]
    messages: list[RawMessage]
    deserialize: Callable[[bytes, str], Any]
    damage: tuple[str, ...]
    lost: tuple[LostChunk, ...]


def _natural_key(path: Path) -> list[Any]:
    return [int(tok) if tok.isdigit() else tok for tok in re.split(r'(\d+)', path.name)]


def _mcap_files(bag: Path) -> list[Path]:
    return sorted((p for p in bag.glob('*.mcap') if p.is_file()), key=_natural_key)


def _read_with_rosbags(paths: list[Path]) -> tuple[list[RawMessage], Callable]:
    with AnyReader(paths) as reader:
        msgs = [RawMessage(conn.topic, conn.msgtype, int(t_ns), bytes(raw))
                for conn, t_ns, raw in reader.messages()]
        store = reader.typestore
    return msgs, store.deserialize_cdr


def _read_with_scan(path: Path) -> tuple[list[RawMessage], Callable, Any]:
    """Read an .mcap chunk by chunk (`bag_faults.scan_mcap`); return (messages, deser, scan)."""
    scan = bag_faults.scan_mcap(path)
    msgs = [RawMessage(*m) for m in scan.messages]
    # Decode with the definitions stored in the file; fall back to the local ones.
    store = get_typestore(Stores.EMPTY)
    try:
        types: dict[str, Any] = {}
        for schema in scan.schemas.values():
            if schema.encoding != 'ros2msg':
                raise ValueError(f'schema encoding {schema.encoding!r}')
            types.update(get_types_from_msg(schema.data.decode('utf-8'), schema.name))
        store.register(types)
    except Exception:  # noqa: BLE001 (damaged or foreign definitions)
        store = make_typestore()
    return msgs, store.deserialize_cdr, scan


def read_bag(path: str | Path) -> BagContents:
    """Read every message of a bag directory or .mcap file, falling back as needed.

    Args:
        path: Bag directory or .mcap file.

    Raises:
        BagError: Missing path, not a bag, unreadable file.

    """
    path = Path(path)
    if not path.exists():
        raise BagError(f'{path}: no such bag (the path does not exist)')
    if path.is_dir():
        mcaps = _mcap_files(path)
        has_meta = (path / 'metadata.yaml').is_file()
        if not has_meta and not mcaps:
            content = sorted(p.name for p in path.iterdir())
            if not content:
                raise BagError(f'{path}: empty directory, not a bag (no metadata.yaml, '
                               'no .mcap file)')
            raise BagError(f'{path}: not a bag: no metadata.yaml and no .mcap file '
                           f'(found: {", ".join(content[:8])})')
    elif path.suffix == '.mcap':
        mcaps, has_meta = [path], False
    else:
        raise BagError(f'{path}: not a bag: expected a rosbag2 directory or an .mcap file')
    warnings: list[str] = []
    custom: dict[str, str] = {}
    if has_meta:
        custom, problem = read_custom_data(path)
        try:
            msgs, deser = _read_with_rosbags([path])
            return BagContents('rosbag2', True, (), custom, msgs, deser, (), ())
        except Exception as err:  # noqa: BLE001 (rosbags errors, OSError, ...)
            reason = f'rosbags cannot read it ({type(err).__name__}: {err})'
            if problem:
                reason = problem
            if not mcaps:
                raise BagError(f'{path}: {reason}, and it holds no .mcap file') from None
            warnings.append(f'{path}: {reason}; reading the .mcap chunk by chunk')
    elif path.is_dir():
        warnings.append(f'{path}: metadata.yaml is missing (the writer did not close '
                        'the bag); reading the .mcap file directly')
    msgs_all: list[RawMessage] = []
    deser_all: Callable | None = None
    damage: list[str] = []
    lost_all: list[LostChunk] = []
    kind = 'mcap'
    for mcap in mcaps:
        if not has_meta:
            try:
                msgs, deser = _read_with_rosbags([mcap])
                msgs_all.extend(msgs)
                deser_all = deser_all or deser
                continue
            except Exception:  # noqa: BLE001 (no summary, or a bad chunk)
                pass
        try:
            msgs, deser, scan = _read_with_scan(mcap)
        except Exception as err:  # noqa: BLE001 (e.g. not an MCAP file at all)
            raise BagError(f'{mcap}: not a readable MCAP file '
                           f'({type(err).__name__}: {err})') from None
        msgs_all.extend(msgs)
        deser_all = deser_all or deser
        kind = kind if scan.indexed else 'mcap-stream'
        t0 = scan.start_ns or 0
        for lost in scan.lost:
            damage.append(f'{mcap.name}: {lost.describe(t0)}')
            warnings.append(f'{mcap}: {lost.describe(t0)}')
        lost_all.extend(scan.lost)
        if scan.cut or not scan.finished:
            end = max((m.t_ns for m in msgs), default=None)
            upto = '' if end is None else f' up to log time {(end - t0) * 1e-9:.3f} s'
            why = scan.cut or 'it ends before its summary and footer'
            damage.append(f'{mcap.name} is cut short ({why}): what came after log time '
                          f'{0.0 if end is None else (end - t0) * 1e-9:.3f} s is lost')
            warnings.append(
                f'{mcap}: truncated, the writer did not finish it: {why}; recovered '
                f'{len(msgs)} messages{upto} (from its complete chunks)')
    if deser_all is None:
        deser_all = make_typestore().deserialize_cdr
    msgs_all.sort(key=lambda m: m.t_ns)
    return BagContents(kind, not damage, tuple(warnings), custom, msgs_all, deser_all,
                       tuple(damage), tuple(lost_all))


def iter_raw_messages(path: str | Path) -> tuple[list[RawMessage], tuple[str, ...]]:
    """Return every readable message of a bag in log-time order, and the warnings.

    Reads rosbag2 directories with rosbags; a bag without metadata.yaml or with a cut
    .mcap is read record by record up to the cut (see the module docstring).

    Args:
        path: Bag directory or .mcap file.

    Raises:
        BagError: Missing path, not a bag, unreadable file.

    """
    source = read_bag(path)
    return list(source.messages), source.warnings


def iter_bag_topics(messages: Iterable[RawMessage]) -> Iterator[tuple[str, str]]:
    """Yield (topic, msgtype) of the given messages once each, in first-seen order."""
    seen = set()
    for m in messages:
        if m.topic not in seen:
            seen.add(m.topic)
            yield m.topic, m.msgtype
