"""Every footenv name an example script imports exists: the examples follow the package's layout."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").rglob("*.py"))


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_every_footenv_import_of_an_example_resolves(script):
    tree = ast.parse(script.read_text(encoding="utf-8"), filename=str(script))
    missing = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").split(".")[0] == "footenv":
            module = importlib.import_module(node.module)
            missing += [f"{node.module}.{a.name} (line {node.lineno})" for a in node.names
                        if not hasattr(module, a.name) and not _is_module(f"{node.module}.{a.name}")]
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] == "footenv":
                    importlib.import_module(a.name)
    assert not missing, f"{script.name} imports names footenv does not have: {missing}"


def _is_module(name: str) -> bool:
    try:
        importlib.import_module(name)
    except ImportError:
        return False
    return True
