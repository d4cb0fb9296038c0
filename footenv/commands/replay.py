"""``footenv replay``: one stance phase of stance data, in contact or prescribed-GRF mode."""

from __future__ import annotations

from pathlib import Path

from ..protocols.replay import MODES, replay
from ..protocols.stance_task import DEFAULT_BODY_WEIGHT_N
from ..common.outputs import FIGURE_SUFFIXES, Outputs
from ._options import (add_progress, add_shared, design_input, foot_configuration, gpa_to_pa, quiet, show_progress,
                       stance_input)


def add_arguments(p) -> None:
    p.add_argument("--mode", choices=MODES, default="contact",
                   help="contact (default: load on the pylon, GRF from contact) or prescribed-grf "
                        "(the thesis' method: GRF applied to the sole segments)")
    add_shared(p, "data", action="append", metavar="CSV|DIR",
               help="stance file, or a folder of them; give it several times to replay several stances "
                    "(default: the embedded SYNTHETIC reference)")
    add_shared(p, "design")
    add_shared(p, "fidelity")
    add_shared(p, "lamina_contact")
    add_shared(p, "configuration")
    add_shared(p, "sole_layer")
    add_shared(p, "young_modulus_gpa")
    add_shared(p, "damping")
    add_shared(p, "hysteresis")
    p.add_argument("--structural-damping", type=float, default=0.0, metavar="ZETA",
                   help="laminate damping ratio at the foot's first mode, as stiffness-proportional "
                        "joint damping (e.g. 0.02; default 0)")
    add_shared(p, "body_weight", default=None,
               help=f"body weight [N] (default: the stance file's own, else {DEFAULT_BODY_WEIGHT_N:.1f})")
    p.add_argument("--no-ap", action="store_true", help="apply the vertical load only")
    add_shared(p, "json")
    add_shared(p, "plot")
    p.add_argument("--gif", metavar="GIF", help="write an animation of the foot rolling over")
    p.add_argument("--mot", metavar="GRF.mot",
                   help="write the simulated GRF and COP in OpenSim's _grf.mot layout, with an ExternalLoads "
                        ".xml of the same name beside it (footenv's ground frame: x forward, y up)")
    p.add_argument("--mot-body", default="calcn_r", metavar="BODY",
                   help="the OpenSim body the ExternalLoads file applies the force to (default calcn_r)")
    add_progress(p)


