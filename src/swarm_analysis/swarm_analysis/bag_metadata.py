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

"""The swarm bag format: its layout, the run description, and metadata.yaml (no rclpy).

Bag layout (format ``swarm_clf.bag_format`` = "1")
-------------------------------------------------
A bag is a rosbag2 directory ``<name>/`` holding ``metadata.yaml`` (rosbag2 version 9)
and one MCAP file ``<name>.mcap`` (profile ros2, uncompressed chunks, CDR messages).

- ``/swarm/run_info`` (std_msgs/msg/String): exactly one message, the first of the
  bag, whose ``data`` is the run description as JSON (see below). It is written with
  the log time of the first recorded message (or ``start_time_ns``) and its chunk is
  flushed to disk at once, so the run description survives a killed writer.
- ``/<prefix>_<i>/pose`` (geometry_msgs/msg/PoseStamped), ``/<prefix>_<i>/mode``
  (std_msgs/msg/Bool), ``/swarm/switching_string``, ``/swarm/metrics``, ``/clock``:
  whatever the recorder subscribed to (names in swarm_ros.topics), written
  as the raw CDR bytes received. The log time is the recorder's choice: metrics_node uses
  the header stamp (simulated time in lockstep), so replay follows the recorded timing.
  A JSON ``/swarm/simulator_info`` (std_msgs/String) is read into
  ``RunData.run_info['simulator']``.
- ``metadata.yaml`` ``custom_data``: ``swarm_clf.run`` = the same run description JSON,
  ``swarm_clf.bag_format`` = "1". It is only written by `BagWriter.close` (or when
  writing failed, see `swarm_analysis.bag_writer`). ``metadata.yaml.reserve``: disk
  space held for it while the bag is open (random bytes; deleted when metadata.yaml is
  written).

The run description (``run_info``) is a JSON object chosen by the recorder. The reader
uses these keys when present: ``num_robots`` (int), ``robot_prefix`` (str, default
"robot"), ``strategy`` (str; else the strategy of the first recorded decision),
``seed`` (int), ``parameters`` (the ``SwarmParams.to_dict()`` mapping; ``params`` is
accepted too), ``duration`` [s], ``timing`` ("lockstep" or "realtime") and
``completeness`` (the recorder's account of what it missed, see
`swarm_analysis.bag_faults`); other keys are kept as they are. metadata.yaml may
hold keys the /swarm/run_info message lacks (what the recorder learnt after its first
message); a key of the message that metadata.yaml lacks, or holds with another value, is
warned about.

The writer is `swarm_analysis.bag_writer`, the raw reader `swarm_analysis.bag_reader`,
and the run model `swarm_analysis.run_data`.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence, TYPE_CHECKING

from swarm_analysis.bag_errors import BagError
import yaml

if TYPE_CHECKING:
    from swarm_analysis.bag_reader import RawMessage

__all__ = [
    'BAG_FORMAT',
    'CUSTOM_DATA_KEY',
    'FORMAT_KEY',
    'RUN_INFO_TOPIC',
    'RUN_INFO_TYPE',
    'SERIALIZATION_FORMAT',
    'dump_yaml',
    'encode_run_info',
    'parse_qos_profiles',
    'read_custom_data',
    'read_run_info',
    'rosbag2_metadata',
    'run_info_value',
    'topic_entry',
    'write_metadata_yaml',
]

#: Topic of the run description (one std_msgs/String, JSON, the first message of a bag).
RUN_INFO_TOPIC = '/swarm/run_info'
RUN_INFO_TYPE = 'std_msgs/msg/String'
#: metadata.yaml custom_data key holding the run description JSON.
CUSTOM_DATA_KEY = 'swarm_clf.run'
#: metadata.yaml custom_data key holding the bag layout version.
FORMAT_KEY = 'swarm_clf.bag_format'
BAG_FORMAT = '1'
#: Serialization format of every message (rosbag2's name for it, the MCAP encoding).
SERIALIZATION_FORMAT = 'cdr'

_ROSBAG2_VERSION = 9
_ROS_DISTRO = 'jazzy'
_YAML_WIDTH = 1 << 20  # no folding: the run description JSON stays on one line


# -- the run description ----------------------------------------------------------------


def encode_run_info(run_info: Mapping[str, Any]) -> str:
    """Return the run description as compact, valid JSON.

    Args:
        run_info: JSON-serialisable mapping with string keys (no NaN or inf).

    Raises:
        BagError: If it is not a mapping or not JSON-serialisable.

    """
    if not isinstance(run_info, Mapping):
        raise BagError(f'run_info must be a dict, got {type(run_info).__name__}')
    try:
        return json.dumps(dict(run_info), allow_nan=False, sort_keys=True,
                          separators=(',', ':'))
    except (TypeError, ValueError) as err:
        raise BagError(f'run_info is not JSON-serialisable: {err}') from None


def run_info_value(run_info: Mapping[str, Any], key: str, default: Any = None) -> Any:
    """Return run_info[key], else run_info['simulator'][key], else `default`.

    Args:
        run_info: A run description as in `RunData.run_info`.
        key: Key to look up, e.g. 'num_robots', 'seed', 'robot_prefix'.
        default: Returned when neither holds the key.

    """
    if key in run_info and run_info[key] is not None:
        return run_info[key]
    sim = run_info.get('simulator')
    if isinstance(sim, Mapping) and sim.get(key) is not None:
        return sim[key]
    return default


def read_run_info(custom_data: Mapping[str, str], messages: Sequence[RawMessage],
                  deserialize: Callable[[bytes, str], Any], warnings: list[str],
                  path: Path) -> dict[str, Any]:
    """Return a bag's run description: metadata.yaml's, else the /swarm/run_info message's.

    Args:
        custom_data: metadata.yaml ``custom_data`` (empty without metadata.yaml).
        messages: The bag's messages (the first /swarm/run_info one is read).
        deserialize: Decodes CDR bytes of a message type.
        warnings: Gets one line per problem (undecodable, missing, disagreeing).
        path: The bag, for the warnings.

    Returns:
        The run description; an empty dict if there is none, or it is not an object.

    """
    from_meta = None
    if CUSTOM_DATA_KEY in custom_data:
        try:
            from_meta = json.loads(custom_data[CUSTOM_DATA_KEY])
        except ValueError as err:
            warnings.append(f'{path}: custom_data {CUSTOM_DATA_KEY} is not JSON ({err})')
    from_topic = None
    infos = [m for m in messages if m.topic == RUN_INFO_TOPIC]
    if infos:
        try:
            from_topic = json.loads(deserialize(infos[0].data, RUN_INFO_TYPE).data)
        except Exception as err:  # noqa: BLE001
            warnings.append(f'{path}: {RUN_INFO_TOPIC} is not a JSON String ({err})')
    if isinstance(from_meta, dict) and isinstance(from_topic, dict):
        # metadata.yaml may add what the recorder learnt after the first message.
        conflicts = sorted(k for k in from_topic if k in from_meta
                           and from_meta[k] != from_topic[k])
        missing = sorted(k for k in from_topic if k not in from_meta)
        if conflicts or missing:
            warnings.append(f'{path}: metadata custom_data and {RUN_INFO_TOPIC} disagree '
                            f'on {", ".join(conflicts + missing)}; using metadata.yaml')
    info = from_meta if from_meta is not None else from_topic
    if info is None:
        warnings.append(f'{path}: no run description ({RUN_INFO_TOPIC} and custom_data '
                        f'{CUSTOM_DATA_KEY} missing)')
        return {}
    if not isinstance(info, dict):
        warnings.append(f'{path}: the run description is not a JSON object; ignored')
        return {}
    return info


# -- metadata.yaml ----------------------------------------------------------------------


class _PlainDumper(yaml.SafeDumper):
    """A SafeDumper that writes a repeated object out again instead of an alias."""

    def ignore_aliases(self, data: Any) -> bool:
        """Return True: no anchors and aliases (``&id001``) in a bag's metadata."""
        return True


