"""``footenv sweep``: design studies over many cases (run, plot, bench)."""

from __future__ import annotations

import signal
import sys

from ..common.outputs import FIGURE_SUFFIXES, Outputs
from ._options import add_progress, quiet, show_progress


def add_arguments(p) -> None:
    sub = p.add_subparsers(dest="sweep_command", metavar="ACTION", required=True)
    run = sub.add_parser("run", help="run every case of a sweep spec not yet in the output",
                         description="Run every case of a sweep spec (JSON or TOML) and write one row "
                                     "per case to a CSV or parquet table. Re-running the same command "
                                     "skips the cases the output already holds.")
    run.add_argument("spec", metavar="SPEC", help="sweep spec (.json or .toml)")
    run.add_argument("--out", required=True, metavar="FILE",
                     help="results table: .csv (metadata in FILE.meta.json) or .parquet")
    run.add_argument("--executor", choices=("local", "ray"), default="local",
                     help="local: a process pool on this machine (default); ray: Ray tasks")
    run.add_argument("--ray-address", metavar="A",
                     help="Ray cluster: 'auto' or host:port (default: start a local Ray)")
    run.add_argument("--workers", type=int, metavar="N",
                     help="processes (local) or CPUs of the local Ray (default: every core)")
    run.add_argument("--retry-failed", action="store_true", help="run failed cases again")
    add_progress(run)

    plot = sub.add_parser("plot", help="figures of a sweep's results",
                          description="ROS radius against E and thickness, bench stiffness against "
                                      "body weight (a category chart), energy return against heel "
                                      "stiffness.")
    plot.add_argument("results", metavar="RESULTS", help="results table of footenv sweep run")
    plot.add_argument("--out", metavar="PNG", help="figure file (default: RESULTS with .png)")

    bench = sub.add_parser("bench", help="cases per hour against workers, local and Ray",
                           description="Run the spec's cases with 1 and 2 workers on the local pool "
                                       "and on a local Ray, in one run (see BENCHMARKS.md).")
    bench.add_argument("spec", metavar="SPEC", help="sweep spec (.json or .toml)")
    bench.add_argument("--workers", type=int, nargs="+", default=[1, 2], metavar="N",
                       help="worker counts (default 1 2)")
    bench.add_argument("--executors", nargs="+", choices=("local", "ray"), default=["local", "ray"],
                       help="executors (default local ray)")
    bench.add_argument("--json", metavar="FILE", help="write the figures as JSON")


def run(args) -> int:
    return {"run": _run, "plot": _plot, "bench": _bench}[args.sweep_command](args)


def _run(args) -> int:
    from ..sweep import run_sweep
    from ..sweep.store import meta_path, output_format
    files = Outputs({"--out": (args.out, (".csv", ".parquet"))}, inputs={"SPEC": args.spec}, quiet=quiet(args))
    fmt = output_format(args.out)
    result = run_sweep(args.spec, args.out, executor=args.executor, workers=args.workers,
                       ray_address=args.ray_address, retry_failed=args.retry_failed,
                       progress=show_progress(args))
    print(f"{result.cases} cases: {result.skipped} already in {result.out}, {result.ran} run "
          f"({result.failed} failed) in {result.wall_time_s:.1f} s on {result.executor} "
          f"with {result.workers} worker(s)")
    files.report(result.out, f"metadata in {meta_path(result.out)}" if fmt == ".csv" else "")
    if result.signal:
        # the sweep has stopped and cleaned up; a further Ctrl-C while Python exits must not
        # turn a clean stop into a traceback or a death by signal
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, signal.SIG_IGN)
    if result.interrupted:
        print(f"footenv sweep: stopped: {result.interrupted}; every finished row is kept in "
              f"{result.out}; run the same command again to resume", file=sys.stderr)
        return 128 + signal.Signals[result.signal] if result.signal else 1
    return 0


def _plot(args) -> int:
    from pathlib import Path
    from ..sweep.plot import plot_sweep
    out = args.out or str(Path(args.results).with_suffix(".png"))
    files = Outputs({"--out": (out, FIGURE_SUFFIXES)}, inputs={"RESULTS": args.results})
    notes = plot_sweep(args.results, out)
    files.report(out)
    for note in notes:
        print(f"  {note}")
    return 0


def _bench(args) -> int:
    from ..sweep.bench import check_bench_arguments, run_sweep_bench
    check_bench_arguments(args.workers, args.executors)
    files = Outputs({"--json": (args.json, None)}, inputs={"SPEC": args.spec})
    out = run_sweep_bench(args.spec, workers=args.workers, executors=args.executors)
    files.write_json("--json", out)
    m = out["machine"]
    print(f"machine: {m['cpu']}, {m['cores']} cores ({out['note']})")
    print(f"{out['cases']} cases per run, median case {out['median_case_s']:.2f} s wall, "
          f"{out['median_case_cpu_s']:.2f} s CPU ({out['cases_per_cpu_hour']:.0f} cases per CPU-hour)")
    print(f"  {'executor':>8} {'workers':>7} {'wall [s]':>9} {'cases/h':>9} {'speed-up':>8} {'start-up [s]':>12} "
          f"{'case wall/CPU [s]':>17}")
    for r in out["runs"]:
        print(f"  {r['executor']:>8} {r['workers']:>7} {r['wall_s']:>9.1f} {r['cases_per_hour']:>9.0f} "
              f"{r['speedup']:>8.2f} {r['startup_s']:>12.2f} "
              f"{r['median_case_s']:>8.2f}/{r['median_case_cpu_s']:.2f}")
    return 0
