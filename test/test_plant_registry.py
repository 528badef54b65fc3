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

"""A plant is a package of its own: one made here, at test time, joins the graph.

The throwaway package (created under tmp_path, found through a .dist-info with an
entry_points.txt, as an installed package's egg-info holds one) declares the plant
toy_plant in the group swarm_clf.plants. Nothing in the workspace names it, yet the
plant lookup, the graph's node tables and values, swarm_experiment's --plant and the
lockstep runner take it: adding a plant is one new package and no edit elsewhere.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
from pathlib import Path
import sys
import textwrap

from conftest import WORKSPACE
import pytest
from swarm_bringup import graph
from swarm_core.params import SwarmClfError
from swarm_ros.plant_registry import find_plant, Plant, plant_argument, plant_name, plants

TOY_SPECS = """
from swarm_ros.plant_registry import Plant
from swarm_ros.ros_params import Spec
from swarm_ros.wiring import plant_specs

SPECS = plant_specs({'spacing': Spec(0.5, 'Spacing of the initial row of robots [m]',
                                     0.01, 10.0, read_only=True)})


def graph_parameters(config):
    return {'spacing': 0.4}


PLANT = Plant(name='toy_plant', package='toy_plant', specs=SPECS,
              node_class='toy_plant.node:ToyPlant', description='a plant of a test',
              graph_parameters=graph_parameters)
"""

TOY_NODE = """
import numpy as np
from swarm_core.dynamics import step
from swarm_ros.plant import PlantNode
from toy_plant.specs import SPECS


class ToyPlant(PlantNode):

    def __init__(self, **kwargs):
        super().__init__('toy_plant', SPECS, **kwargs)
        self.start()

    def random_initial_poses(self, n):
        return np.array([[self._values['spacing'] * i, 0.0, 0.0] for i in range(n)])

    def advance(self, modes):
        return step(self.poses, modes, self.params)

    def extra_info(self):
        return {'plant': 'toy', 'spacing': self._values['spacing']}
