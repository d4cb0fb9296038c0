"""``footenv stance``: measured gait data (C3D, OpenSim .trc/.mot or a gait table) to footenv stance CSVs."""

from __future__ import annotations

from ..stance.gait import FORCE_CUTOFF_HZ, LOAD_THRESHOLD_N, MARKER_CUTOFF_HZ, MAX_GAP_FRAMES, ROLES

FILE_HELP = "recording: .c3d, an OpenSim .trc (with --grf), or a gait table (CSV)"


def _add_source(p) -> None:
    p.add_argument("file", metavar="FILE", help=FILE_HELP)
    p.add_argument("--grf", metavar="FORCES_grf.mot",
                   help="with a .trc: OpenSim's ground-reaction file (force, point, torque per foot)")
    p.add_argument("--external-loads", metavar="LOADS.xml",
                   help="with a .trc: OpenSim's ExternalLoads file, which says which force set is which foot")
    p.add_argument("--side", choices=("r", "l"),
                   help="the foot, where the recording says which force set is which (OpenSim: default r)")
    p.add_argument("--plate", type=int, metavar="N", help="force plate number, 1-based (default: all plates)")
    p.add_argument("--threshold", type=float, default=LOAD_THRESHOLD_N, metavar="N",
                   help=f"load threshold of a stance [N] (default {LOAD_THRESHOLD_N:g})")
    p.add_argument("--force-cutoff", type=float, default=FORCE_CUTOFF_HZ, metavar="HZ",
                   help=f"force and moment low-pass cut-off [Hz] (default {FORCE_CUTOFF_HZ:g})")


def add_arguments(p) -> None:
    sub = p.add_subparsers(dest="stance_command", metavar="ACTION", required=True)
    imp = sub.add_parser("import", help="one stance (or all) of a recording to stance CSVs",
                         description="Write one stance phase of a gait recording (C3D through ezc3d, OpenSim "
                                     ".trc markers with a _grf.mot, or a footenv-gait-table/1 CSV) as a footenv "
                                     "stance CSV with its provenance in the header; --all writes every "
                                     "complete stance into a folder. Conventions: footenv/stance/gait.py, "
                                     "footenv/stance/opensim.py and the README.")
    _add_source(imp)
    imp.add_argument("--out", required=True, metavar="STANCE.csv",
                     help="stance CSV to write (with --all: the folder to write STEM_sK.csv into)")
    imp.add_argument("--all", action="store_true", help="import every complete stance of the side into --out")
    imp.add_argument("--stance", type=int, default=1, metavar="K",
                     help="which stance, 1-based as 'footenv stance list' shows (default 1)")
    imp.add_argument("--markers", metavar=",".join(f"{r}=LABEL" for r in ROLES),
                     help="marker labels of the prosthetic side (default: KNEE,ANKLE,HEEL,TOE or the "
                          "Plug-in Gait RKNE,RANK,RHEE,RTOE / LKNE,LANK,LHEE,LTOE, the foot on the plate); "
                          "with --ik only heel and toe")
    imp.add_argument("--ik", metavar="IK.mot",
                     help="the shank angle from OpenSim inverse kinematics (pelvis_tilt + hip_flexion + "
                          "knee_angle of the side) instead of knee and ankle markers")
    imp.add_argument("--foot-length", type=float, metavar="MM",
                     help="the sole's length from the heel marker [mm], the COP's 100 %% (default: the "
                          "heel-toe marker distance; give it when the toe marker is not at the toe tip)")
    imp.add_argument("--body-weight", type=float, metavar="N",
                     help="body weight [N] (default: the body mass in the file, else the mean force over "
                          "whole strides of both feet where the recording holds them)")
    imp.add_argument("--marker-cutoff", type=float, default=MARKER_CUTOFF_HZ, metavar="HZ",
                     help=f"marker low-pass cut-off [Hz] (default {MARKER_CUTOFF_HZ:g})")
    imp.add_argument("--max-gap-frames", type=int, default=MAX_GAP_FRAMES, metavar="N",
                     help=f"marker gaps of up to N frames are filled by a cubic spline (default {MAX_GAP_FRAMES}; "
                          "0 fills none)")
    lst = sub.add_parser("list", help="the stances found in a recording",
                         description="List the complete stance phases (load above the threshold) of "
                                     "every force plate (or force set) of a recording.")
    _add_source(lst)


