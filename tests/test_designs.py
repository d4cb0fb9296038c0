"""The shipped foot designs: each loads, builds, resegments and carries a load in balance;
the illustrative low-profile foot is lower and labelled as illustrative."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from footenv.design import available_designs, load_design, resegmented
from footenv.model import FootModel
from footenv.protocols.quasistatic import run_quasistatic

FEET = [name for name in available_designs() if load_design(name).base.kind == "pylon"]


def test_a_third_design_is_shipped():
    assert {"beam", "variflex", "lowprofile"} <= set(available_designs())


def test_low_profile_foot_is_lower_and_labelled_illustrative():
    low, vari = load_design("lowprofile"), load_design("variflex")
    assert low.description.startswith("ILLUSTRATIVE")
    top = lambda d: max(y for lam in d.laminas for _, y in lam.polyline_m)   # noqa: E731
    assert top(low) < 0.6 * top(vari)
    assert low.base.axis_bottom_m[1] < vari.base.axis_bottom_m[1]


@pytest.mark.parametrize("name", FEET)
def test_every_foot_stands_in_balance_under_800_N(name):
    """Ramped 800 N on the pylon, held at rest: the ground carries the load plus the foot's weight."""
    model = FootModel(name, pylon="servo", gravity=True)
    model.place(0.0)
    model.set_drag_rate(1e-3 / model.physics_step_s)
    for i in range(1, 41):
        model.set_pylon_force((0.0, -800.0 * i / 40))
        model.step(0.005)
    rest = model.settle(max_time_s=2.0)
    s = rest.sensors
    assert rest.settled and s.in_contact
    assert s.grf_vertical_N == pytest.approx(800.0 + model.total_mass_kg * 9.81, rel=0.01)
    xs = np.array(model.segment_endpoints())[:, :, 0]
    assert xs.min() <= s.cop_x_m <= xs.max()


@pytest.mark.parametrize("name", FEET)
def test_every_foot_resegments_and_runs_a_bench_test(name):
    coarse = resegmented(load_design(name), {"keel": 12, "heel": 7})
    assert [lam.segments for lam in coarse.laminas] == [12, 7]
    result = run_quasistatic("toe20", method="fixed-point", design=name)
    assert result.max_force_N == pytest.approx(400.0, rel=0.01)
    assert result.secant_stiffness_N_per_m > 0
    assert np.all(np.diff(result.deflection_m) > 0)          # deflection grows with the load


@pytest.mark.slow
def test_design_command_validates_and_segments(tmp_path):
    out = tmp_path / "low12.json"
    run = subprocess.run([sys.executable, "-m", "footenv", "design", "segment", "lowprofile",
                          "--segments", "keel=12", "heel=7", "--out", str(out)],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    check = subprocess.run([sys.executable, "-m", "footenv", "design", "validate", str(out)],
                           capture_output=True, text=True)
    assert check.returncode == 0, check.stderr
    assert "lamina keel: 12 segments" in check.stdout and "valid" in check.stdout
    bad = tmp_path / "bad.json"
    bad.write_text(out.read_text().replace('"segments": 12', '"segments": 0'))
    fail = subprocess.run([sys.executable, "-m", "footenv", "design", "validate", str(bad)],
                          capture_output=True, text=True)
    assert fail.returncode == 2 and "segments" in fail.stderr