"""


def make_package(root: Path, entry_points: str) -> None:
    """Write the package toy_plant under `root`, with a dist-info of `entry_points`."""
    package = root / 'toy_plant'
    package.mkdir()
    (package / '__init__.py').write_text('')
    (package / 'specs.py').write_text(TOY_SPECS)
    (package / 'node.py').write_text(TOY_NODE)
    info = root / 'toy_plant-0.1.dist-info'
    info.mkdir()
    (info / 'METADATA').write_text('Metadata-Version: 2.1\nName: toy-plant\nVersion: 0.1\n')
    (info / 'entry_points.txt').write_text(textwrap.dedent(entry_points))


@pytest.fixture
def toy_plant(tmp_path, monkeypatch):
    """Install the throwaway plant package for this test (on sys.path)."""
    make_package(tmp_path, """
        [swarm_clf.plants]
        toy_plant = toy_plant.specs:PLANT
        """)
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.invalidate_caches()
    yield tmp_path
    for name in [m for m in sys.modules if m == 'toy_plant' or m.startswith('toy_plant.')]:
        del sys.modules[name]


def test_the_workspace_names_no_toy_plant():
    names = []
    for path in (WORKSPACE / 'src').rglob('*'):
        if path.is_file() and path.suffix in {'.py', '.xml', '.yaml', '.cfg', '.txt'}:
            if 'toy_plant' in path.read_text(encoding='utf-8', errors='replace'):
                names.append(str(path))
    makefile = (WORKSPACE / 'Makefile').read_text(encoding='utf-8')
    assert not names and 'toy_plant' not in makefile


def test_the_workspace_plants_are_found_through_their_entry_points():
    found = plants()
    assert {'simulator_node', 'robotarium_plant'} <= set(found)
    assert found['simulator_node'].package == 'swarm_kinematic_sim'
    assert found['robotarium_plant'].package == 'swarm_robotarium'
    assert found['robotarium_plant'].integrator == 'euler'
    assert 'toy_plant' not in found


def test_a_new_plant_package_is_found(toy_plant):
    plant = find_plant('toy_plant')
    assert isinstance(plant, Plant) and plant.package == 'toy_plant'
    assert 'toy_plant' in graph.NODES and graph.PACKAGES['toy_plant'] == 'toy_plant'
    specs = graph.node_specs('toy_plant')
    assert specs['spacing'].default == 0.5 and specs['r'].read_only
    values = graph.node_parameters(graph.GraphConfig(plant='toy_plant', seed=4))
    assert values['toy_plant']['spacing'] == 0.4 and values['toy_plant']['seed'] == 4
    assert 'arena_width' not in values['toy_plant']
    values = graph.node_parameters(graph.GraphConfig(plant='toy_plant',
                                                     plant_options={'spacing': 0.3}))
    assert values['toy_plant']['spacing'] == 0.3
    with pytest.raises(KeyError, match='declares no parameter'):
        graph.node_parameters(graph.GraphConfig(plant='toy_plant',
                                                plant_options={'no_such': 1}))


def test_controller_options_reach_the_controller_and_are_checked():
    from swarm_bringup import graph
    values = graph.node_parameters(graph.GraphConfig(
        controller_options={'shield_margin': 0.01, 'plant_latency': 2}))
    assert values['controller_node']['shield_margin'] == 0.01
    assert values['controller_node']['plant_latency'] == 2
    assert 'shield_margin' not in values['simulator_node']
    with pytest.raises(KeyError, match='controller_node declares no parameter no_such'):
        graph.node_parameters(graph.GraphConfig(controller_options={'no_such': 1}))


def test_swarm_experiment_offers_a_new_plant(toy_plant):
    from swarm_bringup.experiment import build_parser
    args = build_parser().parse_args(['--name', 'x', '--plant', 'toy_plant'])
    assert args.plant == 'toy_plant'


def test_the_lockstep_runner_runs_a_new_plant(toy_plant, tmp_path):
    from swarm_bringup.lockstep import plant_class, run_graph
    assert plant_class('toy_plant').__name__ == 'ToyPlant'
    result = run_graph(graph.GraphConfig(plant='toy_plant', duration=0.33, record=False,
                                         run_name='toy', bag_dir=str(tmp_path / 'bags')),
                       log_level='warn')
    assert result.steps == 10
    assert result.plant_info['plant'] == 'toy' and result.plant_info['spacing'] == 0.4
    assert result.decisions >= 10 and result.final_metrics is not None


def test_an_unknown_plant_names_the_installed_ones():
    with pytest.raises(SwarmClfError, match='simulator_node'):
        find_plant('gazebo_plant')
    with pytest.raises(KeyError):
        graph.node_specs('gazebo_plant')


def test_an_entry_point_that_is_no_plant_is_refused(tmp_path, monkeypatch):
    make_package(tmp_path, """
        [swarm_clf.plants]
        toy_plant = toy_plant.specs:SPECS
        """)
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.invalidate_caches()
    try:
        with pytest.raises(TypeError, match='not a Plant'):
            plants()
    finally:
        for name in [m for m in sys.modules if m.startswith('toy_plant')]:
            del sys.modules[name]


def test_a_plant_is_found_by_its_short_name():
    assert plant_name('mujoco') == 'mujoco_plant'
    assert find_plant('mujoco').package == 'swarm_mujoco'
    assert plant_name('simulator') == 'simulator_node'
    assert plant_name('robotarium') == 'robotarium_plant'
    for name in plants():
        assert plant_name(name) == name and find_plant(name).name == name
    with pytest.raises(SwarmClfError, match=r'mujoco_plant \(mujoco\)'):
        find_plant('gazebo')
    for name in ('plant', '_plant', 'mujoco_', 'mujoco_node', 'swarm_mujoco'):
        with pytest.raises(SwarmClfError, match='simulator_node'):
            plant_name(name)


def test_a_short_name_two_plants_share_is_refused(tmp_path, monkeypatch):
    make_package(tmp_path, """
        [swarm_clf.plants]
        toy_plant = toy_plant.specs:PLANT
        toy_node = toy_plant.twin:PLANT
        """)
    (tmp_path / 'toy_plant' / 'twin.py').write_text(
        'import dataclasses\nfrom toy_plant.specs import PLANT as TOY\n'
        "PLANT = dataclasses.replace(TOY, name='toy_node')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.invalidate_caches()
    try:
        with pytest.raises(SwarmClfError, match='toy_node and toy_plant'):
            find_plant('toy')
        assert find_plant('toy_node').name == 'toy_node'
        assert plant_name('toy_plant') == 'toy_plant' and plant_name('mujoco') == 'mujoco_plant'
    finally:
        for name in [m for m in sys.modules if m == 'toy_plant' or m.startswith('toy_plant.')]:
            del sys.modules[name]


def test_a_new_plant_is_found_by_its_short_name(toy_plant):
    assert find_plant('toy').name == 'toy_plant'


def test_the_runners_take_a_short_name(capsys):
    parser = argparse.ArgumentParser()
    parser.add_argument('--plant', type=plant_argument, choices=list(plants()))
    assert parser.parse_args(['--plant', 'mujoco']).plant == 'mujoco_plant'
    with pytest.raises(SystemExit):
        parser.parse_args(['--plant', 'gazebo'])
    assert 'robotarium_plant (robotarium)' in capsys.readouterr().err


def test_make_demo_takes_a_short_name():
    # make demo PLANT=mujoco: scripts/run_demo.py --plant mujoco.
    spec = importlib.util.spec_from_file_location('run_demo',
                                                  WORKSPACE / 'scripts' / 'run_demo.py')
    run_demo = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(run_demo)
    assert run_demo.parse_args(['--plant', 'mujoco']).plant == 'mujoco_plant'
