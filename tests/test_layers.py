"""The package's folders are its layers (the table in footenv/__init__.py): an import
never runs up a layer or sideways, only footenv/physics/ talks to pymunk, the folders
import each other without a circle, and ``import footenv`` alone builds nothing.

Every module's imports are read with ``ast`` (absolute and relative ones, those inside
functions too), so a new module in a known folder is checked without being listed; a
new folder fails until it is given a rank here.
"""

from __future__ import annotations

import ast
import importlib
import json
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

import footenv

PACKAGE = Path(footenv.__file__).resolve().parent

# folder (or top-level module) -> rank, in the order the data flows. A module may import
# its own folder and any folder of a lower rank, never one of its own rank or higher.
RANK = {
    "common": 0,
    "design": 1, "stance": 1, "analysis": 1,     # each imports only common
    "chain": 2,
    "physics": 3,
    "protocols": 4,
    "envs": 5, "fmu": 5,                         # two faces, neither imports the other
    "benchmarks": 6,
    "sweep": 7,
    "commands": 8, "cli": 8,                     # cli.py wires commands/ by name (importlib)
    "__main__": 9,                               # python -m footenv
}
# re-export paths for users: footenv/__init__.py (the lazy public face) and the shims
# footenv.model and footenv.plots; they import any layer and no module imports them
FACES = {"__init__", "model", "plots"}
SHIMS = ("footenv.model", "footenv.plots")
# the package root may be imported for its own metadata only (footenv.fmu packs itself)
ROOT_NAMES = {"__version__", "__file__"}

ENGINE = "pymunk"
ENGINE_LAYER = "physics"
# module -> why it imports pymunk outside physics/ (each entry is checked to be still needed)
ENGINE_OUTSIDE_PHYSICS: dict[str, str] = {}


@dataclass(frozen=True)
class Import:
    module: str       # the importing module, e.g. footenv.chain.fidelity
    line: int
    target: str       # the imported module (or package, for a name taken from it)
    names: tuple      # names taken by ``from target import ...``; () for ``import target``
    text: str         # the statement as written

    def __str__(self) -> str:
        return f"{self.module} (line {self.line}: {self.text})"


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _package_files() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


MODULES = _package_files()


def _resolve(module: str, path: Path, node: ast.ImportFrom) -> str:
    """The absolute module a ``from ... import`` names (relative levels resolved)."""
    if not node.level:
        return node.module
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    parts = package.split(".")
    base = ".".join(parts[:len(parts) - node.level + 1])
    return f"{base}.{node.module}" if node.module else base


