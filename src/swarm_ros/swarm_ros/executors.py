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

"""The one executor every swarm node spins on (thin glue)."""

from __future__ import annotations

from rclpy.context import Context
from rclpy.executors import Executor
from rclpy.experimental import EventsExecutor


def make_executor(context: Context | None = None) -> Executor:
    """Return the executor of the swarm nodes: rclpy's EventsExecutor.

    A lockstep run of the graph takes about half the wall time it takes on the
    SingleThreadedExecutor (scripts/bench_graph.py measures both), and the shared notes
    measured 2-3 times less CPU per topic at 50-200 topics.
    """
    return EventsExecutor(context=context)
