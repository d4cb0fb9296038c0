"""The outputs of footenv's faces stay bit-identical to those recorded at release e650827.

The capture is of the thesis' idealized foot (``configuration="ideal"``), the default when it
was made; the realistic default's physics is checked by its own tests (test_configurations.py).

``golden_outputs.py`` (next to this file) captures a stance replay, bench tests, Gymnasium
episodes and FMU runs through footenv's public faces; ``data/golden_outputs.json`` holds
that capture made at commit e650827 (before the layers became folders). Regenerate it only
on purpose: ``python tests/golden_outputs.py``.
"""

from __future__ import annotations

import importlib.util
import json
import math
import warnings
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
_spec = importlib.util.spec_from_file_location("footenv_golden_outputs", HERE / "golden_outputs.py")
golden_outputs = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(golden_outputs)

RELATIVE_TOLERANCE = 1e-9    # other pymunk / numpy builds: sample values within this
MAX_REPORTED = 25            # differences listed in a failure message
# outputs added after the capture (new JSON keys; every value the capture holds stays checked):
# the bench tests' settling record and unloading branch, the replay's body-weight source, hysteresis and reference-window roll-over fit
ADDED_SINCE_CAPTURE = {"quasistatic": ("rest_speed_m_s", "rest_speed_reached_m_s", "settle_time_s",
                                       "unsettled_points", "hysteresis", "unloading_force_N",
                                       "unloading_deflection_m", "hysteresis_percent", "configuration"),
                       "replay": ("body_weight_source", "ros.reference_window", "ros.reference_window_fit",
                                  "hysteresis", "configuration")}


def _added_since_capture(run: str, key: str) -> bool:
    """Whether ``key`` of ``run`` is, or lies under, an output added after the capture."""
    return any(key == entry or key.startswith((f"{entry}.", f"{entry}["))
               for entry in ADDED_SINCE_CAPTURE.get(run.split(".")[0], ()))


@pytest.fixture(scope="module")
def golden() -> dict:
    path = golden_outputs.GOLDEN_PATH
    if not path.is_file():
        pytest.fail(f"{path} is missing: generate it with the code of commit e650827 "
                    "(python tests/golden_outputs.py)")
    data = json.loads(path.read_text(encoding="utf-8"))
    assert data["format"] == golden_outputs.FORMAT, \
        f"{path}: format {data['format']}, expected {golden_outputs.FORMAT}"
    return data


def _same_engine(golden: dict, current: dict) -> bool:
    return all(golden["versions"][k] == current["versions"][k] for k in ("pymunk", "numpy"))


def _close(a_hex: str, b_hex: str, scale: float) -> bool:
    a, b = float.fromhex(a_hex), float.fromhex(b_hex)
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    if math.isinf(a) or math.isinf(b):
        return a == b
    return abs(a - b) <= RELATIVE_TOLERANCE * max(abs(a), abs(b), scale)


def _values(rec: dict) -> list[str]:
    return rec["hex"] if "hex" in rec else rec["samples"]["hex"]


def _tolerant_difference(want: dict, got: dict) -> str | None:
    """What differs between two records beyond RELATIVE_TOLERANCE (None if nothing)."""
    if want["kind"] != got["kind"]:
        return f"kind {got['kind']} != golden {want['kind']}"
    if want["kind"] == "float":
        return None if _close(want["hex"], got["hex"], 0.0) else f"{got['hex']} != golden {want['hex']}"
    if want["kind"] != "array":
        return None if want == got else f"{got} != golden {want}"
    if (want["dtype"], want["shape"]) != (got["dtype"], got["shape"]):
        return f"dtype/shape {got['dtype']} {got['shape']} != golden {want['dtype']} {want['shape']}"
    if "samples" in want and want["samples"]["index"] != got["samples"]["index"]:
        # the argmin/argmax sample moved: compare at the golden's indices only where both sampled
        both = [i for i in want["samples"]["index"] if i in got["samples"]["index"]]
        wv = dict(zip(want["samples"]["index"], want["samples"]["hex"]))
        gv = dict(zip(got["samples"]["index"], got["samples"]["hex"]))
        pairs = [(i, wv[i], gv[i]) for i in both]
    else:
        idx = want["samples"]["index"] if "samples" in want else range(len(want["hex"]))
        pairs = list(zip(idx, _values(want), _values(got)))
    finite = [abs(float.fromhex(h)) for _, h, _ in pairs if math.isfinite(float.fromhex(h))]
    scale = max(finite, default=0.0)     # zeros in a series are compared against its size
    bad = [(i, g, w) for i, w, g in pairs if not _close(w, g, scale)]
    if bad:
        i, g, w = bad[0]
        return (f"{len(bad)} of {len(pairs)} compared values differ, e.g. [{i}] {float.fromhex(g)!r} "
                f"!= golden {float.fromhex(w)!r}")
    return None


