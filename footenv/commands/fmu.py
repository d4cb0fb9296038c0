"""``footenv fmu``: build (``footenv fmu build --out PATH``) and time (``footenv fmu bench``)
the FMI 2.0 / 3.0 co-simulation unit."""

from __future__ import annotations

from ._options import add_shared


def add_arguments(p) -> None:
    sub = p.add_subparsers(dest="fmu_command", metavar="ACTION", required=True)
    build = sub.add_parser("build", help="write FootProsthesis.fmu (needs a C compiler)",
                           description="Write FootProsthesis.fmu, an FMI 2.0 (or, with --fmi-version 3, "
                                       "FMI 3.0) co-simulation FMU of the foot: a native library, "
                                       "compiled here with the system C compiler, that runs the footenv "
                                       "model packed in the FMU in a Python worker process (this Python, "
                                       "or $FOOTENV_FMU_PYTHON; it needs numpy, scipy and pymunk).")
    build.add_argument("--out", metavar="PATH", default="FootProsthesis.fmu",
                       help="FMU file (.fmu) or existing folder (default: ./FootProsthesis.fmu)")
    build.add_argument("--fmi-version", type=int, choices=(2, 3), default=2,
                       help="FMI 2.0 (default) or FMI 3.0 co-simulation; the same model behind either")
    bench = sub.add_parser("bench", help="time the FMU: worker start, 10 ms doStep, real-time factor, state",
                           description="Build the FMU in a temporary folder and time it through FMPy over "
                                       "the reference stance: worker start, the median 10 ms doStep against "
                                       "the same step taken directly, the real-time factor, and FMU state "
                                       "save/restore. Needs FMPy and a C compiler.")
    bench.add_argument("--steps", type=int, default=60, metavar="N",
                       help="doSteps per repeat (default 60: 0.6 s of stance)")
    bench.add_argument("--repeats", type=int, default=3, metavar="N", help="repeats; medians over them (default 3)")
    add_shared(bench, "fidelity")
    add_shared(bench, "json")


def run(args) -> int:
    import sys

    if args.fmu_command == "bench":
        return _bench(args)

    from pathlib import Path

    from footenv.fmu.build import MODEL_NAME, PYTHON_ENV, build_fmu
    from ..common.outputs import check_output

    if not args.out.strip():
        raise ValueError(f"--out {args.out!r}: empty file name; give a .fmu file or an existing folder")
    given = Path(args.out)
    dest = given / f"{MODEL_NAME}.fmu" if given.is_dir() else given
    target = check_output("--out", dest)     # the file written: a symlink's target, never a FIFO or device
    try:
        path = build_fmu(target, fmi_version=args.fmi_version)
    except RuntimeError as exc:
        raise ValueError(str(exc)) from None
    print(f"wrote {path}")
    print(f"its worker runs with {sys.executable} (or ${PYTHON_ENV}), which needs numpy, scipy and pymunk")
    return 0


def _bench(args) -> int:
    from footenv.fmu.timing import measure

    from ..common.outputs import Outputs
    out = Outputs({"--json": (args.json, None)})
    if args.steps < 1 or args.repeats < 1:
        raise ValueError(f"--steps {args.steps} and --repeats {args.repeats}: both must be >= 1")
    r = measure(steps=args.steps, repeats=args.repeats, fidelity=args.fidelity)
    print(f"fidelity {r['fidelity']}: median over {r['repeats']} repeats of {r['steps']} steps of "
          f"{r['step_s'] * 1e3:g} ms")
    print(f"  worker start (fmi2Instantiate)   {r['instantiate_ms']:8.1f} ms")
    print(f"  doStep 10 ms                     {r['do_step_ms']:8.2f} ms   (direct model step "
          f"{r['direct_step_ms']:.2f} ms, ratio {r['overhead_ratio']:.3f})")
    print(f"  real-time factor                 {r['real_time_factor']:8.2f}      (wall / simulated; < 1 is "
          "faster than real time)")
    print(f"  state save / restore at {r['state_at_s']:.2f} s   {r['state_save_ms']:6.1f} / "
          f"{r['state_restore_ms']:.1f} ms")
    out.write_json("--json", r)
    return 0
