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

"""The strategy registry (`swarm_core.strategies`) against everything that lists strategies.

README's table, the controller's parameter table and parameter file, and a throwaway
strategy registered at run time (in this process only): it becomes a valid `decide`
strategy and a valid ``strategy`` of a controller_node started in-process, which decides
with it. Adding a strategy is its module plus one `register` call.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

from conftest import WORKSPACE
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter
from swarm_clf_controller.controller_node import ControllerNode, NODE_NAME
from swarm_clf_controller.specs import CONTROLLER_SPECS, node_specs
from swarm_core.laws import finish
from swarm_core.params import SwarmClfError, SwarmParams
from swarm_core.pose_sets import PoseSet
from swarm_core.strategies import (decide, markdown_table, needs_target, register, REGISTRY,
                                   STRATEGIES, Strategy, unregister)
from swarm_ros.ros_params import help_text
import yaml

README = WORKSPACE / 'README.md'
PARAMETER_FILE = WORKSPACE / 'src' / 'swarm_ros' / 'config' / 'swarm.yaml'
LAUNCH_FILES = sorted((WORKSPACE / 'src' / 'swarm_bringup' / 'launch').glob('*.launch.xml'))
NAME = 'h1_throwaway'
WORD = re.compile(r'[a-z][a-z0-9_]*')


def _cells(line: str) -> list[str]:
    return [cell.strip() for cell in line.strip().strip('|').split('|')]


def test_readme_has_a_table_row_of_every_registered_strategy():
    lines = README.read_text(encoding='utf-8').splitlines()
    rows = markdown_table().splitlines()
    assert _cells(rows[0]) == ['strategy', 'shielded', 'target', 'V', 'description']
    assert any(_cells(line) == _cells(rows[0]) for line in lines), 'no strategy table'
    for name, row in zip(REGISTRY, rows[2:]):
        found = [line for line in lines if line.startswith(f'| `{name}` |')]
        assert found, f'README.md has no row | `{name}` | of the strategy table'
        # The row says what the registry says (README's table is markdown_table's).
        assert _cells(found[0]) == _cells(row), (found[0], row)


def _named(text: str) -> set[str]:
    return set(WORD.findall(text))


def test_the_controller_parameters_name_every_strategy():
    spec = CONTROLLER_SPECS['strategy']
    assert spec.choices is STRATEGIES  # live: a strategy registered later is a choice
    assert set(STRATEGIES) <= _named(spec.description)
    shielded = {s.name for s in REGISTRY.values() if s.shielded}
    assert shielded <= _named(CONTROLLER_SPECS['shield'].description)


def _parameter_file_misses() -> list[str]:
    """Return what the controller's section of swarm.yaml misses of the registry."""
    text = PARAMETER_FILE.read_text(encoding='utf-8')
    section = text[text.index('/**/controller_node:'):]
    misses = []
    default = yaml.safe_load(section)['/**/controller_node']['ros__parameters']['strategy']
    if default not in STRATEGIES:
        misses.append(f'strategy default {default!r}')
    # The comments point to the registry instead of listing what would lag it.
    for key in ('strategy', 'shield'):
        comment = re.search(rf'^\s+{key}:.*#(.*)$', section, re.MULTILINE).group(1)
        if len(set(STRATEGIES) & _named(comment)) > 1:
            misses.append(f'the {key} comment lists strategies: {comment.strip()!r}')
    return misses


def _readme_misses() -> list[str]:
    lines = README.read_text(encoding='utf-8').splitlines()
    rows = markdown_table().splitlines()[2:]
    return [row for row in rows if not any(_cells(line) == _cells(row) for line in lines)]


def _launch_misses(path) -> list[str]:
    arg = ET.parse(path).getroot().find("arg[@name='strategy']")
    if arg is None:
        return []
    return ['a <choice> list'] if list(arg) else []