def run(args) -> int:
    from ..common.validation import input_file
    from ..stance.gait import _check_side, find_stances, import_all, import_stance, read_trial, write_imported

    input_file("FILE", args.file)      # a folder or a FIFO named as such, not as "no such file"
    ik = getattr(args, "ik", None)       # list takes no --ik
    for option, path in (("--grf", args.grf), ("--external-loads", args.external_loads), ("--ik", ik)):
        if path is not None:
            input_file(option, path)
    out = None
    if args.stance_command == "import" and not args.all:
        from ..common.outputs import Outputs
        out = Outputs({"--out": (args.out, (".csv",))},                          # before any reading
                      inputs={"FILE": args.file, "--grf": args.grf, "--external-loads": args.external_loads,
                              "--ik": ik},
                      announce=False)     # _summary says what was written
    trial = read_trial(args.file, args.grf, args.external_loads)
    if args.stance_command == "list":
        side = _check_side(trial, args.side) if args.side else None
        stances = find_stances(trial, args.threshold, args.force_cutoff, args.plate, side=side)
        print(f"{trial.source} ({trial.file_format}): {len(trial.plates)} plate(s), "
              f"{len(stances)} complete stance(s) above {args.threshold:g} N"
              + (f" of side {side}" if side else ""))
        with_sides = any(trial.plate_sides)
        print(f"{'stance':>6}  {'plate':>5}  " + ("side  " if with_sides else "") +
              f"{'start [s]':>9}  {'end [s]':>8}  {'duration [s]':>12}  {'peak [N]':>8}")
        for s in stances:
            foot = (f"{trial.plate_sides[s.plate - 1] or '?':>4}  " if with_sides else "")
            print(f"{s.index:>6}  {s.plate:>5}  {foot}{s.start_s:>9.3f}  {s.end_s:>8.3f}  "
                  f"{s.duration_s:>12.3f}  {s.peak_force_N:>8.1f}")
        if with_sides and not side:
            print("  (import numbers the stances of one side: --side r|l, as 'list --side' shows)")
        return 0
    options = dict(markers=args.markers, plate=args.plate, body_weight_N=args.body_weight,
                   threshold_N=args.threshold, marker_cutoff_hz=args.marker_cutoff,
                   force_cutoff_hz=args.force_cutoff, side=args.side, ik=args.ik,
                   max_gap_frames=args.max_gap_frames,
                   foot_length_m=None if args.foot_length is None else args.foot_length * 1e-3)
    if args.all:
        written = import_all(trial, args.out, **options)
        for path, imported in written:
            _summary(path, imported)
        print(f"wrote {len(written)} stance(s) into {args.out}")
        return 0
    imported = import_stance(trial, stance=args.stance, **options)
    with out.target("--out") as tmp:
        write_imported(imported, tmp)
    _summary(args.out, imported)
    return 0


def _summary(path, imported) -> None:
    i, s = imported.info, imported.stance
    print(f"wrote {path}: stance {i['stance']} of {i['stances']} (plate {i['plate']}"
          + (f", side {i['side']}" if i.get("side") else "")
          + f", {i['start_s']:.3f}-{i['end_s']:.3f} s), {s.time_s.size} samples over {s.duration_s:.3f} s")
    roles = ", ".join(f"{r}={label}" for r, label in i["markers"].items())
    filled = sum((i.get("filled_frames") or {}).values())
    print(f"  markers {roles}" + (f" ({filled} frame(s) filled)" if filled else "") + "; body weight "
          f"{i['body_weight_N']:.1f} N ({i['body_weight_source']})")
    print(f"  peak vGRF {s.grf_vertical_bw.max():.3f} BW, pylon angle {s.pylon_angle_rad[0]:+.3f} -> "
          f"{s.pylon_angle_rad[-1]:+.3f} rad ({i.get('angle_source', 'knee and ankle markers')}), "
          f"COP {100 * s.cop_fraction[0]:.1f} -> {100 * s.cop_fraction[-1]:.1f} %"
          + (f" ({i['cop_samples_clamped']} samples clamped to 0..100 %)" if i["cop_samples_clamped"] else ""))
