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


"""Run names: one plain folder inside bag_dir, anything else refused by name."""

from __future__ import annotations

import os
from pathlib import Path
import random

import pytest
from swarm_core.params import SwarmClfError
from swarm_ros.topics import check_run_name, MAX_RUN_NAME

PLAIN = ('demo', 'clf_ca_n6_seed1', 'run_20261218_112000', 'a.b-c', 'A', '_x', '0',
         'x..y', 'x' * MAX_RUN_NAME)
NOT_PLAIN = ('', '.', '..', '../../escaped_run', '../x', 'a/..', '/tmp/escaped_run', 'a/b',
             'a/', '/', '//', 'a\0b', '\0', '-rf', '--help', '.hidden', 'a b', ' a', 'a\n',
             'x' * (MAX_RUN_NAME + 1), 'caf\u00e9', 'a\\b', 'a:b', '*', '~', '$HOME')


@pytest.mark.parametrize('name', PLAIN)
def test_a_plain_name_is_kept(name, tmp_path):
    assert check_run_name(name) == name
    # It names a folder directly inside bag_dir, as os.path.join makes it.
    assert Path(os.path.join(tmp_path, name)).resolve().parent == tmp_path.resolve()


@pytest.mark.parametrize('name', NOT_PLAIN)
def test_anything_else_is_refused_with_the_parameter_the_value_and_the_rule(name):
    with pytest.raises(SwarmClfError) as info:
        check_run_name(name)
    text = str(info.value)
    assert text.startswith(f'invalid run_name={name!r}: ')
    assert 'one plain folder name inside bag_dir' in text


@pytest.mark.parametrize('value', [None, 3, b'demo', ['demo']])
def test_a_name_that_is_no_string_is_refused(value):
    with pytest.raises(SwarmClfError, match='invalid run_name='):
        check_run_name(value)


def test_no_accepted_name_leaves_bag_dir(tmp_path):
    # Random names over an alphabet rich in path syntax: every name that is kept is one
    # component directly inside bag_dir, and a kept name never starts with '-' or '.'.
    rng = random.Random(19)
    alphabet = 'ab_.-/\0 \\~'
    kept = 0
    for _ in range(5000):
        name = ''.join(rng.choice(alphabet) for _ in range(rng.randint(1, 6)))
        try:
            check_run_name(name)
        except SwarmClfError:
            continue
        kept += 1
        assert name[0] not in '-.' and '/' not in name and '\0' not in name
        assert Path(os.path.join(tmp_path, name)).resolve().parent == tmp_path.resolve()
    assert kept > 100  # the property was tested on names that were kept
