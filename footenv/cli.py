"""The footenv command line: a thin layer over the library.

Each sub-command is a module of :mod:`footenv.commands` (:data:`COMMANDS`)
with ``add_arguments(parser)`` and ``run(args) -> int``; this module only wires
them, turns every expected failure into one line (:func:`main`) and derives the
README's synopsis from the parsers (:func:`synopsis`). Output files go through
:mod:`footenv.common.outputs` (checked before the run, written atomically).
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings

from . import __version__

# name -> (module, help)
COMMANDS = {
    "replay": ("footenv.commands.replay", "replay one stance phase (the main job)"),
    "quasistatic": ("footenv.commands.quasistatic",
                    "quasi-static bench tests (§3.1-3.2): plate contact or the thesis' fixed point"),
    "fit": ("footenv.commands.fit", "fit joint stiffness factors to bench-test curves (least squares)"),
    "ros": ("footenv.commands.ros", "roll-over shape radius against Young's modulus"),
    "design": ("footenv.commands.design", "list, validate and resegment foot designs (design JSON)"),
    "stance": ("footenv.commands.stance", "measured gait data (C3D, force-plate tables) to stance CSVs"),
    "fmu": ("footenv.commands.fmu", "build and time the FMI 2.0 / 3.0 co-simulation FMU (FootProsthesis.fmu)"),
    "bench": ("footenv.commands.bench", "benchmarks: wall times and accuracy of the fidelity presets"),
    "beam": ("footenv.commands.beam", "cantilever validation against beam theory"),
    "sweep": ("footenv.commands.sweep", "design studies: many cases on a process pool or Ray, resumable"),
}


class _Parser(argparse.ArgumentParser):
    """argparse's parser whose refusal is one line, ``footenv <cmd>: error: …`` (no usage block;
    ``--help`` shows the usage)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The ``footenv`` parser with every sub-command of :data:`COMMANDS`."""
    parser = _Parser(prog="footenv", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"footenv {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        importlib.import_module(module).add_arguments(p)
    return parser


def _expected_errors() -> tuple[type[BaseException], ...]:
    """Failures that are the input's or the environment's, not a bug: one line, exit 2."""
    from .physics.model import SimulationDiverged
    from .protocols.quasistatic import QuasiStaticError
    from .chain.statics import StaticSolverError
    return (ValueError, OSError, SimulationDiverged, QuasiStaticError, StaticSolverError)


def describe_error(exc: BaseException) -> str:
    """The one line shown for an expected failure."""
    from .physics.model import SimulationDiverged
    if isinstance(exc, OSError) and exc.strerror:
        where = f": {exc.filename}" if exc.filename else ""
        return f"{exc.strerror}{where}"
    if isinstance(exc, SimulationDiverged):
        return f"the simulation diverged: {exc}"
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def _option_usage(action: argparse.Action) -> str:
    flag = max(action.option_strings, key=len)
    if action.nargs == 0:
        return flag
    if action.choices:
        value = "|".join(str(c) for c in action.choices)
    else:
        value = action.metavar or action.dest.upper()
    return f"{flag} {value}..." if action.nargs in ("+", "*") else f"{flag} {value}"


def _usage_lines(parser: argparse.ArgumentParser, prefix: str) -> list[str]:
    """One synopsis line per leaf command: positionals, required options, [optional ones]."""
    words, lines = [prefix], []
    groups = {id(a): g for g in parser._mutually_exclusive_groups for a in g._group_actions}
    done = set()
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._VersionAction)) or action.help == argparse.SUPPRESS:
            continue
        if isinstance(action, argparse._SubParsersAction):
            for name, child in action.choices.items():
                lines += _usage_lines(child, f"{prefix} {name}")
            continue
        if not action.option_strings:
            words.append(action.metavar or action.dest.upper())
            continue
        group = groups.get(id(action))
        if group is not None:
            if id(group) in done:
                continue
            done.add(id(group))
            words.append("[" + " | ".join(_option_usage(a) for a in group._group_actions) + "]")
            continue
        usage = _option_usage(action)
        words.append(usage if action.required else f"[{usage}]")
    return lines or [" ".join(words)]


def synopsis() -> list[str]:
    """Usage line of every command as the README shows it (checked by the tests)."""
    lines = ["footenv --version"]
    for name in COMMANDS:
        lines += _usage_lines(_subparser(name), f"footenv {name}")
    return lines


def _subparser(name: str) -> argparse.ArgumentParser:
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices[name]


def main(argv=None) -> int:
    """Run the command line on ``argv`` (default ``sys.argv[1:]``); returns the exit status.

    Expected failures (bad values, missing or unreadable files, a diverging
    simulation, solver failures) print ``footenv <cmd>: error: ...`` and return 2;
    warnings print ``footenv <cmd>: warning: ...``; Ctrl-C returns 130; anything
    else is a bug and keeps its traceback."""
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:                    # named by the command they were given to
        (_subparser(args.command) if args.command else parser).error(
            f"unrecognized arguments: {' '.join(extra)}")
    if not args.command:
        parser.print_help()
        return 2
    prog = f"footenv {args.command}"
    module = importlib.import_module(COMMANDS[args.command][0])
    expected = _expected_errors()

    def show_warning(message, category, filename, lineno, file=None, line=None):
        print(f"{prog}: warning: {message}", file=sys.stderr)

    try:
        with warnings.catch_warnings():
            warnings.showwarning = show_warning
            return int(module.run(args) or 0)
    except KeyboardInterrupt:
        print(f"\n{prog}: interrupted (files written before stay as they were)", file=sys.stderr)
        return 130
    except expected as exc:
        print(f"{prog}: error: {describe_error(exc)}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
