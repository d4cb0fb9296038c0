"""``footenv ros``: roll-over shape radius against Young's modulus."""

from __future__ import annotations

from ..protocols.replay import MODES, ros_vs_modulus
from ..protocols.stance_task import DEFAULT_BODY_WEIGHT_N
from ..common.outputs import FIGURE_SUFFIXES, Outputs
from ._options import add_progress, add_shared, gpa_to_pa, show_progress


def add_arguments(p) -> None:
    add_shared(p, "young_modulus_gpa", nargs="+", default=[55.0, 65.0, 75.0],
               help="Young's moduli [GPa] (default 55 65 75)")
    p.add_argument("--mode", choices=MODES, default="contact", help="replay mode (default contact)")
    add_shared(p, "data")
    add_shared(p, "design")
    add_shared(p, "fidelity")
    add_shared(p, "lamina_contact")
    add_shared(p, "body_weight", default=None,
               help=f"body weight [N] (default: the stance file's own, else {DEFAULT_BODY_WEIGHT_N:.1f})")
    add_shared(p, "json")
    add_shared(p, "plot", help="write the ROS points and fitted circles (.png, .pdf or .svg)")
    add_progress(p)


def run(args) -> int:
    out = Outputs({"--json": (args.json, None), "--plot": (args.plot, FIGURE_SUFFIXES)},
                  inputs={"--data": args.data, "--design": args.design})
    points = ros_vs_modulus(gpa_to_pa("--young-modulus-gpa", args.young_modulus_gpa), args.mode,
                            args.data, design=args.design, fidelity=args.fidelity,
                            body_weight_N=args.body_weight,
                            lamina_contact=args.lamina_contact,
                            progress=show_progress(args))
    out.write_json("--json", {"mode": args.mode, "fidelity": args.fidelity, "results": [p.to_dict() for p in points]})
    if "--plot" in out:
        from ..analysis.plots import plot_ros
        from ..stance.stances import load_stance
        with out.target("--plot") as tmp:
            plot_ros(points, tmp, args.mode, synthetic=load_stance(args.data).synthetic,
                     design=args.design, fidelity=args.fidelity)
    print(f"roll-over shape ({args.mode} replay)")
    print(f"{'E [GPa]':>8}  {'radius [cm]':>11}  {'rms residual [mm]':>17}  {'arc [mm]':>8}  window [s]")
    for p in points:
        w = p.window
        print(f"{p.young_modulus_Pa / 1e9:>8.1f}  {p.radius_m * 100:>11.1f}  {p.rms_residual_m * 1e3:>17.2f}  "
              f"{p.arc_length_m * 1e3:>8.0f}  {w['start_time_s']:.2f}-{w['end_time_s']:.2f} ({w['points']} points)")
    return 0