def run(args) -> int:
    from ..stance.stances import stance_files
    files = stance_files(args.data) if args.data else [None]
    given = [] if not args.data else [args.data] if isinstance(args.data, (str, Path)) else list(args.data)
    if len(files) > 1 or len(given) > 1 or any(Path(p).is_dir() for p in given):
        return _run_many(args, files)     # a folder or several --data: one line per stance and a summary
    args.data = files[0]
    out = Outputs({"--json": (args.json, None), "--plot": (args.plot, FIGURE_SUFFIXES),
                   "--gif": (args.gif, (".gif",)), "--mot": (args.mot, (".mot", ".sto")),
                   "--mot .xml": (None if args.mot is None else str(Path(args.mot).with_suffix(".xml")), (".xml",))},
                  inputs={"--data": stance_input(args.data), "--design": design_input(args.design)},
                  quiet=quiet(args))   # before the run
    if args.mot is not None:
        from ..stance.opensim import check_body_name
        check_body_name(args.mot_body)
    e = gpa_to_pa("--young-modulus-gpa", args.young_modulus_gpa)
    result = replay(args.mode, args.data, design=args.design, fidelity=args.fidelity, young_modulus_Pa=e,
                    lamina_contact=args.lamina_contact, structural_damping_ratio=args.structural_damping,
                    **foot_configuration(args),
                    damping_Nms_per_rad=args.damping, body_weight_N=args.body_weight,
                    include_ap=not args.no_ap, record_poses=bool(args.gif),
                    progress=show_progress(args))
    data = result.to_dict()
    data.pop("poses_m", None)
    out.write_json("--json", data)
    if "--plot" in out:
        from ..analysis.plots import plot_replay
        with out.target("--plot") as tmp:
            plot_replay(result, tmp)
    if "--mot" in out:
        _write_mot(result, out, args.mot_body)
    if "--gif" in out:
        from ..analysis.plots import animate_replay
        with out.target("--gif") as tmp:
            animate_replay(result, tmp)
    m = result.metrics
    synthetic = "SYNTHETIC reference data" if result.synthetic_data else f"data: {result.data_source}"
    print(f"stance replay ({result.mode}), {result.design}, fidelity {result.fidelity}, "
          f"E = {result.young_modulus_Pa / 1e9:g} GPa, "
          f"b = {result.damping_Nms_per_rad:g} N·m·s/rad, {_lamina_contact_text(args, m)}, {synthetic}")
    print(f"  configuration {result.configuration}: hysteresis {result.hysteresis:g}, sole layer "
          f"{'none' if result.sole_layer is None else result.sole_layer['name']}")
    if result.sole_layer is not None:
        layer = result.sole_layer
        what = ("heel and toe capsules on mounts, springs of" if layer.get("kind") == "mounts" else "")
        print(f"  sole layer {layer['name']}: {what + ' ' if what else ''}{layer['thickness_m'] * 1e3:g} mm, "
              f"E = {layer['modulus_Pa'] / 1e6:g} MPa, loss factor {layer['loss_factor']:g} at "
              f"{layer['loss_frequency_Hz']:g} Hz{' (no thickness added)' if what else ''}")
        heel, toe = layer.get("shell_heel_damping_Ns_per_m"), layer.get("shell_toe_damping_Ns_per_m")
        if heel or toe:
            ends = [f"{c:g} N·s/m to the {end}" for c, end in ((heel, "heel"), (toe, "toe")) if c]
            print(f"  foot shell: dashpots of {' and '.join(ends)} from the ankle "
                  f"({layer['shell_anchor_fraction'] * 100:g} % of the sole in from each end), "
                  f"{layer.get('shell_mass_kg', 0.0) * 1e3:g} g of shell on each one's lamina end")
    print(f"  body weight {result.body_weight_N:.1f} N ({result.body_weight_source})")
    print(f"  simulated {result.time_s[-1]:.3f} s of stance in {result.wall_time_s:.2f} s wall "
          f"(physics step {result.physics_step_s:.3g} s)")
    if "grf_vertical_mean_ratio" in m:
        print(f"  vertical GRF / applied load: mean ratio {m['grf_vertical_mean_ratio']:.4f} "
              f"({m['grf_vertical_mean_ratio_with_weight']:.4f} counting the foot's {m['foot_weight_N']:.1f} N weight), "
              f"RMS difference {m['grf_vertical_rms_error_N']:.1f} N ({m['grf_vertical_rms_error_percent_bw']:.2f} % BW)")
    if "grf_highpass_rms_percent_bw" in m:
        print(f"  vertical GRF above 30 Hz (loaded stance): RMS {m['grf_highpass_rms_percent_bw']:.3f} % BW, "
              f"peak {m['grf_highpass_peak_percent_bw']:.3f} % BW")
    if "cop_rmse_percent_foot" in m:
        print(f"  COP RMSE against the reference: {m['cop_rmse_percent_foot']:.2f} % of foot length")
    if result.ros:
        ros, w = result.ros, result.ros["window"]
        print(f"  roll-over shape radius {ros['radius_m'] * 100:.1f} cm, centre "
              f"({ros['center_m'][0] * 1e3:.1f}, {ros['center_m'][1] * 1e3:.1f}) mm, arc "
              f"{ros['arc_length_m'] * 1e3:.0f} mm, RMS residual {ros['rms_residual_m'] * 1e3:.2f} mm; "
              f"window {w['start_time_s']:.2f}-{w['end_time_s']:.2f} s ({w['points']} points)")
    print(f"  rocker effect shown: {m['rocker_effect']['shown']}")
    if result.hysteresis > 0.0:
        en = result.energy
        print(f"  joints' energy return {100 * en['energy_return']:.1f} % (hysteresis {result.hysteresis:g}: "
              f"stored {en['stored_J']:.3f} J, friction {en['friction_loss_J']:.3f} J, "
              f"dampers {en['damping_loss_J']:.4f} J)")
    return 0


def _lamina_contact_text(args, metrics: dict) -> str:
    """'lamina contact off' or 'lamina contact on (touching in N % of steps)': the setting the
    replay ran with, --lamina-contact or the design's own."""
    on = args.lamina_contact
    if on is None:
        from ..design.designs import load_design
        on = load_design(args.design).lamina_contact
    if not on:
        return "lamina contact off"
    fraction = metrics.get("lamina_contact_fraction")
    return "lamina contact on" + ("" if fraction is None else f" (touching in {100 * fraction:.0f} % of steps)")


