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
    return [{k: val for k, val in r.items() if k != "wall_time_s"} for r in rows]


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