def _imports(module: str, path: Path) -> list[Import]:
    out = []
    source = path.read_text(encoding="utf-8")
    for node in ast.walk(ast.parse(source)):
        text = " ".join(ast.get_source_segment(source, node).split()) if isinstance(
            node, (ast.Import, ast.ImportFrom)) else None
        if isinstance(node, ast.Import):
            out += [Import(module, node.lineno, a.name, (), text) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = _resolve(module, path, node)
            for a in node.names:
                sub = f"{base}.{a.name}"
                # ``from pkg import mod`` imports the module pkg.mod; ``from mod import name`` takes a name
                if sub in MODULES:
                    out.append(Import(module, node.lineno, sub, (), text))
                else:
                    out.append(Import(module, node.lineno, base, (a.name,), text))
    return out


IMPORTS = [imp for module, path in MODULES.items() for imp in _imports(module, path)]


def _layer(module: str) -> str:
    """footenv.chain.fidelity -> chain; footenv.cli -> cli; footenv -> __init__."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _internal(imp: Import) -> bool:
    return imp.target == "footenv" or imp.target.startswith("footenv.")


def _root_attributes(path: Path) -> set[str]:
    """Attributes read as ``footenv.X`` in a module that does ``import footenv``."""
    return {n.attr for n in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
            if isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name) and n.value.id == "footenv"}


def test_every_folder_has_a_rank():
    unknown = sorted({_layer(m) for m in MODULES} - set(RANK) - FACES)
    assert not unknown, (f"footenv/{unknown[0]} is not in RANK: give it its layer "
                         "(and a row in the table of footenv/__init__.py)")


def test_no_import_runs_up_a_layer_or_sideways():
    bad = []
    for imp in IMPORTS:
        source, target = _layer(imp.module), _layer(imp.target)
        if not _internal(imp) or source in FACES or target == source or imp.target == "footenv":
            continue
        if target in FACES or target not in RANK:
            continue        # the shims and the root: test_no_module_imports_the_public_face
        if RANK[target] >= RANK[source]:
            way = "sideways" if RANK[target] == RANK[source] else "up"
            bad.append(f"{imp} imports {imp.target}: {source} (rank {RANK[source]}) -> {target} "
                       f"(rank {RANK[target]}) runs {way}")
    assert not bad, "\n".join(bad)


def test_no_module_imports_the_public_face():
    # footenv.model, footenv.plots and the lazy names of footenv/__init__.py are for users;
    # inside the package every import names the module that defines the thing
    bad = []
    for imp in IMPORTS:
        if _layer(imp.module) in FACES or not _internal(imp):
            continue
        if imp.target in SHIMS or imp.target.startswith(tuple(s + "." for s in SHIMS)):
            bad.append(f"{imp} imports the shim {imp.target}: import the defining module instead")
        elif imp.target == "footenv":
            taken = set(imp.names) if imp.names else _root_attributes(MODULES[imp.module])
            public = sorted(taken - ROOT_NAMES)
            if public:
                bad.append(f"{imp} takes {', '.join(public)} from the package root: import the defining "
                           f"module instead (the root may give only {', '.join(sorted(ROOT_NAMES))})")
    assert not bad, "\n".join(bad)


def test_only_physics_imports_pymunk():
    importers = {imp.module: imp for imp in IMPORTS if imp.target.split(".")[0] == ENGINE}
    bad = [f"{imp} imports {imp.target} outside footenv/{ENGINE_LAYER}/"
           for module, imp in sorted(importers.items())
           if _layer(module) != ENGINE_LAYER and module not in ENGINE_OUTSIDE_PHYSICS]
    assert not bad, "\n".join(bad)
    stale = sorted(set(ENGINE_OUTSIDE_PHYSICS) - set(importers))
    assert not stale, f"{stale[0]} no longer imports {ENGINE}: remove it from ENGINE_OUTSIDE_PHYSICS"


def _folder_graph() -> dict[str, dict[str, Import]]:
    """folder -> {folder it imports: one import that does}, faces left out."""
    graph: dict[str, dict[str, Import]] = {}
    for imp in IMPORTS:
        source, target = _layer(imp.module), _layer(imp.target)
        if _internal(imp) and source != target and not {source, target} & FACES:
            graph.setdefault(source, {}).setdefault(target, imp)
    return graph


def _cycle(graph: dict[str, dict[str, Import]]) -> list[str] | None:
    state: dict[str, str] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(graph.get(node, {})):
            if state.get(nxt) == "open":
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = "done"
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def test_the_folders_import_each_other_without_a_circle():
    graph = _folder_graph()
    cycle = _cycle(graph)
    assert cycle is None, "a circle of imports among the folders: " + " -> ".join(cycle) + "\n" + "\n".join(
        f"  {a} -> {b}: {graph[a][b]}" for a, b in zip(cycle, cycle[1:]))


def test_the_cycle_finder_finds_a_circle():
    # the check above is only as good as its search: a planted circle is found
    imp = Import("footenv.x", 1, "footenv.y", (), "import")
    assert _cycle({"a": {"b": imp}, "b": {"c": imp}, "c": {"a": imp}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b": imp}, "b": {"c": imp}}) is None


def test_import_footenv_builds_neither_pymunk_nor_matplotlib():
    code = ("import json, sys; import footenv; "
            "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in ('pymunk', 'matplotlib'))))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=PACKAGE.parent)
    loaded = json.loads(run.stdout.strip().splitlines()[-1])
    assert not loaded, f"import footenv imported {', '.join(loaded)}"


@pytest.mark.parametrize("name", footenv.__all__)
def test_every_public_name_resolves(name):
    value = getattr(footenv, name)
    if name != "__version__":
        defining = footenv._PUBLIC[name]
        assert value is getattr(importlib.import_module(defining), name), \
            f"footenv.{name} is not {defining}.{name}"
