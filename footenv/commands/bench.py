"""``footenv bench``: wall times and accuracy of the defaults (see BENCHMARKS.md)."""

from __future__ import annotations

from ..outputs import FIGURE_SUFFIXES, Outputs
from ._options import add_progress, add_shared, show_progress


def add_arguments(p) -> None:
    p.add_argument("--quick", action="store_true",
                   help="one repeat each and fewer environment and FMU steps (about a minute)")
    p.add_argument("--scaling", action="store_true",
                   help="also the study against the number of segments (several minutes)")
    p.add_argument("--baseline", action="store_true",
                   help="also run every row with the solver settings before the performance work")
    add_shared(p, "json")
    add_shared(p, "plot", help="with --scaling: plot cost and accuracy against N (.png, .pdf or .svg)")
    add_progress(p)


def run(args) -> int:
    from ..bench import run_bench, scaling_study
    out_files = Outputs({"--json": (args.json, None), "--plot": (args.plot, FIGURE_SUFFIXES)})
    if args.plot:
        if not args.scaling:
            raise ValueError("--plot: needs --scaling (the plot is of the scaling study)")
    out = run_bench(quick=args.quick, baseline=args.baseline, progress=show_progress(args))
    out_files.write_json("--json", out)          # the main table is kept even if the study fails
    if args.scaling:
        out["scaling"] = scaling_study(progress=show_progress(args))
        if args.plot:
            from ..plots import plot_scaling
            with out_files.target("--plot") as tmp:
                plot_scaling(out["scaling"], tmp)
    out_files.write_json("--json", out)
    m, r = out["machine"], out["results"]
    print(f"machine: {m['cpu']}, {m['cores']} cores, Python {m['python']}, pymunk {m['pymunk']}")
    rows = [("stance replay, contact [s]", r["replay_contact_s"], "<= 1.0"),
            ("stance replay, prescribed-grf [s]", r["replay_prescribed_grf_s"], "<= 1.0"),
            ("quasi-static test, slowest [s]", r["quasistatic_max_s"], "<= 0.5"),
            ("environment [steps/s]", r["env_steps_per_s"], ">= 1000"),
            ("FMU doStep / direct step", r["fmu_overhead_ratio"], "<= 1.2"),
            ("marker deflection error [%]", r["deflection_error_percent"], "<= 2"),
            ("GRF error [%]", r["grf_error_percent"], "<= 1")]
    base = out.get("baseline", {}).get("results")
    print(f"  {'':<36} {'now':>10} {'baseline' if base else '':>10}   target")
    keys = ["replay_contact_s", "replay_prescribed_grf_s", "quasistatic_max_s", "env_steps_per_s",
            "fmu_overhead_ratio", "deflection_error_percent", "grf_error_percent"]
    for (label, value, target), key in zip(rows, keys):
        before = f"{base[key]:>10.3f}" if base else f"{'':>10}"
        print(f"  {label:<36} {value:>10.3f} {before}   {target}")
    if args.scaling:
        print(f"  {'N':>4} {'step [s]':>10} {'replay/sim s':>12} {'toe20 [s]':>9} "
              f"{'toe 300N [mm]':>13} {'beam analytic %':>15} {'beam Fey %':>10}")
        for row in out["scaling"]:
            print(f"  {row['segments']:>4} {row['physics_step_s']:>10.2e} {row['replay_wall_per_simulated_s']:>12.1f} "
                  f"{row['quasistatic_toe20_s']:>9.2f} {row['toe_300N_deflection_m'] * 1e3:>13.2f} "
                  f"{row['beam_error_percent_analytic']:>15.4f} {row['beam_error_percent_fey_miller']:>10.2f}")
    return 0
