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

"""swarm_experiment and swarm_sweep read --arena alike (one argument type)."""

from __future__ import annotations

import pytest
from swarm_bringup import experiment, sweep

#: Each command's parser, and the other arguments it requires.
PARSERS = [(experiment.build_parser, ['--name', 'x']), (sweep.build_parser, [])]


@pytest.mark.parametrize('parser, required', PARSERS)
def test_an_arena_is_width_x_height(parser, required):
    assert parser().parse_args([*required, '--arena', '3.2x2.0']).arena == (3.2, 2.0)
    assert parser().parse_args([*required, '--arena', '4X1.5']).arena == (4.0, 1.5)


@pytest.mark.parametrize('parser, required', PARSERS)
@pytest.mark.parametrize('text', ['3.2', '3x2x1', 'ax2', '0x2.0', '3.2x-1', 'nanx2'])
def test_a_bad_or_empty_arena_is_refused_by_both(parser, required, text, capsys):
    with pytest.raises(SystemExit) as exit_info:
        parser().parse_args([*required, '--arena', text])
    assert exit_info.value.code == 2
    assert f'arena {text!r}' in capsys.readouterr().err
