"""The footenv command line: a thin layer over the library.

Each sub-command lives with the code it runs and provides
``add_arguments(parser)`` and ``run(args) -> int``; this module only wires them.
"""

from __future__ import annotations

import argparse
import importlib
import sys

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
    "sweep": ("footenv.commands.sweep", "design studies: many cases on a process pool or Ray, resumable"),
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="footenv", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        importlib.import_module(module).add_arguments(p)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not args.command:
        parser.print_help()
        return 2
    module = importlib.import_module(COMMANDS[args.command][0])
    try:
        return int(module.run(args) or 0)
    except ValueError as exc:
        print(f"footenv {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
