"""Provenance and packaging metadata agree with each other and with the package."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import footenv

ROOT = Path(__file__).resolve().parent.parent
tomllib = pytest.importorskip("tomllib")


def _pyproject() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))


def test_licence_is_an_spdx_string_and_the_file_is_shipped():
    project = _pyproject()["project"]
    assert project["license"] == "MIT"                      # SPDX expression, not a table
    assert "LICENSE" in project["license-files"]
    assert (ROOT / "LICENSE").read_text(encoding="utf-8").startswith("MIT License")
    assert any(c.startswith("Programming Language :: Python :: 3") for c in project["classifiers"])
    assert not any(c.startswith("License ::") for c in project["classifiers"])  # SPDX replaces them


def test_versions_agree_across_package_pyproject_citation_and_changelog():
    version = _pyproject()["project"]["version"]
    assert footenv.__version__ == version
    citation = (ROOT / "CITATION.cff").read_text(encoding="utf-8")
    assert re.search(rf"^version: {re.escape(version)}$", citation, re.MULTILINE)
    preferred = citation.split("preferred-citation:", 1)[1].split("\nreferences:", 1)[0]
    assert re.search(rf"^  version: {re.escape(version)}$", preferred, re.MULTILINE)
    assert re.search(r"^  year: 20\d\d$", preferred, re.MULTILINE)
    assert f"## [{version}]" in (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")


def test_package_is_marked_typed():
    assert (Path(footenv.__file__).parent / "py.typed").is_file()