def lists_behind_the_registry() -> dict[str, list[str]]:
    """Return {file: what it misses} of every hand-written list of strategies."""
    found = {'README.md': _readme_misses(),
             str(PARAMETER_FILE.relative_to(WORKSPACE)): _parameter_file_misses()}
    for path in LAUNCH_FILES:
        found[str(path.relative_to(WORKSPACE))] = _launch_misses(path)
    return {name: misses for name, misses in found.items() if misses}


def test_every_list_of_strategies_follows_the_registry():
    assert lists_behind_the_registry() == {}


def _throwaway_law(poses, params, target, *, kernel, obstacles, margins):
    """Mode 1 for the even robots (g = -1), V = the target's x (so the target shows)."""
    g = np.where(np.arange(poses.shape[-2]) % 2 == 0, -1.0, 1.0)
    return finish(g, float(target[0]), g < 0)


@pytest.fixture
def throwaway():
    record = register(Strategy(NAME, _throwaway_law, shielded=True, needs_target=True,
                               has_v=True, description='a throwaway of this test'))
    yield record
    unregister(NAME)
    assert NAME not in STRATEGIES


@pytest.fixture
def context():
    ctx = Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def test_a_throwaway_strategy_is_a_decide_strategy(throwaway):
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    res = decide(NAME, poses, SwarmParams(), np.array([2.5, 0.0]))
    assert res.sigma.tolist() == [True, False, True] and res.v == 2.5 and res.v_dot == -2.0
    assert needs_target(NAME)
    assert f'| `{NAME}` | yes | yes | yes | a throwaway of this test |' in markdown_table()


def test_files_to_touch_to_add_a_strategy(throwaway, capsys):
    """Measured with the throwaway: beyond its module and its registration, what lags."""
    behind = lists_behind_the_registry()
    # Everything derived from the registry follows it with no edit (decide, the
    # controller's choices and --help, markers, animation); the hand-written lists lag.
    # README's table is the manual's: its row is written with the strategy.
    assert set(behind) == {'README.md'}, behind
    with capsys.disabled():
        print(f'\nto add a strategy: its module + strategies.py (one register call) + '
              f'{len(behind)} hand-written lists: {", ".join(sorted(behind))}')


def test_a_throwaway_strategy_is_a_controller_strategy(throwaway, context):
    n = 4
    node = ControllerNode(context=context, parameter_overrides=[
        Parameter('num_robots', value=n), Parameter('strategy', value=NAME),
        Parameter('target_x', value=1.5)])
    try:
        assert node.strategy == NAME and node.target.tolist() == [1.5, 0.0]
        poses = np.column_stack([np.arange(n) * 1.0, np.zeros(n), np.zeros(n)])
        msg = node._decide(PoseSet(7, np.arange(n), np.zeros((n, 6)), np.zeros(0, np.int64)),
                           decided=poses)
        assert msg.strategy == NAME and list(msg.modes) == [True, False, True, False]
        assert msg.v == 1.5 and msg.v_dot == -2.0 and list(msg.demoted) == []
        assert node.decisions == 1
        # A runtime change to it and back is a valid parameter value; others are not.
        assert node.set_parameters([Parameter('strategy', value='clf_ca')])[0].successful
        assert node.set_parameters([Parameter('strategy', value=NAME)])[0].successful
        refused, = node.set_parameters([Parameter('strategy', value='h1_unregistered')])
        assert not refused.successful and NAME in refused.reason
    finally:
        node.destroy_node()
    # --help lists it among the choices.
    text = help_text('swarm_clf_controller', NODE_NAME, 'doc', node_specs(NODE_NAME))
    assert re.search(rf'strategy = .* one of [a-z_, ]*\b{NAME}\b', text)


def test_without_the_registration_it_is_refused(context):
    assert NAME not in STRATEGIES
    with pytest.raises(SwarmClfError, match=NAME):
        ControllerNode(context=context, parameter_overrides=[Parameter('strategy', value=NAME)])