def dump_yaml(value: Any) -> str:
    """Return `value` as block-style YAML, keys in insertion order, one line per value."""
    return yaml.dump(value, Dumper=_PlainDumper, sort_keys=False, default_flow_style=False,
                     allow_unicode=True, width=_YAML_WIDTH)


def parse_qos_profiles(topic: str, text: str) -> list[dict[str, Any]]:
    """Return the QoS profiles of a rosbag2 ``offered_qos_profiles`` YAML string.

    Args:
        topic: Topic name, for the error message.
        text: A YAML sequence of QoS mappings (rosbag2 version 9 layout); '' for none.

    Raises:
        BagError: If it is not a string holding a YAML list of mappings.

    """
    if not isinstance(text, str):
        raise BagError(f'offered_qos_profiles of {topic} must be a YAML string, got '
                       f'{type(text).__name__}')
    try:
        value = yaml.safe_load(text) if text.strip() else []
    except yaml.YAMLError as err:
        raise BagError(f'offered_qos_profiles of {topic} is not YAML: {err}') from None
    if value is None:
        value = []
    if not isinstance(value, list) or not all(isinstance(p, dict) for p in value):
        raise BagError(f'offered_qos_profiles of {topic} must be a YAML list of QoS '
                       f'mappings, got {text!r}')
    return value


