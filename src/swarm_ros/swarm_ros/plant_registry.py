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

"""The plants of the graph, found through the entry-point group ``swarm_clf.plants``.

A plant package declares itself in its setup.py, one entry point per plant, whose name is
the plant's node name (its executable) and whose object is a `Plant` record::

    entry_points={
        'console_scripts': ['my_plant = my_pkg.my_plant_node:main'],
        'swarm_clf.plants': ['my_plant = my_pkg.specs:PLANT'],
    },

The record says everything the runners (swarm_bringup's run_graph, swarm_experiment,
make demo) and the parameter-file check need: its package and executable, its full
parameter table, its node class (a `swarm_ros.plant.PlantNode`, imported only when a run
asks for it) and how a graph run's values become its own parameters. Adding a plant is a
new package and nothing else: no edit here or in swarm_bringup. A runner takes a plant by
its name or by its short name, the name without _plant or _node (mujoco for mujoco_plant)
when no other plant has it (`plant_name`, `plant_argument`).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
import importlib
from importlib.metadata import entry_points
from typing import Any, Callable, Mapping

from swarm_core.params import SwarmClfError
from swarm_ros.ros_params import Spec

__all__ = ['arena_parameters', 'ENTRY_POINT_GROUP', 'Plant', 'find_plant', 'plant_argument',
           'plant_name', 'plants', 'short_name']

#: The entry-point group plant packages declare their `Plant` records in.
ENTRY_POINT_GROUP = 'swarm_clf.plants'

#: What a plant's short name leaves out of its name (mujoco for mujoco_plant).
SHORT_NAME_SUFFIXES = ('_plant', '_node')


def _no_own_parameters(config: Any) -> dict[str, Any]:
    return {}


def arena_parameters(name: str) -> Callable[[Any], dict[str, Any]]:
    """Return the `Plant.graph_parameters` of a plant whose own values are its arena.

    For a plant with random initial poses in ``arena_width`` x ``arena_height`` and no
    barrier certificate (simulator_node, mujoco_plant).

    Args:
        name: The plant's node name, for the error.

    """
    def graph_parameters(config: Any) -> dict[str, Any]:
        if config.barrier_certificate != 'none':
            raise SwarmClfError('barrier_certificate', config.barrier_certificate,
                                f"'none' with plant {name} (rps's barrier certificates "
                                'need plant robotarium_plant)')
        return {'arena_width': config.arena[0], 'arena_height': config.arena[1]}
    return graph_parameters


@dataclass(frozen=True)
class Plant:
    """One plant of the graph, as its package declares it.

    Attributes:
        name: Node name and executable (``ros2 run <package> <name>``), and the name of
            its entry point and of its section of the parameter file.
        package: The ROS package that installs the executable.
        specs: Every parameter the node declares (`swarm_ros.wiring.plant_specs` of its
            own table).
        node_class: ``'module:Class'`` of its `swarm_ros.plant.PlantNode`.
        description: One line for ``--help`` lists.
        graph_parameters: Given a graph run (swarm_bringup.graph.GraphConfig: it reads
            `arena`, `barrier_certificate`, `safety_radius` or whatever it needs), return
            the values of the plant's own parameters (beyond the protocol's, which the
            graph sets), or raise SwarmClfError for a run it cannot do.
        integrator: The robot model's integrator that matches this plant ('euler' for a
            plant that integrates forward Euler), the runners' default with it.

    """

    name: str
    package: str
    specs: Mapping[str, Spec]
    node_class: str
    description: str = ''
    graph_parameters: Callable[[Any], Mapping[str, Any]] = _no_own_parameters
    integrator: str = 'exact'

    def load_class(self) -> type:
        """Import and return the node class (`node_class`)."""
        module, _, name = self.node_class.partition(':')
        cls: type = getattr(importlib.import_module(module), name)
        return cls


def plants() -> dict[str, Plant]:
    """Return every installed plant by name, in name order.

    Raises:
        TypeError: An entry point of the group is not a `Plant`, or not under its name.

    """
    found: dict[str, Plant] = {}
    for point in entry_points(group=ENTRY_POINT_GROUP):
        plant = point.load()
        if not isinstance(plant, Plant) or plant.name != point.name:
            raise TypeError(f'entry point {point.name} = {point.value} of '
                            f'{ENTRY_POINT_GROUP} is not a Plant named {point.name!r}')
        found[point.name] = plant
    return dict(sorted(found.items()))


def short_name(name: str) -> str | None:
    """Return a plant's short name: `name` without its _plant or _node suffix, or None."""
    for suffix in SHORT_NAME_SUFFIXES:
        if name.endswith(suffix) and len(name) > len(suffix):
            return name[:-len(suffix)]
    return None


def plant_name(name: str, found: Mapping[str, Plant] | None = None) -> str:
    """Return the name of the installed plant `name` names: itself, or its short name's.

    A short name (mujoco for mujoco_plant, simulator for simulator_node) is taken when
    exactly one installed plant has it.

    Args:
        name: A plant's name or short name.
        found: The installed plants (default `plants()`).

    Raises:
        SwarmClfError: No installed plant has that name, or more than one that short
            name (names the installed ones).

    """
    found = plants() if found is None else found
    if name in found:
        return name
    matches = [full for full in found if short_name(full) == name]
    if len(matches) == 1:
        return matches[0]
    if matches:
        raise SwarmClfError('plant', name, 'a short name of one plant only, not of '
                            f'{" and ".join(matches)}: give the full name')
    shorts = [f'{full} ({short_name(full)})' if short_name(full) else full for full in found]
    raise SwarmClfError('plant', name, 'one of the installed plants (entry points '
                        f'{ENTRY_POINT_GROUP}), by name or short name: ' + ', '.join(shorts))


def plant_argument(name: str) -> str:
    """Return `plant_name(name)`, as an argparse ``type`` (its error is the parser's).

    Raises:
        argparse.ArgumentTypeError: `name` names no installed plant, or several.

    """
    try:
        return plant_name(name)
    except SwarmClfError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def find_plant(name: str) -> Plant:
    """Return the installed plant `name` (its name, or its short name: `plant_name`).

    Raises:
        SwarmClfError: No plant of that name is installed (names the ones that are), or
            a short name that more than one has.

    """
    found = plants()
    return found[plant_name(name, found)]
