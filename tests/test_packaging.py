"""Packaging metadata: SPDX license, one version, the shipped policies and task data declared as package data.

The install itself (a wheel in a fresh venv) is ``tests/test_wheel.py`` (``make wheel-check``).
"""

from __future__ import annotations

import fnmatch
import re
import sys
from pathlib import Path

import pytest

import vf_gym

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    tomllib = pytest.importorskip("tomli")

REPO = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((REPO / "pyproject.toml").read_text())


def test_license_is_an_spdx_expression():
    assert PYPROJECT["project"]["license"] == "MIT"
    req = [r for r in PYPROJECT["build-system"]["requires"] if r.startswith("setuptools")]
    # PEP 639 license expressions need setuptools >= 77
    (spec,) = req
    assert int(re.search(r">=\s*(\d+)", spec).group(1)) >= 77


def test_version_has_one_source():
    project = PYPROJECT["project"]
    assert "version" not in project and "version" in project["dynamic"]
    assert PYPROJECT["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "vf_gym.__version__"}
    assert re.fullmatch(r"\d+\.\d+\.\d+", vf_gym.__version__)


def test_every_shipped_policy_file_is_package_data():
    globs = PYPROJECT["tool"]["setuptools"]["package-data"]["vf_gym"]
    pre = REPO / "vf_gym" / "agents" / "pretrained"
    files = [p.relative_to(REPO / "vf_gym").as_posix() for p in pre.iterdir() if p.is_file()]
    assert any(f.endswith(".zip") for f in files)
    missing = [f for f in files if not any(fnmatch.fnmatch(f, g) for g in globs)]
    assert not missing, f"in vf_gym/agents/pretrained/ but not declared as package data: {missing}"


def test_every_task_data_file_is_package_data():
    globs = PYPROJECT["tool"]["setuptools"]["package-data"]["vf_gym"]
    data = REPO / "vf_gym" / "envs" / "tasks" / "data"
    files = [p.relative_to(REPO / "vf_gym").as_posix() for p in data.iterdir() if p.is_file()]
    assert "envs/tasks/data/voice_map.json" in files
    assert "envs/tasks/data/randomized_region.json" in files
    missing = [f for f in files if not any(fnmatch.fnmatch(f, g) for g in globs)]
    assert not missing, f"in vf_gym/envs/tasks/data/ but not declared as package data: {missing}"


def test_dev_extra_can_build_a_wheel():
    assert any(
        r.split(">")[0].split("=")[0].strip() == "build"
        for r in PYPROJECT["project"]["optional-dependencies"]["dev"]
    )