def _differences(want_runs: dict, got_runs: dict, exact: bool) -> list[str]:
    out = []
    for run in sorted(want_runs):
        if run not in got_runs:
            out.append(f"{run}: not produced")
            continue
        want, got = want_runs[run], got_runs[run]
        for key in sorted(set(want) | set(got)):
            if key not in got:
                out.append(f"{run} / {key}: missing now")
            elif key not in want:
                if not _added_since_capture(run, key):
                    out.append(f"{run} / {key}: new output, not in the golden file")
            elif exact:
                if want[key] != got[key]:
                    w, g = want[key], got[key]
                    detail = ""
                    if w.get("kind") == g.get("kind") == "array":
                        detail = _tolerant_difference(w, g) or "bits differ, values within tolerance"
                    out.append(f"{run} / {key}: not bit-identical ({detail or f'{g} != golden {w}'})")
            else:
                diff = _tolerant_difference(want[key], got[key])
                if diff:
                    out.append(f"{run} / {key}: {diff}")
    for run in sorted(set(got_runs) - set(want_runs)):
        out.append(f"{run}: new run, not in the golden file")
    return out


def _listing(diffs: list[str]) -> str:
    more = f"\n  ... {len(diffs) - MAX_REPORTED} more" if len(diffs) > MAX_REPORTED else ""
    return "\n  ".join(diffs[:MAX_REPORTED]) + more


def _check(golden: dict, part: str) -> None:
    import footenv

    current = golden_outputs.capture([part])
    want_runs = {name: rec for name, rec in golden["runs"].items() if name.split(".")[0] == part}
    assert want_runs, f"the golden file has no {part} runs"
    where = f"footenv from {Path(footenv.__file__).resolve().parent}"
    print(f"\n{part}: {where}")
    if _same_engine(golden, current):
        diffs = _differences(want_runs, current["runs"], exact=True)
        assert not diffs, (
            f"{part}: outputs are not bit-identical to {golden_outputs.GOLDEN_PATH.name} "
            f"(same pymunk {current['versions']['pymunk']} and numpy {current['versions']['numpy']}; {where}):\n  "
            + _listing(diffs))
    else:
        diffs = _differences(want_runs, current["runs"], exact=False)
        assert not diffs, (
            f"{part}: outputs differ from {golden_outputs.GOLDEN_PATH.name} beyond a relative "
            f"{RELATIVE_TOLERANCE:g}. "
            f"NOT compared bit for bit: the engine differs from the golden one (pymunk "
            f"{current['versions']['pymunk']} vs {golden['versions']['pymunk']}, numpy {current['versions']['numpy']} "
            f"vs {golden['versions']['numpy']}; other builds may round differently), so only the recorded values "
            f"and samples were compared within a relative {RELATIVE_TOLERANCE:g} ({where}):\n  "
            + _listing(diffs))
        warnings.warn(f"{part}: pymunk/numpy ({current['versions']['pymunk']}/{current['versions']['numpy']}) "
                      f"differ from the golden capture's ({golden['versions']['pymunk']}/"
                      f"{golden['versions']['numpy']}): compared within a relative {RELATIVE_TOLERANCE:g}, "
                      "not bit for bit")


_FMU_REASON = golden_outputs.fmu_unavailable_reason()


@pytest.mark.parametrize("part", [
    "replay",
    "quasistatic",
    "env",
    pytest.param("fmu", marks=pytest.mark.skipif(_FMU_REASON is not None, reason=f"FMU run: {_FMU_REASON}")),
])
def test_outputs_are_identical_to_the_golden_capture(golden, part):
    """The layers as folders changed no output bit.

    A stance replay (contact and prescribed-grf), bench tests (contact and fixed-point),
    Gymnasium episodes (seeded, deterministic actions, domain randomisation) and FMU runs
    (FMI 2.0 and 3.0), run through footenv's public API, give exactly the outputs recorded in
    tests/data/golden_outputs.json at commit e650827 (one value changed on purpose since: the
    FMU's COP at ``fast`` at 70 ms, when the contact reading began taking off a re-touching
    arbiter's stale impulses, footenv.physics.sensing.ContactReader): every float bit-identical
    (float.hex or sha256 of the float64 bytes) when pymunk and numpy are the recorded
    versions; with other versions, the recorded values and samples within a relative 1e-9
    (other engine builds may round differently; the message says so).
    """
    _check(golden, part)
