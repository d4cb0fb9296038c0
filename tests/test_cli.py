"""The command line: one spelling per shared option, hidden aliases, progress switches,
--version, python -m footenv, and the README synopsis generated from argparse."""

from __future__ import annotations

import argparse
import io
import re
import subprocess
import sys
from pathlib import Path

import pytest

import footenv
from footenv.cli import COMMANDS, _subparser, build_parser, synopsis
from footenv.commands._options import SHARED, show_progress

ROOT = Path(__file__).resolve().parent.parent
TAKES_YOUNG_MODULUS = {"replay", "quasistatic", "fit", "ros"}


def _visible_flags(parser: argparse.ArgumentParser) -> dict[str, argparse.Action]:
    return {flag: a for a in parser._actions if a.help != argparse.SUPPRESS for flag in a.option_strings}


def test_readme_synopsis_is_the_one_argparse_generates():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    block = re.search(r"<!-- synopsis.*?-->\n```text\n(.*?)```\n<!-- end synopsis -->", text, re.DOTALL)
    assert block, "README.md has no synopsis block"
    assert block.group(1).splitlines() == synopsis()


def test_synopsis_marks_required_options_outside_brackets():
    line = next(s for s in synopsis() if s.startswith("footenv fit "))
    assert line.startswith("footenv fit --curves FILE.csv [")        # --curves is required
    assert "[--json FILE]" in line


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_shared_options_have_one_spelling(name):
    flags = _visible_flags(_subparser(name))
    for key, option in SHARED.items():
        dests = {a.dest for f, a in flags.items() if a.dest == key}
        if dests:
            assert option.flag in flags, f"{name}: shared option {key} not spelled {option.flag}"
    assert all(f == f.lower() for f in flags), f"{name}: visible flags must be lower case: {sorted(flags)}"
    takes_e = any(a.dest == "young_modulus_gpa" for a in _subparser(name)._actions)
    assert takes_e == (name in TAKES_YOUNG_MODULUS)
    if takes_e:
        assert "--young-modulus-gpa" in flags


@pytest.mark.parametrize("name", sorted(TAKES_YOUNG_MODULUS))
def test_old_modulus_spelling_is_a_hidden_alias(name):
    parser = build_parser()
    extra = ["--curves", "c.csv"] if name == "fit" else []
    new = parser.parse_args([name, *extra, "--young-modulus-gpa", "61"])
    old = parser.parse_args([name, *extra, "--young-modulus-GPa", "61"])
    value = [61.0] if name == "ros" else 61.0
    assert new.young_modulus_gpa == old.young_modulus_gpa == value
    assert "--young-modulus-GPa" not in _subparser(name).format_help()
    default = parser.parse_args([name, *extra]).young_modulus_gpa
    assert default == ([55.0, 65.0, 75.0] if name == "ros" else None)


class _Stream(io.StringIO):
    def __init__(self, tty: bool):
        super().__init__()
        self._tty = tty

    def isatty(self) -> bool:
        return self._tty


@pytest.mark.parametrize("name", ["replay", "quasistatic", "fit", "ros", "bench", "beam"])
def test_progress_bars_follow_the_terminal_unless_told(name):
    parser = build_parser()
    extra = ["--curves", "c.csv"] if name == "fit" else []
    plain = parser.parse_args([name, *extra])
    assert show_progress(plain, _Stream(tty=True)) is True
    assert show_progress(plain, _Stream(tty=False)) is False          # piped: off
    assert show_progress(parser.parse_args([name, *extra, "--progress"]), _Stream(False)) is True
    assert show_progress(parser.parse_args([name, *extra, "--quiet"]), _Stream(True)) is False
    with pytest.raises(SystemExit):
        parser.parse_args([name, *extra, "--quiet", "--progress"])


def test_version_and_python_dash_m():
    out = subprocess.run([sys.executable, "-m", "footenv", "--version"], capture_output=True,
                         text=True, check=True, cwd=ROOT)
    assert out.stdout.strip() == f"footenv {footenv.__version__}"
    out = subprocess.run([sys.executable, "-m", "footenv", "beam", "--segments", "1", "--quiet"],
                         capture_output=True, text=True, check=True, cwd=ROOT)
    assert "theory tip deflection" in out.stdout
    assert "it/s" not in out.stderr and "case/s" not in out.stderr     # --quiet: no bar


WROTE_RUNS = {
    "beam": (["beam", "--segments", "1", "--json", "{d}/beam.json"], ["beam.json"]),
    "quasistatic": (["quasistatic", "--test", "heel20", "--method", "fixed-point", "--points", "2",
                     "--fidelity", "fast", "--json", "{d}/q.json", "--plot", "{d}/q.png", "--csv", "{d}/q.csv"],
                    ["q.json", "q.png", "q.csv"]),
    "replay": (["replay", "--fidelity", "fast", "--json", "{d}/r.json", "--plot", "{d}/r.png"],
               ["r.json", "r.png"]),
}


@pytest.mark.parametrize("name", sorted(WROTE_RUNS))
def test_every_file_written_is_named_in_one_wrote_line(name, tmp_path, capsys):
    """A command that writes files says so on stdout, one ``wrote FILE`` line per file, and
    the file is there; ``--quiet`` drops the lines (and writes the files all the same)."""
    from footenv.cli import main
    argv, files = WROTE_RUNS[name]
    assert main([a.format(d=tmp_path) for a in argv]) == 0
    lines = capsys.readouterr().out.splitlines()
    for f in files:
        path = tmp_path / f
        said = [line for line in lines if line.split(" (")[0] == f"wrote {path}"]
        assert len(said) == 1, f"{name}: no single 'wrote {path}' line in:\n" + "\n".join(lines)
        assert path.is_file() and path.stat().st_size > 0
    if name == "replay":       # the header says how the laminas meet: off for the shipped foot
        assert "lamina contact off" in lines[len(files)]
    if name == "beam":
        (tmp_path / files[0]).unlink()
        assert main([a.format(d=tmp_path) for a in argv] + ["--quiet"]) == 0
        assert not any(line.startswith("wrote ") for line in capsys.readouterr().out.splitlines())
        assert (tmp_path / files[0]).is_file()



def test_design_list_wraps_at_words_and_validate_names_the_preset(capsys):
    """Descriptions are shown whole, broken between words; the physics step is the preset's."""
    from footenv.cli import main
    from footenv.chain.fidelity import DEFAULT_FIDELITY
    from footenv.commands.design import LIST_WIDTH
    from footenv.design.designs import available_designs, load_design
    assert main(["design", "list"]) == 0
    listed = capsys.readouterr().out
    assert all(len(line) <= LIST_WIDTH for line in listed.splitlines())
    words = " ".join(line[14:] for line in listed.splitlines()).split()
    for name in available_designs():
        assert " ".join(load_design(name).description.split()) in " ".join(words)
    assert main(["design", "validate", "variflex"]) == 0
    step_line = next(line for line in capsys.readouterr().out.splitlines() if "physics step" in line)
    assert f"fidelity preset {DEFAULT_FIDELITY}" in step_line
