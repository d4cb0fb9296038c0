"""``footenv fmu``: the FMI 2.0 co-simulation unit (``footenv fmu build --out PATH``)."""

from __future__ import annotations


def add_arguments(p) -> None:
    sub = p.add_subparsers(dest="fmu_command", metavar="ACTION", required=True)
    build = sub.add_parser("build", help="write FootProsthesis.fmu (needs a C compiler)",
                           description="Write FootProsthesis.fmu, an FMI 2.0 co-simulation FMU of the "
                                       "foot: a native library, compiled here with the system C "
                                       "compiler, that runs the footenv model packed in the FMU in a "
                                       "Python worker process (this Python, or $FOOTENV_FMU_PYTHON; it "
                                       "needs numpy, scipy and pymunk).")
    build.add_argument("--out", metavar="PATH", default="FootProsthesis.fmu",
                       help="FMU file (.fmu) or existing folder (default: ./FootProsthesis.fmu)")


def run(args) -> int:
    import sys

    from footenv.fmu.build import PYTHON_ENV, build_fmu

    try:
        path = build_fmu(args.out)
    except RuntimeError as exc:
        raise ValueError(str(exc)) from None
    print(f"wrote {path}")
    print(f"its worker runs with {sys.executable} (or ${PYTHON_ENV}), which needs numpy, scipy and pymunk")
    return 0