def topic_entry(name: str, msgtype: str, qos_profiles: list[dict[str, Any]],
                type_hash: str, message_count: int) -> dict[str, Any]:
    """Return one ``topics_with_message_count`` entry of rosbag2 metadata (version 9).

    Args:
        name: Topic name.
        msgtype: ROS 2 type name.
        qos_profiles: Its offered QoS profiles (`parse_qos_profiles`).
        type_hash: Its RIHS01 type description hash.
        message_count: Messages of the topic in the bag.

    """
    return {'topic_metadata': {'name': name,
                               'type': msgtype,
                               'serialization_format': SERIALIZATION_FORMAT,
                               'offered_qos_profiles': qos_profiles,
                               'type_description_hash': type_hash},
            'message_count': message_count}


def rosbag2_metadata(topics: Sequence[Mapping[str, Any]], *, file_name: str,
                     run_info_json: str, t_min: int | None, t_max: int) -> dict[str, Any]:
    """Return a bag's rosbag2 metadata (version 9), as metadata.yaml holds it.

    Args:
        topics: One `topic_entry` per topic, in registration order.
        file_name: The bag's one .mcap file, relative to the bag directory.
        run_info_json: The run description (`encode_run_info`).
        t_min: Log time of the first message [ns] (None: no message).
        t_max: Log time of the last message [ns].

    """
    start = 0 if t_min is None else t_min
    duration = {'nanoseconds': t_max - start}
    starting_time = {'nanoseconds_since_epoch': start}
    total = sum(topic['message_count'] for topic in topics)
    return {
        'version': _ROSBAG2_VERSION,
        'storage_identifier': 'mcap',
        'duration': duration,
        'starting_time': starting_time,
        'message_count': total,
        'topics_with_message_count': list(topics),
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [file_name],
        'files': [{'path': file_name, 'starting_time': starting_time,
                   'duration': duration, 'message_count': total}],
        'custom_data': {CUSTOM_DATA_KEY: run_info_json, FORMAT_KEY: BAG_FORMAT},
        'ros_distro': _ROS_DISTRO,
    }


def write_metadata_yaml(bag: Path, metadata: Mapping[str, Any]) -> None:
    """Write ``<bag>/metadata.yaml`` through a temporary file, replacing it at once.

    Raises:
        OSError: The file cannot be written.

    """
    tmp = bag / 'metadata.yaml.tmp'
    tmp.write_text(dump_yaml({'rosbag2_bagfile_information': dict(metadata)}),
                   encoding='utf-8')
    tmp.replace(bag / 'metadata.yaml')


def read_custom_data(bag: Path) -> tuple[dict[str, str], str | None]:
    """Return (custom_data, problem) of a bag directory's metadata.yaml.

    ``problem`` is None when metadata.yaml was read, else why it could not be (then
    ``custom_data`` is empty).
    """
    meta = bag / 'metadata.yaml'
    try:
        doc = yaml.safe_load(meta.read_text(encoding='utf-8'))
        info = doc['rosbag2_bagfile_information']
        custom = info.get('custom_data') or {}
        return {str(k): str(v) for k, v in custom.items()}, None
    except Exception as err:  # noqa: BLE001
        return {}, f'cannot read {meta}: {err}'
