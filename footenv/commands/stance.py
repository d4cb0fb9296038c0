"""``footenv stance``: measured gait data (C3D or a gait table) to footenv stance CSVs."""

from __future__ import annotations

from ..stance.gait import FORCE_CUTOFF_HZ, LOAD_THRESHOLD_N, MARKER_CUTOFF_HZ, ROLES


def _add_detection(p) -> None:
    p.add_argument("--plate", type=int, metavar="N", help="force plate number, 1-based (default: all plates)")
    p.add_argument("--threshold", type=float, default=LOAD_THRESHOLD_N, metavar="N",
                   help=f"load threshold of a stance [N] (default {LOAD_THRESHOLD_N:g})")
    p.add_argument("--force-cutoff", type=float, default=FORCE_CUTOFF_HZ, metavar="HZ",
                   help=f"force and moment low-pass cut-off [Hz] (default {FORCE_CUTOFF_HZ:g})")


def add_arguments(p) -> None:
    sub = p.add_subparsers(dest="stance_command", metavar="ACTION", required=True)
    imp = sub.add_parser("import", help="one stance of a C3D file or gait table to a stance CSV",
                         description="Write one stance phase of a gait recording (C3D through ezc3d, or a "
                                     "footenv-gait-table/1 CSV) as a footenv stance CSV with its provenance "
                                     "in the header. Conventions: footenv/stance/gait.py and the README.")
    imp.add_argument("file", metavar="FILE", help="recording: .c3d, or a gait table (CSV)")
    imp.add_argument("--out", required=True, metavar="STANCE.csv", help="stance CSV to write")
    imp.add_argument("--stance", type=int, default=1, metavar="K",
                     help="which stance, 1-based as 'footenv stance list' shows (default 1)")
    imp.add_argument("--markers", metavar=",".join(f"{r}=LABEL" for r in ROLES),
                     help="marker labels of the prosthetic side (default: KNEE,ANKLE,HEEL,TOE or the "
                          "Plug-in Gait RKNE,RANK,RHEE,RTOE / LKNE,LANK,LHEE,LTOE, the foot on the plate)")
    _add_detection(imp)
    imp.add_argument("--body-weight", type=float, metavar="N",
                     help="body weight [N] (default: the body mass in the file, PROCESSING:Bodymass)")
    imp.add_argument("--marker-cutoff", type=float, default=MARKER_CUTOFF_HZ, metavar="HZ",
                     help=f"marker low-pass cut-off [Hz] (default {MARKER_CUTOFF_HZ:g})")
    lst = sub.add_parser("list", help="the stances found in a C3D file or gait table",
                         description="List the complete stance phases (load above the threshold) of "
                                     "every force plate of a recording.")
    lst.add_argument("file", metavar="FILE", help="recording: .c3d, or a gait table (CSV)")
    _add_detection(lst)


def run(args) -> int:
    from ..common.validation import input_file
    from ..stance.gait import find_stances, import_stance, read_trial, write_imported

    input_file("FILE", args.file)      # a folder or a FIFO named as such, not as "no such file"

    if args.stance_command == "list":
        trial = read_trial(args.file)
        stances = find_stances(trial, args.threshold, args.force_cutoff, args.plate)
        print(f"{trial.source} ({trial.file_format}): {len(trial.plates)} plate(s), "
              f"{len(stances)} complete stance(s) above {args.threshold:g} N")
        print(f"{'stance':>6}  {'plate':>5}  {'start [s]':>9}  {'end [s]':>8}  {'duration [s]':>12}  {'peak [N]':>8}")
        for s in stances:
            print(f"{s.index:>6}  {s.plate:>5}  {s.start_s:>9.3f}  {s.end_s:>8.3f}  {s.duration_s:>12.3f}  "
                  f"{s.peak_force_N:>8.1f}")
        return 0
    from ..common.outputs import Outputs
    out = Outputs({"--out": (args.out, None)}, inputs={"FILE": args.file})
    imported = import_stance(args.file, stance=args.stance, markers=args.markers, plate=args.plate,
                             body_weight_N=args.body_weight, threshold_N=args.threshold,
                             marker_cutoff_hz=args.marker_cutoff, force_cutoff_hz=args.force_cutoff)
    with out.target("--out") as tmp:
        write_imported(imported, tmp)
    path = args.out
    i, s = imported.info, imported.stance
    print(f"wrote {path}: stance {i['stance']} of {i['stances']} (plate {i['plate']}, "
          f"{i['start_s']:.3f}-{i['end_s']:.3f} s), {s.time_s.size} samples over {s.duration_s:.3f} s")
    roles = ", ".join(f"{r}={i['markers'][r]}" for r in ROLES)
    print(f"  markers {roles}; body weight "
          f"{i['body_weight_N']:.1f} N ({i['body_weight_source']})")
    print(f"  peak vGRF {s.grf_vertical_bw.max():.3f} BW, pylon angle {s.pylon_angle_rad[0]:+.3f} -> "
          f"{s.pylon_angle_rad[-1]:+.3f} rad, COP {100 * s.cop_fraction[0]:.1f} -> {100 * s.cop_fraction[-1]:.1f} %"
          + (f" ({i['cop_samples_clamped']} samples clamped to 0..100 %)" if i["cop_samples_clamped"] else ""))
    return 0
