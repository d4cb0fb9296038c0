"""``footenv beam``: the cantilever validation."""

from __future__ import annotations

from ..protocols.beam import run_beam
from ..design.stiffness import LAWS
from ..common.outputs import Outputs
from ._options import add_progress, add_shared, quiet, show_progress


def add_arguments(p) -> None:
    p.add_argument("--segments", type=int, nargs="+", default=[1, 2, 5, 10, 20], metavar="N",
                   help="segment counts to simulate (default: 1 2 5 10 20)")
    p.add_argument("--law", choices=LAWS, default="analytic",
                   help="joint stiffness law (default: analytic, the thesis law)")
    p.add_argument("--load", type=float, default=1000.0, metavar="N", help="tip load [N] (default 1000)")
    add_shared(p, "fidelity")
    add_shared(p, "json")
    add_progress(p)


def run(args) -> int:
    out = Outputs({"--json": (args.json, None)}, quiet=quiet(args))
    result = run_beam(args.segments, args.law, args.load, fidelity=args.fidelity, progress=show_progress(args))
    out.write_json("--json", result.to_dict())
    print(f"cantilever L = {result.length_m} m, E = {result.young_modulus_Pa / 1e9:g} GPa, "
          f"P = {result.load_N:g} N, law = {result.law}")
    print(f"theory tip deflection P·L³/(3·E·J) = {result.theory_tip_deflection_m * 1e3:.5f} mm")
    print(f"{'segments':>8}  {'tip [mm]':>10}  {'error [%]':>10}  {'step [s]':>10}")
    for c in result.results:
        print(f"{c.segments:>8}  {c.tip_deflection_m * 1e3:>10.5f}  {c.error_percent:>10.3f}  "
              f"{c.physics_step_s:>10.3g}")
    return 0
