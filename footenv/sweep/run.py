"""Run a sweep: expand the spec, skip what the output already holds, run the rest."""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

from .case import spec_columns
from .executors import EXECUTORS, MAX_LOCAL_WORKERS, WorkerLost, default_workers, run_local, run_ray
from .spec import SweepSpec, load_spec
from .store import ResultsStore, journal_path, meta_path, software_versions


@dataclass
class SweepRun:
    """What a call of :func:`run_sweep` did."""

    out: str
    cases: int
    skipped: int
    ran: int = 0
    failed: int = 0
    interrupted: str = ""
    signal: str = ""              # the signal that stopped it ("SIGINT", "SIGTERM"), if one did
    wall_time_s: float = 0.0
    executor: str = "local"
    workers: int = 0
    info: dict = field(default_factory=dict)


class _Stopped(BaseException):
    """A signal (SIGINT, SIGTERM) asked the sweep to stop."""


STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def _stop_on_signals():
    """The first SIGINT or SIGTERM raises :class:`_Stopped` where the sweep is; later ones
    are ignored, so that stopping the workers and writing the table is not cut short."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    stopping = []

    def handler(signum, frame):
        if not stopping:
            stopping.append(signum)
            raise _Stopped(signal.Signals(signum).name)
    old = {s: signal.signal(s, handler) for s in STOP_SIGNALS}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def run_sweep(spec: SweepSpec | str, out, *, executor: str = "local", workers: int | None = None,
              ray_address: str | None = None, retry_failed: bool = False, progress: bool = True,
              flush_every_s: float = 10.0) -> SweepRun:
    """Run every case of ``spec`` not yet in ``out`` (.csv or .parquet) and record its row.

    Re-running on the same output skips the cases it holds (by input hash); failed
    cases are skipped too unless ``retry_failed``. Rows are journalled as they
    finish (see :mod:`footenv.sweep.store`); a lost worker, Ctrl-C (any number of
    times) or SIGTERM ends the run with every finished row kept and no worker left
    (``SweepRun.interrupted`` says why). No output (table, journal, sidecar) may be
    one of the inputs (the spec, its design and stance files).
    """
    spec = load_spec(spec) if not isinstance(spec, SweepSpec) else spec
    if executor not in EXECUTORS:
        raise ValueError(f"--executor {executor!r}: unknown; allowed: {', '.join(EXECUTORS)}")
    if ray_address is not None and executor != "ray":
        raise ValueError("--ray-address: only with --executor ray")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"--workers {workers!r}: expected an integer >= 1")
    if executor == "local" and workers is not None and workers > MAX_LOCAL_WORKERS:
        raise ValueError(f"--workers {workers}: at most {MAX_LOCAL_WORKERS} processes on this machine "
                         f"(it has {default_workers()} core(s); more workers than cores only share them)")
    _check_outputs_apart(spec, out)
    cases = spec.cases()
    columns = spec_columns(spec)
    extra = ("ray",) if executor == "ray" else ()
    if Path(out).suffix.lower() == ".parquet":
        extra += ("pyarrow",)
    metadata = {"spec": spec.to_dict(), "spec_source": spec.source, "software": software_versions(extra),
                "started_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
                "executor": executor, "columns": columns}
    store = ResultsStore(out, columns, metadata, flush_every_s=flush_every_s)
    existing = store.load()
    known = {c.id for c in cases}
    stray = [cid for cid in existing if cid not in known]
    if stray:
        raise ValueError(f"--out {out}: holds {len(stray)} row(s) of cases that are not in this spec "
                         "(another spec, or changed protocol options); give another --out")
    if existing and Path(out).exists():
        old_meta = store.loaded_metadata
        if old_meta.get("columns") and old_meta["columns"] != columns:
            raise ValueError(f"--out {out}: its columns differ from this spec's; give another --out")
    finished = {cid for cid, row in existing.items() if row.get("status") == "ok" or not retry_failed}
    todo = [c.to_dict() for c in cases if c.id not in finished]
    n_workers = workers or default_workers()
    run = SweepRun(str(out), len(cases), len(cases) - len(todo), executor=executor, workers=n_workers)
    start = time.perf_counter()
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(cases), initial=run.skipped, unit="case", desc="sweep", smoothing=0.1)
    rows = None
    with _stop_on_signals():
        try:
            if not todo:               # nothing left: no pool, no Ray to start
                rows = iter(())
            elif executor == "local":
                rows = run_local(todo, n_workers)
            else:
                rows = run_ray(todo, ray_address, workers, info=run.info)
            for row in rows:
                store.append(row)
                run.ran += 1
                run.failed += row["status"] != "ok"
                if bar is not None:
                    bar.update(1)
                    if run.failed:
                        bar.set_postfix(failed=run.failed)
        except WorkerLost as exc:
            run.interrupted = str(exc)
        except _Stopped as exc:
            run.signal = str(exc)
            run.interrupted = "interrupted (Ctrl-C)" if run.signal == "SIGINT" else f"terminated ({run.signal})"
        except KeyboardInterrupt:
            run.signal = "SIGINT"
            run.interrupted = "interrupted (Ctrl-C)"
        finally:
            if hasattr(rows, "close"):     # the executor stops its workers (a no-op once done)
                rows.close()
            if bar is not None:
                bar.close()
            store.close()
            run.wall_time_s = time.perf_counter() - start
    return run


def _check_outputs_apart(spec: SweepSpec, out) -> None:
    """Refuse an output (the table, its journal or its sidecar) that is one of the inputs."""
    from ..common.outputs import Outputs
    inputs = {"SPEC": spec.source}
    stances = spec.parameters.get("stance", [])
    named = [(f"designs[{i}]", d) for i, d in enumerate(spec.designs)]
    named += [(f"parameters.stance[{i}]", s) for i, s in enumerate(stances if isinstance(stances, list)
                                                                     else [stances])]
    for where, path in named:
        if Path(path).is_absolute():       # files (resolved); shipped names and the reference are not
            inputs[where] = path
    outputs = {"--out": (out, None), "--out's journal": (journal_path(out), None)}
    if Path(out).suffix.lower() == ".csv":
        outputs["--out's metadata"] = (meta_path(out), None)
    Outputs(outputs, inputs=inputs)
