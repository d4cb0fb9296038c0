"""Sweep throughput: cases per hour against the number of workers, local pool and Ray.

Every configuration runs the same cases from scratch (no output, no resume) in
one call, so the figures share the machine's state. Cases per hour count the
sweep's wall time after the executor is up; start-up is reported apart: for
Ray, ``ray.init`` of a local instance plus the first task's extra latency
(worker processes start and import footenv); for the pool, the first result's
latency beyond its own case time. Each case also reports its CPU time: on a
shared machine, a case's wall time grows with the other load while its CPU time
does not, so ``cases_per_cpu_hour`` is what one free core would do. Speed-up
is against the fewest workers run on the same executor (normally 1; named in
``speedup_baseline_workers``). Every argument is checked before any case runs.
"""

from __future__ import annotations

import os
import statistics
import time

from ..benchmarks.speed import machine_info
from ..common import validation as v
from .executors import EXECUTORS, MAX_LOCAL_WORKERS, default_workers, run_local, run_ray
from .spec import SweepSpec, load_spec


def _timed(rows_iter, n: int, info: dict | None = None) -> dict:
    start = time.perf_counter()
    first_s, first_case_s, case_times, cpu_times, failed = None, None, [], [], 0
    for row in rows_iter:
        now = time.perf_counter() - start
        if first_s is None:
            first_s, first_case_s = now, row["wall_time_s"]
        case_times.append(row["wall_time_s"])
        cpu_times.append(row["cpu_time_s"])
        failed += row["status"] != "ok"
    wall = time.perf_counter() - start
    init = (info or {}).get("ray_startup_s", 0.0)
    startup = init + max(0.0, first_s - init - first_case_s)
    return {"wall_s": wall, "startup_s": startup, "ray_init_s": init if info else None,
            "first_result_s": first_s, "cases": len(case_times), "failed": failed,
            "median_case_s": statistics.median(case_times),
            "median_case_cpu_s": statistics.median(cpu_times),
            "cases_per_hour": 3600.0 * len(case_times) / max(wall - startup, 1e-9)}


def check_bench_arguments(workers, executors) -> tuple[list[int], list[str]]:
    """The worker counts (integers >= 1, each once) and executors (known, each once), checked."""
    if isinstance(workers, (int, str)) or not workers:
        raise ValueError(f"--workers {workers!r}: expected one or more worker counts")
    counts = [v.positive_int("--workers", n) for n in workers]
    if len(set(counts)) != len(counts):
        raise ValueError(f"--workers {' '.join(map(str, workers))}: each count once")
    if isinstance(executors, str) or not executors:
        raise ValueError(f"--executors {executors!r}: expected one or more of {', '.join(EXECUTORS)}")
    for name in executors:
        if name not in EXECUTORS:
            raise ValueError(f"--executors {name!r}: unknown; allowed: {', '.join(EXECUTORS)}")
    if len(set(executors)) != len(executors):
        raise ValueError(f"--executors {' '.join(executors)}: each executor once")
    if "local" in executors and max(counts) > MAX_LOCAL_WORKERS:
        raise ValueError(f"--workers {max(counts)}: at most {MAX_LOCAL_WORKERS} processes of the local pool "
                         f"(this machine has {default_workers()} core(s))")
    if "ray" in executors:
        try:
            import ray  # noqa: F401
        except ImportError:
            raise ValueError("--executors ray: needs Ray (pip install 'footenv[scale]')") from None
    return counts, list(executors)


def run_sweep_bench(spec: SweepSpec | str, workers=(1, 2), executors=("local", "ray")) -> dict:
    """Run the spec's cases once per (executor, workers) and report cases per hour."""
    workers, executors = check_bench_arguments(workers, executors)
    spec = load_spec(spec) if not isinstance(spec, SweepSpec) else spec
    cases = [c.to_dict() for c in spec.cases()]
    load_before = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    runs = []
    for executor in executors:
        for n in workers:
            if executor == "local":
                r = _timed(run_local(cases, n), len(cases))
            else:
                info = {}
                r = _timed(run_ray(cases, None, n, info=info), len(cases), info)
            runs.append({"executor": executor, "workers": n, **r})
    for r in runs:
        base = min((x for x in runs if x["executor"] == r["executor"]), key=lambda x: x["workers"])
        r["speedup"] = r["cases_per_hour"] / base["cases_per_hour"]
        r["speedup_baseline_workers"] = base["workers"]
    load_after = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    cpu = statistics.median(x["median_case_cpu_s"] for x in runs)
    return {"machine": machine_info(), "spec": spec.source, "cases": len(cases),
            "median_case_s": statistics.median(x["median_case_s"] for x in runs),
            "median_case_cpu_s": cpu,
            "cases_per_cpu_hour": 3600.0 / cpu,
            "load_average_1min": {"before": load_before, "after": load_after},
            "note": f"1-min load average {load_before:.2f} before, {load_after:.2f} after: "
                    "other work shares the cores" if load_before is not None else "",
            "runs": runs}
