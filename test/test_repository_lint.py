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

"""Checks the stock ament linters make, where the linter is not installable here.

ament_flake8 and ament_pep257 run from each package's test/ folder. ament_copyright and
ament_xmllint are not on PyPI: on a real ROS install each package's test_copyright.py
runs ament_copyright; here these tests check the same headers, and every XML file of the
repository is parsed and each package.xml validated by catkin_pkg (format 3).
"""

from __future__ import annotations

from pathlib import Path
import subprocess
import xml.dom.minidom

from catkin_pkg.package import parse_package
from conftest import WORKSPACE
import pytest

HEADER = (WORKSPACE / 'tools' / 'license_header.txt').read_text().splitlines()


def tracked(pattern: str) -> list[Path]:
    out = subprocess.run(['git', 'ls-files', '--cached', '--others', '--exclude-standard',
                          pattern], cwd=WORKSPACE, capture_output=True, text=True, check=True)
    return [WORKSPACE / line for line in out.stdout.splitlines() if line]


PYTHON_FILES = [p for p in tracked('*.py') if p.exists()]
XML_FILES = [p for p in tracked('*.xml') if p.exists()]
PACKAGE_XMLS = [p for p in XML_FILES if p.name == 'package.xml']


def test_there_are_files_to_check():
    assert len(PYTHON_FILES) > 10 and len(PACKAGE_XMLS) >= 10


@pytest.mark.parametrize('path', PYTHON_FILES, ids=lambda p: str(p.relative_to(WORKSPACE)))
def test_python_file_has_apache_copyright_header(path):
    lines = path.read_text().splitlines()
    if lines and lines[0].startswith('#!'):
        lines = lines[1:]
    assert lines[:len(HEADER)] == HEADER, f'{path} lacks the Apache-2.0 header'


@pytest.mark.parametrize('path', XML_FILES, ids=lambda p: str(p.relative_to(WORKSPACE)))
def test_xml_is_well_formed(path):
    xml.dom.minidom.parse(str(path))


@pytest.mark.parametrize('path', PACKAGE_XMLS, ids=lambda p: p.parent.name)
def test_package_xml_is_valid_format_3(path):
    package = parse_package(str(path))
    package.validate()
    assert package.package_format == 3
    assert package.name == path.parent.name
    assert package.licenses == ['Apache-2.0']
