"""The footenv command line: a thin layer over the library.

Each sub-command lives with the code it runs and provides
``add_arguments(parser)`` and ``run(args) -> int``; this module only wires them
and turns every expected failure into one line (:func:`main`). Output files go
through :mod:`footenv.outputs` (checked before the run, written atomically).
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings

# name -> (module, help)
COMMANDS = {
    "replay": ("footenv.commands.replay", "replay one stance phase (the main job)"),
    "quasistatic": ("footenv.commands.quasistatic",
                    "quasi-static bench tests (§3.1-3.2): plate contact or the thesis' fixed point"),
    "fit": ("footenv.commands.fit", "fit joint stiffness factors to bench-test curves (Nelder-Mead)"),
    "ros": ("footenv.commands.ros", "roll-over shape radius against Young's modulus"),
    "fmu": ("footenv.commands.fmu", "build the FMI 2.0 co-simulation FMU (FootProsthesis.fmu)"),
    "bench": ("footenv.commands.bench", "benchmarks: wall times and accuracy of the defaults"),
    "beam": ("footenv.commands.beam", "cantilever validation against beam theory"),
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="footenv", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        importlib.import_module(module).add_arguments(p)
    return parser


def _expected_errors() -> tuple[type[BaseException], ...]:
    """Failures that are the input's or the environment's, not a bug: one line, exit 2."""
    from .model import SimulationDiverged
    from .protocols.quasistatic import QuasiStaticError
    from .statics import StaticSolverError
    return (ValueError, OSError, SimulationDiverged, QuasiStaticError, StaticSolverError)


def describe_error(exc: BaseException) -> str:
    """The one line shown for an expected failure."""
    from .model import SimulationDiverged
    if isinstance(exc, OSError) and exc.strerror:
        where = f": {exc.filename}" if exc.filename else ""
        return f"{exc.strerror}{where}"
    if isinstance(exc, SimulationDiverged):
        return f"the simulation diverged: {exc}"
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def main(argv=None) -> int:
    """Run one command. Expected failures (bad values, missing or unreadable files,
    a diverging simulation, solver failures) print ``footenv <cmd>: error: ...``
    and return 2; warnings print ``footenv <cmd>: warning: ...``; Ctrl-C returns
    130; anything else is a bug and keeps its traceback."""
    parser = build_parser()
    args = parser.parse_args(argv)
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
