"""``footenv ros``: roll-over shape radius against Young's modulus.

The runs are compared on one shared window, the intersection of their own windows
(:func:`footenv.analysis.rollover.shared_window`): the JSON's ``shared_window`` and each
result's ``shared_window_fit``, beside each run's own ``window`` and ``radius_m``, its
``window_sensitivity`` (the radius with the shared window's end samples moved by one)
and the ``trend`` from the first modulus to the last on both."""

from __future__ import annotations

from ..protocols.replay import MODES, radius_trend, ros_vs_modulus
from ..protocols.stance_task import DEFAULT_BODY_WEIGHT_N
from ..common.outputs import FIGURE_SUFFIXES, Outputs
from ._options import add_progress, add_shared, design_input, gpa_to_pa, quiet, show_progress, stance_input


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
                  inputs={"--data": stance_input(args.data), "--design": design_input(args.design)},
                  quiet=quiet(args))
    points = ros_vs_modulus(gpa_to_pa("--young-modulus-gpa", args.young_modulus_gpa), args.mode,
                            args.data, design=args.design, fidelity=args.fidelity,
                            body_weight_N=args.body_weight,
                            lamina_contact=args.lamina_contact,
                            progress=show_progress(args))
    trend = radius_trend(points)
    out.write_json("--json", {"mode": args.mode, "fidelity": args.fidelity, "compared_on": "shared_window",
                              "shared_window": points[0].shared_window, "trend": trend,
                              "results": [p.to_dict() for p in points]})
    if "--plot" in out:
        from ..analysis.plots import plot_ros
        from ..stance.stances import load_stance
        with out.target("--plot") as tmp:
            plot_ros(points, tmp, args.mode, synthetic=load_stance(args.data).synthetic,
                     design=args.design, fidelity=args.fidelity)
    common = points[0].shared_window
    print(f"roll-over shape ({args.mode} replay), compared on the shared window "
          f"{common['start_time_s']:.3f}-{common['end_time_s']:.3f} s ({common['points']} points: the "
          "intersection of the runs' own windows)")
    print(f"{'E [GPa]':>8}  {'R shared [cm]':>13}  {'rms [mm]':>8}  {'R own [cm]':>10}  {'own window [s]':>22}  "
          f"{'R vs window ends':>16}")
    for p in points:
        w, s = p.window, p.shared_window_fit
        print(f"{p.young_modulus_Pa / 1e9:>8.1f}  {s['radius_m'] * 100:>13.1f}  {s['rms_residual_m'] * 1e3:>8.2f}  "
              f"{p.radius_m * 100:>10.1f}  {w['start_time_s']:.3f}-{w['end_time_s']:.3f} ({w['points']:>3} pts)  "
              f"{p.window_sensitivity['largest_change_percent']:>14.1f} %")
    if len(points) > 1:
        print(f"trend {points[0].young_modulus_Pa / 1e9:g} -> {points[-1].young_modulus_Pa / 1e9:g} GPa: "
              f"{trend['shared_window_percent']:+.1f} % on the shared window, "
              f"{trend['own_windows_percent']:+.1f} % on the runs' own windows")
    return 0
