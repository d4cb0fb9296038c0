"""Executors: run sweep cases on a local process pool or a Ray cluster.

Both take the cases (plain dicts, so they pickle and travel to Ray workers) and
yield each finished row as soon as it is done, in completion order. Each case
runs :func:`footenv.sweep.case.evaluate_case` in its own process, which is
deterministic: the same case gives the same row on either executor.
"""

from __future__ import annotations

import os
import signal
import time
from collections import deque

from .case import error_row, evaluate_case

EXECUTORS = ("local", "ray")


class WorkerLost(RuntimeError):
    """A worker process died (killed, out of memory) while running cases."""


def _ignore_sigint() -> None:
    # Ctrl-C goes to the whole process group: the sweep process handles it and
    # stops the pool; workers must not die mid-case on their own.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def default_workers() -> int:
    """The cores this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def _context():
    """Workers from a fork server: a clean process (no threads of the caller, such as
    Ray's or gRPC's, which forking would copy), with footenv imported once."""
    import multiprocessing
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["footenv.sweep.case"])
    return ctx


def run_local(cases: list[dict], workers: int | None = None, window: int | None = None):
    """Yield rows from a process pool of ``workers`` processes (default: every core)."""
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool
    n = workers or default_workers()
    todo = deque(cases)
    window = window or 2 * n
    pool = ProcessPoolExecutor(max_workers=n, initializer=_ignore_sigint, mp_context=_context())
    pending = set()
    try:
        while todo or pending:
            while todo and len(pending) < window:
                pending.add(pool.submit(evaluate_case, todo.popleft()))
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                try:
                    yield future.result()
                except BrokenProcessPool:
                    raise WorkerLost("a worker process died (killed or out of memory); the cases it and "
                                     "the other workers were running are not recorded") from None
    finally:
        pool.shutdown(wait=False, cancel_futures=True)


def start_ray(address: str | None = None, workers: int | None = None) -> tuple[object, float, bool]:
    """Connect to Ray at ``address`` ("auto" or host:port) or start a local Ray with
    ``workers`` CPUs. Returns (ray module, start-up seconds, whether we started it)."""
    try:
        import ray
    except ImportError:
        raise ValueError("--executor ray: needs Ray (pip install 'footenv[scale]')") from None
    start = time.perf_counter()
    if ray.is_initialized():
        return ray, 0.0, False
    kwargs = dict(include_dashboard=False, log_to_driver=False, configure_logging=False)
    if address:
        _check_reachable(address)
        try:
            ray.init(address=address, **kwargs)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            raise ValueError(f"--ray-address {address}: cannot connect to a Ray cluster ({exc})") from None
    else:
        ray.init(num_cpus=workers or default_workers(), **kwargs)
    return ray, time.perf_counter() - start, True


def _check_reachable(address: str, timeout_s: float = 5.0) -> None:
    """Fail fast on a host:port nobody listens on (Ray itself retries for minutes)."""
    if address == "auto":
        return
    target = address.split("://", 1)[-1]
    host, sep, port = target.rpartition(":")
    if not sep or not port.isdigit():
        raise ValueError(f"--ray-address {address}: expected 'auto' or host:port")
    import socket
    try:
        socket.create_connection((host or "127.0.0.1", int(port)), timeout=timeout_s).close()
    except OSError as exc:
        raise ValueError(f"--ray-address {address}: cannot connect to a Ray cluster ({exc})") from None


def run_ray(cases: list[dict], address: str | None = None, workers: int | None = None,
            window: int | None = None, info: dict | None = None):
    """Yield rows from Ray tasks (one CPU each) on the cluster at ``address``, or on a
    local Ray started here with ``workers`` CPUs (and stopped at the end).

    A task whose worker dies is retried by Ray (three times by default); if it
    still dies, its case is recorded as failed and the sweep goes on."""
    ray, startup_s, started = start_ray(address, workers)
    if info is not None:
        info["ray_startup_s"] = startup_s
        info["ray_cluster_cpus"] = ray.cluster_resources().get("CPU")
    task = ray.remote(num_cpus=1)(evaluate_case)
    todo = deque(cases)
    window = window or 2 * int(ray.cluster_resources().get("CPU", 1))
    pending = {}
    try:
        while todo or pending:
            while todo and len(pending) < window:
                case = todo.popleft()
                pending[task.remote(case)] = case
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                case = pending.pop(ref)
                try:
                    row = ray.get(ref)
                except ray.exceptions.RayError as exc:
                    # Ray has already retried the task on fresh workers: the case itself kills
                    # them, so it is recorded as failed and the sweep goes on
                    row = error_row(case, f"{type(exc).__name__}: the Ray worker running this case "
                                          f"died ({str(exc).splitlines()[0][:200]})")
                yield row
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)
        if started:
            ray.shutdown()
