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

"""Declare, read and guard ROS parameters from their `Spec` tables (thin glue).

The tables themselves are in each node's package (``<package>.specs``), the shared ones
in `swarm_ros.wiring`.
Ranges go into each ParameterDescriptor, so rclpy refuses an out-of-range value; the
rules across parameters (e.g. d_min < d_bar) are the core validator's, which each node
runs at start-up and, through `install_guard`, on every runtime change.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
import math
from typing import Any, Callable, Sequence

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType, SetParametersResult)
from rclpy.node import Node
from rclpy.parameter import Parameter
from swarm_core.params import SwarmClfError

_ARRAY_TYPES = {
    ParameterType.PARAMETER_DOUBLE_ARRAY: Parameter.Type.DOUBLE_ARRAY,
    ParameterType.PARAMETER_STRING_ARRAY: Parameter.Type.STRING_ARRAY,
}

_TYPES = {
    float: ParameterType.PARAMETER_DOUBLE,
    int: ParameterType.PARAMETER_INTEGER,
    str: ParameterType.PARAMETER_STRING,
    bool: ParameterType.PARAMETER_BOOL,
}


@dataclass(frozen=True)
class Spec:
    """One node parameter: default, description (with unit) and allowed range.

    An array parameter names its element type in `array_type` (a ParameterType, e.g.
    PARAMETER_DOUBLE_ARRAY) and has a tuple default, usually ``()``. `rule` is the full
    rule where the static range cannot say it (``2 r <= d_min < d_bar``): ``ros2 param
    describe`` shows it as the additional constraints.
    """

    default: Any
    description: str
    low: float | None = None
    high: float | None = None
    choices: Sequence[str] | None = None
    read_only: bool = False
    array_type: int | None = None
    rule: str | None = None


def descriptor(name: str, spec: Spec) -> ParameterDescriptor:
    """Return the ParameterDescriptor of `spec`, with its range when it has one."""
    desc = ParameterDescriptor(name=name, description=spec.description,
                               read_only=spec.read_only)
    if spec.array_type is not None:
        desc.type = spec.array_type
    else:
        desc.type = _TYPES[type(spec.default)]
    if spec.choices:
        desc.additional_constraints = 'one of: ' + ', '.join(spec.choices)
    elif spec.rule:
        desc.additional_constraints = spec.rule
    if spec.low is not None or spec.high is not None:
        if isinstance(spec.default, int) and not isinstance(spec.default, bool):
            # A missing bound is int64's end (ParameterValue's integer_value is int64).
            low_int = -2 ** 63 if spec.low is None else int(spec.low)
            high_int = 2 ** 63 - 1 if spec.high is None else int(spec.high)
            desc.integer_range = [IntegerRange(
                from_value=low_int, to_value=high_int, step=1)]
        elif isinstance(spec.default, float):
            low = -math.inf if spec.low is None else spec.low
            high = math.inf if spec.high is None else spec.high
            desc.floating_point_range = [FloatingPointRange(
                from_value=float(low), to_value=float(high), step=0.0)]
    return desc


def check_choice(name: str, value: Any, spec: Spec) -> None:
    """Raise SwarmClfError when a string parameter is not one of its choices."""
    if spec.choices and value not in spec.choices:
        raise SwarmClfError(
            f'parameter {name}={value!r} is not allowed: use one of {", ".join(spec.choices)}')


def declare(node: Node, specs: dict[str, Spec]) -> dict[str, Any]:
    """Declare every spec on `node` and return the values it starts with.

    Every parameter gets a value, so rclpy's get_parameters service (which answers
    nothing when one requested parameter is unset) serves them all. An array parameter
    (`Spec.array_type`) is declared with its type and, when no override sets it, gets
    its empty default of that type: rclpy would infer BYTE_ARRAY from a plain ``[]``,
    and rcl reads ``name: []`` in a parameter file as no value at all.

    Raises:
        rclpy.exceptions.InvalidParameterValueException: a value is out of its range.
        rclpy.exceptions.InvalidParameterTypeException: a value is of the wrong type.
        SwarmClfError: a value is not one of its choices.
    """
    values = {}
    for name, spec in specs.items():
        desc = descriptor(name, spec)
        if spec.array_type is None:
            param = node.declare_parameter(name, spec.default, desc)
        else:
            param = _declare_array(node, name, spec, desc)
        values[name] = param.value
        check_choice(name, param.value, spec)
    return values


def _declare_array(node: Node, name: str, spec: Spec,
                   desc: ParameterDescriptor) -> Parameter:
    # Declared writable, so that the default can be set; then read-only if the spec is.
    kind = _ARRAY_TYPES[spec.array_type]
    param = node.declare_parameter(name, kind, descriptor(name, replace(spec, read_only=False)))
    if param.type_ is Parameter.Type.NOT_SET:
        param = Parameter(name, kind, list(spec.default))
        result = node.set_parameters([param])[0]
        if not result.successful:
            raise SwarmClfError(f'parameter {name}: cannot set its default: {result.reason}')
    if desc.read_only:
        node.set_descriptor(name, desc)
    return node.get_parameter(name)


def install_guard(node: Node, specs: dict[str, Spec], values: dict[str, Any],
                  apply: Callable[[dict[str, Any]], None]) -> None:
    """Refuse runtime changes that fail validation; hand accepted ones to `apply`.

    `apply(candidate)` receives the full set of values after the change; it must raise
    SwarmClfError (or ValueError) to refuse it, and may keep what it needs otherwise.
    `values` is updated in place when a change is accepted.
    """
    def on_set(params: list[Parameter]) -> SetParametersResult:
        candidate = dict(values)
        for param in params:
            if param.name not in specs:
                continue
            spec = specs[param.name]
            if spec.read_only:
                return SetParametersResult(
                    successful=False, reason=f'{param.name} cannot change at runtime')
            candidate[param.name] = param.value
        try:
            for param in params:
                if param.name in specs:
                    check_choice(param.name, param.value, specs[param.name])
            apply(candidate)
        except (SwarmClfError, ValueError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        values.update(candidate)
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)


def help_text(package: str, node_name: str, doc: str, specs: dict[str, Spec]) -> str:
    """Return the --help text of a node: usage, its docstring and every parameter."""
    lines = [f'usage: ros2 run {package} {node_name} [--ros-args [--params-file FILE] '
             '[-p NAME:=VALUE ...]]', '', doc.strip(), '',
             "Parameters (defaults: Table 1 of the paper; every node's are in the file "
             'share/swarm_ros/config/swarm.yaml):']
    for name, spec in specs.items():
        default = repr(list(spec.default) if spec.array_type is not None else spec.default)
        rng = ''
        if spec.choices:
            rng = ' one of ' + ', '.join(spec.choices)
        elif spec.low is not None or spec.high is not None:
            low = '-inf' if spec.low is None else f'{spec.low:g}'
            high = 'inf' if spec.high is None else f'{spec.high:g}'
            rng = f' range [{low}, {high}]'
        flag = ' (read-only)' if spec.read_only else ''
        lines.append(f'  {name} = {default}{rng}{flag}')
        lines.append(f'      {spec.description}')
    return '\n'.join(lines)


def wants_help(argv: Sequence[str] | None) -> bool:
    """Return True when the arguments before any ``--ros-args`` ask for -h or --help.

    Only the raw words are looked at, so a bad ROS argument (e.g. a missing params file)
    is left for rclpy.init to report.
    """
    import sys

    args = list(sys.argv if argv is None else argv)[1:]
    if '--ros-args' in args:
        args = args[:args.index('--ros-args')]
    return '-h' in args or '--help' in args
