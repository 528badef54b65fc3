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

"""The parameter tables of metrics_node (`METRICS_SPECS`) and replay_node (`REPLAY_SPECS`)."""

from __future__ import annotations

from rcl_interfaces.msg import ParameterType
from swarm_ros.ros_params import Spec
from swarm_ros.wiring import (
    EXTRAPOLATE, MAX_POSE_AGE, MAX_STAMP_JUMP, node_table, POSE_QOS, POSE_TIMEOUT,
    POSE_TYPE)

__all__ = ['MAX_REPLAY_RATE', 'METRICS_SPECS', 'REPLAY_SPECS', 'node_specs']

METRICS_SPECS = {
    'pose_timeout': POSE_TIMEOUT,
    'max_stamp_jump': MAX_STAMP_JUMP,
    'record': Spec(True, 'Record the run to a bag', read_only=True),
    'bag_dir': Spec('bags', 'Folder of the bags [path]', read_only=True),
    'run_name': Spec('', 'Name of the bag folder; empty: run_<date>_<time>', read_only=True),
    'exit_at_end': Spec(True, "Close the bag and exit once the plant's run is over: its last "
                        'step (swarm/simulator_info says which) recorded, or end_timeout '
                        'after it was due; false: record until stopped', read_only=True),
    'end_timeout': Spec(5.0, "Wall time to wait for the rest of the run's last step once it "
                        'is due, before closing the bag with what it has (named in its '
                        'metadata) [s]', 0.0, 3600.0, read_only=True),
    'pose_type': POSE_TYPE,
    'pose_qos': POSE_QOS,
    'decide_on': Spec('stamps', "As the controller's decide_on: stamps (measure each "
                      "decision on the poses of its stamp) or clock (on each robot's latest "
                      'pose, brought to the decision time as the controller does)',
                      choices=('stamps', 'clock'), read_only=True),
    'max_pose_age': MAX_POSE_AGE,
    'extrapolate': EXTRAPOLATE,
}

#: Largest replay speed factor.
MAX_REPLAY_RATE = 1000.0

REPLAY_SPECS = {
    'bag': Spec('', 'Bag to replay: a rosbag2 directory or an .mcap file [path]',
                read_only=True),
    'rate': Spec(1.0, 'Replay speed factor: 2.0 replays twice as fast', 0.001,
                 MAX_REPLAY_RATE, read_only=True),
    'loop': Spec(False, 'Replay the bag again and again (stamps are not rewritten)',
                 read_only=True),
    'topics': Spec((), 'Topics to replay (with topic_regex: their union); empty: all but '
                   '/swarm/run_info', read_only=True,
                   array_type=ParameterType.PARAMETER_STRING_ARRAY),
    'topic_regex': Spec('', 'Replay the topics this regular expression matches in full, '
                        'e.g. "/robot_[0-9]+/pose"; empty: none', read_only=True),
    'start_offset': Spec(0.0, 'Skip this much of the bag from its start [s]', 0.0, 1e9,
                         read_only=True),
    'wait_for_subscribers': Spec(0, 'Start once every publisher has at least this many '
                                 'subscribers [count]', 0, 10000, read_only=True),
    'wait_timeout': Spec(10.0, 'Start anyway after waiting this long for subscribers [s]',
                         0.0, 3600.0, read_only=True),
}


_OWN = {'metrics_node': METRICS_SPECS, 'replay_node': REPLAY_SPECS}


def node_specs(node: str) -> dict[str, Spec]:
    """Return every parameter `node` of swarm_recorder declares.

    metrics_node takes the shared robot parameters, then its own; the replay node only
    its own.

    Raises:
        KeyError: `node` is not a node of swarm_recorder.

    """
    if node == 'replay_node':
        return dict(REPLAY_SPECS)
    return node_table(_OWN[node])
