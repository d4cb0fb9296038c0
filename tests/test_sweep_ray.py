"""The sweep's Ray executor on a local 2-CPU Ray (needs the scale extra: pip install '.[scale]').

CI installs the extra (.ci/run); without Ray these tests are skipped.
"""

import json

import pytest

ray = pytest.importorskip("ray")

from footenv.cli import main                      # noqa: E402
from footenv.sweep import read_results, run_sweep  # noqa: E402

SPEC = {"parameters": {"young_modulus_GPa": [55, 75], "heel_stiffness_scale": [0.8, 1.2]},
        "protocols": {"bench": {"tests": ["heel10"], "method": "fixed-point", "points": 3}}}


def _numbers(rows):
    return [{k: val for k, val in r.items() if k not in ("wall_time_s", "cpu_time_s")} for r in rows]


def test_ray_gives_the_local_numbers(tmp_path, capsys):
    """The same spec on a local 2-CPU Ray and on the local process pool: identical rows,
    to the last bit; and a second Ray run skips every case."""
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps(SPEC))
    assert main(["sweep", "run", str(spec), "--out", str(tmp_path / "ray.csv"), "--executor", "ray",
                 "--workers", "2", "--quiet"]) == 0
    assert not ray.is_initialized()             # the Ray started for the sweep is stopped
    local = run_sweep(str(spec), tmp_path / "local.csv", workers=2, progress=False)
    assert local.ran == 4
    on_ray, meta = read_results(tmp_path / "ray.csv")
    on_pool, _ = read_results(tmp_path / "local.csv")
    assert all(r["status"] == "ok" for r in on_ray)
    assert _numbers(on_ray) == _numbers(on_pool)
    assert meta["executor"] == "ray" and meta["software"]["ray"] == ray.__version__
    capsys.readouterr()
    again = run_sweep(str(spec), tmp_path / "ray.csv", executor="ray", workers=2, progress=False)
    assert (again.skipped, again.ran) == (4, 0)


def test_bad_ray_address_is_named(tmp_path):
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps(SPEC))
    with pytest.raises(ValueError, match="--ray-address 127.0.0.1:1: cannot connect"):
        run_sweep(str(spec), tmp_path / "r.csv", executor="ray", ray_address="127.0.0.1:1", progress=False)
    with pytest.raises(ValueError, match="--ray-address: only with --executor ray"):
        run_sweep(str(spec), tmp_path / "r.csv", ray_address="auto", progress=False)


def _ray_task_processes() -> list[int]:
    import os
    from pathlib import Path
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                title = Path(f"/proc/{entry}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
            except OSError:
                continue
            if title.startswith("ray::evaluate_case"):
                out.append(int(entry))
    return out


@pytest.mark.slow
def test_killed_ray_worker_loses_no_case(tmp_path):
    """SIGKILL a Ray worker in the middle of a case: Ray runs the case again on a new
    worker, and the sweep ends with every case done, numbers as on the local pool."""
    import os
    import signal
    import subprocess
    import sys
    import time
    from footenv.sweep.store import journal_path
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({**SPEC, "parameters": {"young_modulus_GPa": [50, 56, 62, 68, 74, 80]}}))
    out = tmp_path / "ray.csv"
    proc = subprocess.Popen([sys.executable, "-m", "footenv", "sweep", "run", str(spec), "--out", str(out),
                             "--executor", "ray", "--workers", "2", "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 180
    killed = None
    while time.monotonic() < deadline and killed is None and proc.poll() is None:
        if journal_path(out).exists() and journal_path(out).read_text().count("\n") >= 1:
            tasks = _ray_task_processes()
            if tasks:
                killed = tasks[0]
                os.kill(killed, signal.SIGKILL)
        time.sleep(0.05)
    stdout, err = proc.communicate(timeout=300)
    assert killed is not None, (stdout, err)
    assert proc.returncode == 0, err
    rows, _ = read_results(out)
    assert [r["status"] for r in rows] == ["ok"] * 6
    local = run_sweep(str(spec), tmp_path / "local.csv", workers=2, progress=False)
    assert local.ran == 6
    assert _numbers(rows) == _numbers(read_results(tmp_path / "local.csv")[0])


@pytest.mark.slow
def test_joins_a_running_cluster_by_address(tmp_path):
    """--ray-address host:port joins a running Ray (here one started by this test) and
    leaves it running."""
    import subprocess
    import sys
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({**SPEC, "parameters": {"young_modulus_GPa": [60, 70]}}))
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        address = ray.get_runtime_context().gcs_address
        out = tmp_path / "r.csv"
        done = subprocess.run([sys.executable, "-m", "footenv", "sweep", "run", str(spec), "--out", str(out),
                               "--executor", "ray", "--ray-address", address, "--quiet"],
                              capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        assert ray.cluster_resources().get("CPU") == 2       # the cluster is still up
    finally:
        ray.shutdown()
    rows, meta = read_results(out)
    assert [r["status"] for r in rows] == ["ok", "ok"]
    local = run_sweep(str(spec), tmp_path / "local.csv", workers=2, progress=False)
    assert _numbers(rows) == _numbers(read_results(tmp_path / "local.csv")[0]) and local.ran == 2