def _run_many(args, files) -> int:
    """Several stances: one replay each, one line per stance, a summary; --json holds them all."""
    import math
    import statistics
    if args.plot or args.gif:
        raise ValueError("--plot and --gif draw one stance; give one --data file, or drop them")
    out = Outputs({"--json": (args.json, None)}, inputs={"--design": design_input(args.design),
                                                          **{f"--data file {i + 1}": f for i, f in enumerate(files)}},
                  quiet=quiet(args))
    e = gpa_to_pa("--young-modulus-gpa", args.young_modulus_gpa)
    rows, results = [], []
    print(f"replaying {len(files)} stance{'s' if len(files) != 1 else ''} ({args.mode}, {args.design}, fidelity {args.fidelity}, "
          f"{_lamina_contact_text(args, {})})")
    for path in files:
        result = replay(args.mode, path, design=args.design, fidelity=args.fidelity, young_modulus_Pa=e,
                        lamina_contact=args.lamina_contact, structural_damping_ratio=args.structural_damping,
                        **foot_configuration(args),
                        damping_Nms_per_rad=args.damping, body_weight_N=args.body_weight,
                        include_ap=not args.no_ap, progress=show_progress(args))
        data = result.to_dict()
        data.pop("poses_m", None)
        data["file"] = str(path)
        results.append(data)
        m, ros = result.metrics, result.ros or {}
        row = dict(file=str(path), duration_s=result.time_s[-1], body_weight_N=result.body_weight_N,
                   peak_grf_vertical_bw=max(result.grf_vertical_N) / result.body_weight_N,
                   grf_highpass_rms_percent_bw=m.get("grf_highpass_rms_percent_bw", math.nan),
                   ros_radius_m=ros.get("radius_m", math.nan), wall_time_s=result.wall_time_s)
        rows.append(row)
        print(f"  {path}: {row['duration_s']:.3f} s, BW {row['body_weight_N']:.1f} N "
              f"({result.body_weight_source}), peak vGRF {row['peak_grf_vertical_bw']:.3f} BW, "
              f"GRF above 30 Hz {row['grf_highpass_rms_percent_bw']:.3f} % BW RMS, "
              f"roll-over radius {row['ros_radius_m'] * 100:.1f} cm, {row['wall_time_s']:.2f} s wall")

    def spread(key):
        values = [r[key] for r in rows if math.isfinite(r[key])]
        return (statistics.median(values), min(values), max(values)) if values else (math.nan,) * 3
    summary = {key: dict(zip(("median", "min", "max"), spread(key)))
               for key in ("duration_s", "peak_grf_vertical_bw", "grf_highpass_rms_percent_bw", "ros_radius_m",
                           "wall_time_s")}
    hp, radius = summary["grf_highpass_rms_percent_bw"], summary["ros_radius_m"]
    print(f"summary of {len(rows)} stance{'s' if len(rows) != 1 else ''}: GRF above 30 Hz median {hp['median']:.3f} % BW RMS "
          f"({hp['min']:.3f}..{hp['max']:.3f}); roll-over radius median {radius['median'] * 100:.1f} cm "
          f"({radius['min'] * 100:.1f}..{radius['max'] * 100:.1f})")
    out.write_json("--json", {"stances": results, "summary": summary, "files": [str(f) for f in files]})
    return 0


def _write_mot(result, out, body: str) -> None:
    """The replay's GRF and COP as an OpenSim force set (zero force and point off the ground)."""
    import numpy as np
    from ..stance.opensim import write_external_loads, write_grf_mot
    n = len(result.time_s)
    on = np.array([c is not None for c in result.cop_m])
    force = np.zeros((n, 3))
    force[:, 0], force[:, 1] = result.grf_horizontal_N, result.grf_vertical_N
    force[~on] = 0.0
    point = np.zeros((n, 3))
    point[on, 0] = [c for c in result.cop_m if c is not None]
    mot = out.path("--mot")
    with out.target("--mot", note=f"OpenSim force set on {body}") as tmp:
        write_grf_mot(tmp, result.time_s, force, point, title=mot.name)
    with out.target("--mot .xml", note=f"its ExternalLoads, applied to {body}") as tmp:
        write_external_loads(tmp, mot.name, body=body)
