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

"""mujoco_plant's physical contacts go through the recorder's bag into swarm_analyze.

A lockstep run without the shield (the paper's exact law, clf) from a dense start, where
two robots begin 2 mm apart from touching: the bodies touch at once. The plant's count
(its last /swarm/simulator_info) is what the bag holds and what swarm_analyze reports
beside the distance-based collisions.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from swarm_analysis.analyze_cli import main
from swarm_analysis.run_data import PhysicalContacts, read_run
from swarm_analysis.summary import summarize, summarize_run
from swarm_bringup.graph import GraphConfig
from swarm_bringup.lockstep import run_graph
from swarm_core.params import SwarmParams

P = SwarmParams()
#: Four robots on a square of side 0.112 m (bodies 2 r = 0.110 m across), facing about.
SQUARE = (0.0, 0.0, 0.0, 0.112, 0.0, np.pi / 2, 0.0, 0.112, np.pi, 0.112, 0.112, -np.pi / 2)


@pytest.fixture(scope='module')
def touching(tmp_path_factory):
    """One second of the unshielded law on the physics plant, recorded."""
    bag_dir = tmp_path_factory.mktemp('bags')
    result = run_graph(GraphConfig(plant='mujoco_plant', num_robots=4, strategy='clf',
                                   shield=False, initial_poses=SQUARE, duration=1.0,
                                   bag_dir=str(bag_dir), run_name='touching'),
                       log_level='error')
    return result, read_run(result.bag_path)


def test_the_bag_holds_the_contacts_the_plant_counted(touching):
    result, run = touching
    counted = result.plant_info['mujoco']['contacts']
    assert counted['count'] > 0 and counted['pairs']
    assert run.contacts == PhysicalContacts.from_record(counted)
    assert run.contacts.first_time <= 1.0
    line = summarize_run(run)
    assert (line.contacts, line.contact_steps) == (counted['count'], counted['steps'])
    (group,) = summarize([line]).groups
    assert (group.contacts_total, group.runs_with_contact) == (counted['count'], 1)


def test_swarm_analyze_reports_them_beside_the_collisions(touching, tmp_path, capsys):
    result, run = touching
    count = result.plant_info['mujoco']['contacts']['count']
    assert main([result.bag_path, '--json', str(tmp_path / 'summary.json')]) == 0
    out = capsys.readouterr().out
    assert f'contacts: {count} physical contacts between robot bodies in total, 1 runs ' \
        'with a contact' in out
    doc = json.loads((tmp_path / 'summary.json').read_text())
    (line,) = doc['runs']
    assert line['contacts'] == count and line['collisions'] == summarize_run(run).collisions
    assert f'run touching: {line["collisions"]} collisions (centres closer than 2 r), ' \
        f'{count} physical contacts' in out
