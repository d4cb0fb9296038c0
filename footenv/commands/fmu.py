"""``footenv fmu``: the FMI 2.0 co-simulation unit (``footenv fmu build --out PATH``)."""

from __future__ import annotations


def add_arguments(p) -> None:
    sub = p.add_subparsers(dest="fmu_command", metavar="ACTION", required=True)
    build = sub.add_parser("build", help="write FootProsthesis.fmu (needs pythonfmu)",
                           description="Write FootProsthesis.fmu, an FMI 2.0 co-simulation FMU of the "
                                       "foot. It runs in the Python of the program that loads it, "
                                       "which needs footenv installed.")
    build.add_argument("--out", metavar="PATH", default="FootProsthesis.fmu",
                       help="FMU file (.fmu) or existing folder (default: ./FootProsthesis.fmu)")


def run(args) -> int:
    from fmu.build import build_fmu   # needs pythonfmu only when building

    try:
        path = build_fmu(args.out)
    except ImportError as exc:
        raise ValueError(str(exc)) from None
    print(f"wrote {path}")
    print("the FMU needs a Python interpreter with footenv installed on the host that loads it")
    return 0
