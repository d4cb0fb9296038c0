"""Documentation: every public module, class and function of footenv has a docstring
(the API reference is the docstrings), and the tutorial's commands exist."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re
from pathlib import Path

import pytest

import footenv

ROOT = Path(__file__).resolve().parent.parent


def _modules():
    names = ["footenv"]
    for info in pkgutil.walk_packages(footenv.__path__, "footenv."):
        # commands: argparse wiring (documented by --help); fmu: FMI callbacks, documented by
        # the FMI standard and the variable table of the module doc
        if info.name.endswith("__main__") or info.name.startswith(("footenv.commands", "footenv.fmu.")):
            continue
        names.append(info.name)
    return names


def _public_members(module):
    for name, obj in vars(module).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != module.__name__:
            continue
        if inspect.isclass(obj) or inspect.isfunction(obj):
            yield name, obj
            if inspect.isclass(obj):
                for attr, member in vars(obj).items():
                    if attr.startswith("_") or attr == "to_dict" or not inspect.isfunction(member):
                        continue            # to_dict: the JSON form of a result, units in the keys
                    yield f"{name}.{attr}", getattr(obj, attr)


@pytest.mark.parametrize("module_name", _modules())
def test_public_api_has_docstrings(module_name):
    module = importlib.import_module(module_name)
    assert inspect.getdoc(module), f"{module_name}: module docstring missing"
    missing = [name for name, obj in _public_members(module) if not inspect.getdoc(obj)]
    assert not missing, f"{module_name}: no docstring for {missing}"


def test_tutorial_commands_are_real_commands():
    """Every `footenv ...` line of the tutorial parses with the command line as it is."""
    from footenv.cli import build_parser
    text = (ROOT / "docs" / "your-own-foot.md").read_text(encoding="utf-8")
    commands = re.findall(r"^(footenv [^\n#]+?)\s*(?:#.*)?$", text, re.MULTILINE)
    assert len(commands) >= 4
    parser = build_parser()
    for line in commands:
        parser.parse_args(line.split()[1:])


def _github_anchor(heading: str) -> str:
    """The anchor GitHub gives a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def test_readme_contents_link_to_its_headings_and_usage_comes_first():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    prose = re.sub(r"```.*?```", "", text, flags=re.DOTALL)
    headings = re.findall(r"^#{2,3} (.+)$", prose, re.MULTILINE)
    anchors = {_github_anchor(h) for h in headings}
    links = re.findall(r"\]\(#([^)]+)\)", prose)
    assert links and not [a for a in links if a not in anchors]
    order = [h.split(":")[0] for h in re.findall(r"^## (.+)$", prose, re.MULTILINE)]
    assert order.index("Quickstart") < order.index("Replaying a stance") < order.index("What is in the model")
    assert order.index("What is in the model") < order.index("Limitations")
    quickstart = re.search(r"## Quickstart\n.*?```bash\n(.*?)```", text, re.DOTALL).group(1)
    assert quickstart.splitlines()[-1] == "python -m pytest" and len(quickstart.splitlines()) == 2
