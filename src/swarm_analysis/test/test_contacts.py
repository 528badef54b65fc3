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

"""The physical contacts a physics plant reports, beside the distance-based collisions.

A synthetic bag stands for a mujoco_plant run: its /swarm/simulator_info is published
again as the contacts change (``mujoco.contacts``, as swarm_mujoco's Contacts.as_dict
gives them), and only the last one holds them all. A bag without contacts (a kinematic
plant) gives the summaries it gave before contacts were reported: no contact key at all.
"""

from __future__ import annotations

import csv
import json

import pytest
from swarm_analysis.analyze_cli import main
from swarm_analysis.run_data import PhysicalContacts, read_run
from swarm_analysis.summary import (CONTACT_GROUP_FIELDS, CONTACT_RUN_FIELDS, group_fields,
                                    run_fields, summarize, summarize_run, summary_table,
                                    write_runs_csv, write_summary_csv, write_summary_json)
from swarm_analysis.synthetic import write_run

NONE_YET = {'count': 0, 'first_time': None, 'steps': 0, 'pairs': []}
FIRST = {'count': 1, 'first_time': 0.099, 'steps': 3, 'pairs': [[0, 2, 0.099]]}
LAST = {'count': 4, 'first_time': 0.099, 'steps': 11,
        'pairs': [[0, 2, 0.099], [1, 2, 0.231]]}


def mujoco_info(contacts: dict) -> dict:
    """Return the part of mujoco_plant's description that holds the contacts."""
    return {'plant': 'mujoco', 'mujoco': {'command_input': 'modes', 'contacts': contacts}}


def touching_run(path, seed: int = 0):
    """Write a run whose plant reports no contact at step 0, one at 3, four at 8."""
    return write_run(path, n=3, steps=12, seed=seed, info_updates=[
        (0, mujoco_info(NONE_YET)), (3, mujoco_info(FIRST)), (8, mujoco_info(LAST))])


def test_the_last_description_gives_the_contacts_of_the_run(tmp_path):
    run = read_run(touching_run(tmp_path / 'touch').path)
    assert run.topic_counts['/swarm/simulator_info'] == 4
    assert run.contacts == PhysicalContacts(4, 11, 0.099, ((0, 2, 0.099), (1, 2, 0.231)))
    assert not run.warnings
    # The run's description is still the first one (seed, parameters, ...).
    assert 'mujoco' not in run.run_info['simulator'] and run.seed == 0
    line = summarize_run(run)
    assert (line.contacts, line.contact_steps, line.contact_first_time) == (4, 11, 0.099)
    assert line.pairs_text() == '0-2; 1-2'
    # The synthetic poses never come within 2 r: contacts and collisions are apart.
    assert line.collisions == 0


def test_a_contact_free_physics_run_reports_zero_contacts(tmp_path):
    run = read_run(write_run(tmp_path / 'free', n=3, steps=12,
                             info_updates=[(5, mujoco_info(NONE_YET))]).path)
    assert run.contacts == PhysicalContacts(0, 0, None, ())
    doc = summarize([summarize_run(run)]).as_dict()
    assert doc['runs'][0]['contacts'] == 0 and doc['runs'][0]['contact_first_time'] is None
    assert doc['groups'][0]['contacts_total'] == 0
    assert doc['groups'][0]['runs_with_contact'] == 0


def test_a_group_counts_its_contacts_and_the_runs_that_had_one(tmp_path):
    lines = [summarize_run(read_run(touching_run(tmp_path / f'touch_{i}', seed=i).path))
             for i in range(2)]
    free = write_run(tmp_path / 'free', n=3, steps=12, seed=5,
                     info_updates=[(2, mujoco_info(NONE_YET))])
    lines.append(summarize_run(read_run(free.path)))
    summary = summarize(lines)
    (group,) = summary.groups
    assert (group.contacts_total, group.runs_with_contact) == (8, 2)
    assert (group.collisions_total, group.runs_with_collision) == (0, 0)

    doc = json.loads(write_summary_json(summary, tmp_path / 'summary.json').read_text())
    keys = list(doc['groups'][0])
    at = keys.index('runs_with_collision')
    assert keys[at + 1:at + 3] == list(CONTACT_GROUP_FIELDS)
    assert doc['groups'][0]['contacts_total'] == 8
    run = doc['runs'][0]
    keys = list(run)
    at = keys.index('collision_steps')
    assert keys[at + 1:at + 5] == list(CONTACT_RUN_FIELDS)
    assert run['contact_pairs'] == [[0, 2, 0.099], [1, 2, 0.231]]

    with write_summary_csv(summary, tmp_path / 'summary.csv').open() as f:
        reader = csv.DictReader(f)
        rows = list(reader)
    assert reader.fieldnames == group_fields(contacts=True)
    assert (rows[0]['contacts_total'], rows[0]['runs_with_contact']) == ('8', '2')
    with write_runs_csv(summary, tmp_path / 'runs.csv').open() as f:
        reader = csv.DictReader(f)
        rows = list(reader)
    assert reader.fieldnames == run_fields(contacts=True)
    assert [r['contacts'] for r in rows] == ['4', '4', '0']
    assert [r['contact_pairs'] for r in rows] == ['0-2; 1-2', '0-2; 1-2', '']
    assert [r['contact_first_time'] for r in rows] == ['0.099', '0.099', '']

    text = summary_table(summary)
    assert 'collisions: 0 in total, 0 runs with a collision' in text
    assert 'contacts: 8 physical contacts between robot bodies in total, 2 runs with a ' \
        'contact' in text


def test_runs_without_contacts_beside_runs_with_them_are_unknown_not_zero(tmp_path):
    kinematic = summarize_run(read_run(write_run(tmp_path / 'kin', n=3, steps=12).path))
    physics = summarize_run(read_run(touching_run(tmp_path / 'touch').path))
    summary = summarize([kinematic, physics])
    doc = summary.as_dict()
    assert doc['runs'][0]['contacts'] is None and doc['runs'][0]['contact_pairs'] is None
    assert doc['runs'][1]['contacts'] == 4
    assert doc['groups'][0]['contacts_total'] == 4
    # A group none of whose runs reports contacts has the keys, as null.
    other = summarize([kinematic, summarize_run(read_run(
        write_run(tmp_path / 'sa', n=3, steps=12, strategy='sa').path))] + [physics])
    sa = next(g for g in other.as_dict()['groups'] if g['strategy'] == 'sa')
    assert sa['contacts_total'] is None and sa['runs_with_contact'] is None
    assert 'contacts:' not in summary_table(other).split('sa, N = 3')[1]


def test_a_bag_without_contacts_gives_the_summaries_without_contact_keys(tmp_path):
    run = read_run(write_run(tmp_path / 'kin', n=3, steps=12).path)
    assert run.contacts is None
    summary = summarize([summarize_run(run)])
    assert not summary.contacts_known
    doc = json.loads(write_summary_json(summary, tmp_path / 'summary.json').read_text())
    assert list(doc['runs'][0]) == run_fields()
    assert not set(CONTACT_RUN_FIELDS) & set(doc['runs'][0])
    assert not set(CONTACT_GROUP_FIELDS) & set(doc['groups'][0])
    for write, fields in ((write_summary_csv, group_fields()), (write_runs_csv, run_fields())):
        with write(summary, tmp_path / 'out.csv').open() as f:
            assert csv.DictReader(f).fieldnames == fields
    assert not set(CONTACT_RUN_FIELDS) & set(run_fields())
    assert 'contacts' not in summary_table(summary)


@pytest.mark.parametrize('record', [
    {'count': -1, 'steps': 0, 'pairs': []},
    {'count': 1, 'steps': 1, 'first_time': 'soon', 'pairs': []},
    {'count': 1, 'steps': 1, 'first_time': 0.1, 'pairs': [[0, 1]]},
    [1, 2, 3],
])
def test_an_unreadable_contacts_record_is_a_warning_not_a_count(tmp_path, record):
    run = read_run(write_run(tmp_path / 'bad', n=3, steps=12,
                             info_updates=[(4, mujoco_info(record))]).path)
    assert run.contacts is None
    assert any('contacts' in w and 'unknown' in w for w in run.warnings)


def test_swarm_analyze_prints_the_contacts_beside_the_collisions(tmp_path, capsys):
    touching_run(tmp_path / 'touch')
    assert main([str(tmp_path / 'touch'), '--out', str(tmp_path / 'out')]) == 0
    out = capsys.readouterr().out
    assert 'contacts: 4 physical contacts between robot bodies in total, 1 runs' in out
    assert 'run touch: 0 collisions (centres closer than 2 r), 4 physical contacts ' \
        'between robot bodies (11 physics steps, first at 0.099 s, pairs 0-2; 1-2)' in out
    assert json.loads((tmp_path / 'out' / 'summary.json').read_text())['runs'][0][
        'contacts'] == 4
    write_run(tmp_path / 'kin', n=3, steps=12)
    assert main([str(tmp_path / 'kin')]) == 0
    assert 'contact' not in capsys.readouterr().out
