"""Quasi-static bench tests (§3.1–3.2): plate contact, the thesis' fixed point, and the plate API."""

import argparse
import dataclasses
import json
import math

import numpy as np
import pytest

from footenv.commands import quasistatic as command
from footenv.design import load_design
from footenv.chain.geometry import build_geometry
from footenv.model import FootModel
from footenv.protocols.fit import load_curves
from footenv.protocols.quasistatic import (
    BENCH_TESTS,
    fixed_point,
    load_axis_design,
    static_fixed_point_deflection,
    tangent_stiffness,
)
from footenv.protocols.quasistatic import run_quasistatic as _run_quasistatic
from footenv.chain.statics import solve_static

TESTS = list(BENCH_TESTS)


def run_quasistatic(*args, **kwargs):
    """The bench tests of the thesis' lossless foot (unless a configuration is given): these tests
    check the bench physics against the static solver, which has no joint friction; the default
    foot's loop is checked in test_configurations.py and test_hysteresis.py."""
    kwargs.setdefault("configuration", "ideal")
    return _run_quasistatic(*args, **kwargs)


@pytest.fixture(scope="module")
def contact():
    return {name: run_quasistatic(name, method="contact") for name in TESTS}


@pytest.fixture(scope="module")
def fixed():
    return {name: run_quasistatic(name, method="fixed-point") for name in TESTS}


@pytest.fixture(scope="module")
def geometry():
    return build_geometry("variflex")



# ------------------------------------------------------------------ plate API
def test_plate_force_is_positive_when_pressing_and_its_cop_lies_on_the_plate():
    model = FootModel("variflex", pylon="clamped", ground=False, gravity=False)
    model.place(math.radians(-20.0), 0.0)       # toe down: the toe tip touches y = 0
    model.add_plate((0.0, 1.0), -0.001, friction=0.0)
    s = model.step(0.001)
    assert s.plate_force_N == 0.0 and s.plate_cop_m is None        # 1 mm gap: no contact
    model.set_drag_rate(600.0)
    for k in range(1, 11):
        model.move_plate(0.0005 * k)
        s = model.step(0.002)
    s = model.settle(max_time_s=0.5, speed_tolerance_m_s=1e-4).sensors
    assert s.plate_force_N > 50.0                                   # the plate presses the foot up
    x, y = s.plate_cop_m
    assert y == pytest.approx(0.005, abs=1e-9)                      # on the plate line n·x = offset
    toe = model.bodies[model.geometry.segment("sr16").body].local_to_world(
        tuple(model.geometry.segment("sr16").b - model.geometry.bodies[
            model.geometry.segment("sr16").body].centre_m))
    assert x == pytest.approx(toe.x, abs=1e-4)                      # under the toe cap's centre


def test_plate_api_rejects_bad_input():
    model = FootModel("variflex", pylon="clamped", ground=False)
    with pytest.raises(ValueError, match="move_plate: no plate"):
        model.move_plate(0.0)
    with pytest.raises(ValueError, match=r"normal = \(0.0, 0.0\): must not be the zero vector"):
        model.add_plate((0.0, 0.0), 0.0)
    with pytest.raises(ValueError, match="offset_m = nan"):
        model.add_plate((0.0, 1.0), float("nan"))
    with pytest.raises(ValueError, match="friction = -0.1: must be >= 0"):
        model.add_plate((0.0, 1.0), 0.0, friction=-0.1)
    model.add_plate((0.0, 1.0), 0.0)
    with pytest.raises(ValueError, match="already has a plate"):
        model.add_plate((0.0, 1.0), 0.0)
    with pytest.raises(ValueError, match="offset_m = inf"):
        model.move_plate(float("inf"))
    frictionless = FootModel("variflex", pylon="clamped", ground=False, ground_friction=0.0)
    with pytest.raises(ValueError, match="friction = 0.3: the foot's shapes are frictionless"):
        frictionless.add_plate((0.0, 1.0), 0.0, friction=0.3)


# ------------------------------------------------------------ contact method
@pytest.mark.parametrize("name", TESTS)
def test_plate_force_equals_the_target_within_1_percent_at_every_point(contact, name):
    r = contact[name]
    assert len(r.force_N) == 11 and r.force_N[0] == 0.0
    for force, target in zip(r.force_N[1:], r.target_force_N[1:]):
        assert force == pytest.approx(target, rel=0.01)
    assert r.target_force_N[-1] == BENCH_TESTS[name].max_force_N    # §3.2.1: 800 N at 10°, 400 N at 20°
    assert np.all(np.diff(r.deflection_m) > 0)


def test_toe20_contact_is_a_vertical_force_through_the_toe_cap_centre(contact, geometry):
    """Frictionless single contact on the toe's end cap: the plate force is vertical
    and passes through the cap centre, so the static solver with that load at the
    cap centre must give the plate travel (cap bottom height) and the contact x."""
    r = contact["toe20"]
    seg = geometry.segment("sr16")
    radius = seg.thickness_m / 2
    angle = BENCH_TESTS["toe20"].pylon_angle_rad
    axis = load_axis_design(angle)
    ankle = np.array(geometry.design.base.ankle_m)
    c, s = math.cos(angle), math.sin(angle)
    rot = np.array([[c, -s], [s, c]])
    bottom0 = min((rot @ (n - ankle))[1] - sg.thickness_m / 2 for sg in geometry.segments for n in (sg.a, sg.b))
    for force, deflection, x in zip(r.force_N[1:], r.deflection_m[1:], r.contact_x_m[1:]):
        sol = solve_static(geometry, [("sr16", tuple(seg.b), tuple(force * axis))], load_steps=2)
        centre = rot @ (sol.point(seg.body, seg.b) - ankle)       # machine frame, from the ankle
        assert deflection == pytest.approx(centre[1] - radius - bottom0, rel=2e-3)
        assert x == pytest.approx(centre[0], abs=5e-5)


@pytest.mark.parametrize("name", ["heel10", "toe10"])
def test_at_10_degrees_the_contact_walks_toward_the_ankle_and_the_curve_stiffens(contact, fixed, name):
    r, f = contact[name], fixed[name]
    # the sole rolls onto the plate: the centre of pressure moves > 10 mm toward the ankle
    assert abs(r.contact_x_m[-1]) < abs(r.contact_x_m[0]) - 0.010
    # so the lever arm shrinks and the tangent stiffness at 90 % is > 2x that at 20 %
    assert r.tangent_stiffness_ratio > 2.0
    # the fixed point cannot do this: its lever arm grows, its curve stays near-linear
    assert abs(f.contact_x_m[-1]) > abs(f.contact_x_m[0])
    assert 0.9 < f.tangent_stiffness_ratio < 1.2
    assert r.secant_stiffness_N_per_m > 1.5 * f.secant_stiffness_N_per_m


def test_heel20_without_lamina_contact_flattens_onto_the_plate(contact, fixed):
    # no keel-heel contact (the default): the free heel lamina bends until more of its
    # sole meets the plate, so the contact moves toward the ankle and the curve stiffens,
    # while the fixed point's curve softens
    r, f = contact["heel20"], fixed["heel20"]
    assert abs(r.contact_x_m[-1]) < abs(r.contact_x_m[0])
    assert r.tangent_stiffness_ratio > 1.2 and f.tangent_stiffness_ratio < 0.95


@pytest.mark.parametrize("name", ["toe20"])
def test_at_20_degrees_only_the_tip_touches_and_contact_matches_the_fixed_point(contact, fixed, name):
    r, f = contact[name], fixed[name]
    # the loaded tip moves with the lamina's bending, the lever arm with it: both curves soften
    assert r.tangent_stiffness_ratio < 0.95 and f.tangent_stiffness_ratio < 0.95
    # the contact stays on the tip's end cap, a few mm from the thesis' fixed point
    forces = np.array(f.force_N[1:])
    at = np.interp(forces, r.force_N, r.deflection_m)
    assert np.allclose(at, f.deflection_m[1:], rtol=0.02)
    assert np.allclose(r.contact_x_m, f.contact_x_m, atol=1e-3)


# -------------------------------------------------------- fixed-point method
@pytest.mark.parametrize("name", ["toe10", "toe20"])
def test_fixed_point_in_pymunk_equals_the_static_solver_for_toe_tests(fixed, geometry, name):
    r = fixed[name]
    ref = static_fixed_point_deflection(geometry, name, r.force_N)
    assert np.allclose(r.deflection_m[1:], ref[1:], rtol=5e-4)


@pytest.mark.parametrize("name", ["heel20", "heel10"])
def test_heel_fixed_point_equals_the_static_solver_only_without_lamina_contact(fixed, geometry, name):
    # default (the thesis' Single model): no keel-heel contact, as the static solver
    r = fixed[name]
    ref = static_fixed_point_deflection(geometry, name, r.force_N)
    assert np.allclose(r.deflection_m[1:], ref[1:], rtol=5e-4)
    # with lamina contact the heel lamina bears on the keel above it: > 20 % stiffer
    touching = run_quasistatic(name, method="fixed-point", points=3, lamina_contact=True)
    assert touching.deflection_m[-1] < 0.8 * ref[-1]
    # the static solver has no contact: it refuses a foot with lamina contact
    with pytest.raises(ValueError, match="lamina contact"):
        static_fixed_point_deflection(build_geometry(dataclasses.replace(
            load_design("variflex"), lamina_contact=True)), name, r.force_N)


def test_fixed_point_curve_is_linear_in_the_small_load_limit(fixed):
    small = run_quasistatic("heel20", method="fixed-point", max_force_N=4.0, points=5)   # 1 % of 400 N
    assert small.tangent_stiffness_ratio == pytest.approx(1.0, abs=0.01)
    # at the thesis load the lever arm has changed: > 5 % geometric softening
    assert fixed["heel20"].tangent_stiffness_ratio < 0.95


def test_fixed_point_is_the_lowest_surface_point_of_the_tilted_foot(geometry):
    seg, point = fixed_point(geometry, "heel20")
    assert seg == "sr25"                                           # the heel end
    angle = BENCH_TESTS["heel20"].pylon_angle_rad
    c, s = math.cos(angle), math.sin(angle)
    height = lambda p: s * p[0] + c * p[1]                         # machine y, up to a constant
    lowest = min(height(n) - sg.thickness_m / 2 for sg in geometry.segments for n in (sg.a, sg.b))
    assert height(point) == pytest.approx(lowest, abs=1e-12)
    assert fixed_point(geometry, "toe20")[0] == "sr16"             # the toe end


# ------------------------------------------------------ loading and options
def test_displacement_loading_reaches_the_force_of_the_force_controlled_curve(contact):
    r = contact["toe20"]
    d = run_quasistatic("toe20", loading="displacement", max_travel_m=r.deflection_m[-1], points=2)
    assert d.max_force_N == pytest.approx(r.force_N[-1], rel=0.01)
    assert d.deflection_m[-1] == pytest.approx(r.deflection_m[-1], rel=1e-12)


def test_the_foot_weight_barely_changes_a_tared_curve(contact):
    g = run_quasistatic("toe20", points=2, gravity=True)
    assert g.deflection_m[-1] == pytest.approx(contact["toe20"].deflection_m[-1], rel=0.005)


def test_explicit_target_forces():
    r = run_quasistatic("toe20", method="fixed-point", forces_N=[50.0, 120.0, 130.0])
    assert r.force_N == [0.0, 50.0, 120.0, 130.0] and r.max_force_N == 130.0


def test_tangent_stiffness_is_the_chord_derivative_of_the_curve():
    a, b = 1e-4, 2e-8                      # δ = a·F + b·F²: dδ/dF at the chord midpoint is exact
    force = np.linspace(0.0, 400.0, 41)
    deflection = a * force + b * force**2
    for at in (80.0, 360.0):
        assert tangent_stiffness(force, deflection, at, 40.0) == pytest.approx(1.0 / (a + 2 * b * at), rel=1e-9)
    assert tangent_stiffness(force, 3e-5 * force, 200.0, 40.0) == pytest.approx(1 / 3e-5, rel=1e-12)
    with pytest.raises(ValueError, match="at_force_N = 500.0: outside"):
        tangent_stiffness(force, deflection, 500.0, 40.0)
    with pytest.raises(ValueError, match="force_N: must be strictly increasing"):
        tangent_stiffness(force[::-1], deflection, 100.0, 40.0)
    with pytest.raises(ValueError, match="NaN"):
        tangent_stiffness([0.0, 1.0, float("nan")], [0.0, 1.0, 2.0], 0.5, 0.1)


@pytest.mark.parametrize("kwargs, match", [
    (dict(test="heel30"), r"test = 'heel30': unknown; allowed: heel20, heel10, toe10, toe20"),
    (dict(test="toe20", method="plate"), r"method = 'plate': unknown; allowed: contact, fixed-point"),
    (dict(test="toe20", loading="speed"), r"loading = 'speed': unknown"),
    (dict(test="toe20", max_force_N=float("nan")), r"max_force_N = nan: expected a finite number"),
    (dict(test="toe20", max_force_N=-10.0), r"max_force_N = -10.0: must be > 0"),
    (dict(test="toe20", points=1), r"points = 1: must be an integer >= 2"),
    (dict(test="toe20", forces_N=[100.0, 50.0]), r"forces_N = \[100.0, 50.0\]: must be strictly increasing"),
    (dict(test="toe20", forces_N=[100.0], max_force_N=100.0), r"forces_N and max_force_N: give one"),
    (dict(test="toe20", loading="displacement"), r"max_travel_m: required"),
    (dict(test="toe20", loading="displacement", max_travel_m=-0.01), r"max_travel_m = -0.01: must be > 0"),
    (dict(test="toe20", method="fixed-point", loading="displacement", max_travel_m=0.01),
     r"needs method = 'contact'"),
    (dict(test="toe20", method="fixed-point", friction=0.3), r"friction = 0.3: only the contact method"),
    (dict(test="toe20", friction=float("nan")), r"friction = nan"),
    (dict(test="toe20", drag_rate_per_s=800.0), r"drag_rate_per_s = 800.0: must be <= 700"),
    (dict(test="toe20", force_tolerance=0.2), r"force_tolerance = 0.2: must be < 0.1"),
    (dict(test="toe20", design="beam"), r"design 'beam': the bench tests need a pylon base"),
    (dict(test="toe20", stiffness_scale={"toe": 2.0}), r"group 'toe' is unknown"),
    (dict(test="toe20", exact_targets="yes"), r"exact_targets = 'yes': expected True or False"),
    (dict(test="toe20", pivot_correction_s=1e-3), r"pivot_correction_s = 0.001: must be at least 0.0014 s"),
    (dict(test="toe20", pivot_correction_s=float("nan")), r"pivot_correction_s = nan"),
    (dict(test="toe20", loading="displacement", max_travel_m=0.01, exact_targets=True),
     r"exact_targets: only with loading = 'force'"),
])
def test_bad_options_are_refused_with_the_field_and_what_is_allowed(kwargs, match):
    test = kwargs.pop("test")
    with pytest.raises(ValueError, match=match):
        run_quasistatic(test, **kwargs)


def test_the_pivot_correction_moves_no_bench_equilibrium():
    """heel20 at ``fast``, 3 points: the default foot with Chipmunk's own pivot correction
    (``pivot_correction_s=None``, the preset's 10 iterations) and with its own 1.5 ms (5) rests
    at the same deflections to within the friction band's tens of µm, and stays on its
    pivots either way."""
    ours = run_quasistatic("heel20", fidelity="fast", points=3)
    chipmunks = run_quasistatic("heel20", fidelity="fast", points=3, pivot_correction_s=None)
    a, b = np.asarray(ours.deflection_m), np.asarray(chipmunks.deflection_m)
    assert a.shape == b.shape and a[-1] > 0.005
    assert np.max(np.abs(a - b)) < 1e-4, (a, b)


# ------------------------------------------------------------------ outputs
def test_result_serialises_to_json_with_units_in_the_names(contact):
    d = contact["heel20"].to_dict()
    text = json.dumps(d, allow_nan=False)
    assert json.loads(text)["name"] == "heel20"
    for key in ("tilt_deg", "max_force_N", "force_N", "deflection_m", "contact_x_m",
                "secant_stiffness_N_per_m", "tangent_stiffness_ratio", "method", "wall_time_s"):
        assert key in d
    assert d["tilt_deg"] == 20.0 and d["pylon_angle_deg"] == pytest.approx(20.0)
    assert d["secant_stiffness_N_per_m"] == pytest.approx(d["force_N"][-1] / d["deflection_m"][-1])


def _args(argv):
    p = argparse.ArgumentParser()
    command.add_arguments(p)
    return p.parse_args(argv)


def test_command_writes_json_plot_and_a_curves_csv(tmp_path, capsys):
    out = tmp_path / "qs.json"
    args = _args(["--test", "toe20", "--method", "fixed-point", "--points", "3", "--json", str(out),
                  "--plot", str(tmp_path / "qs.png"), "--csv", str(tmp_path / "qs.csv")])
    assert command.run(args) == 0
    data = json.loads(out.read_text())
    (test,) = data["tests"]
    assert test["name"] == "toe20" and test["method"] == "fixed-point" and len(test["force_N"]) == 4
    assert (tmp_path / "qs.png").stat().st_size > 10_000
    (curve,) = load_curves(tmp_path / "qs.csv")
    assert curve.test == "toe20" and np.allclose(curve.deflection_m, test["deflection_m"])
    assert "toe20" in capsys.readouterr().out


def test_command_refuses_missing_output_folders_before_running(tmp_path):
    with pytest.raises(ValueError, match="--plot .*: folder .* does not exist"):
        command.run(_args(["--test", "toe20", "--plot", str(tmp_path / "no" / "x.png")]))
    with pytest.raises(ValueError, match="--csv: the curves CSV holds one curve per test"):
        command.run(_args(["--method", "both", "--csv", str(tmp_path / "c.csv")]))


# --------------------------------------------------------------- settling
def test_toe10_fast_at_four_points_is_recorded_from_the_command_line(tmp_path, capsys):
    """The press that held a steady 7e-4 m/s contact vibration (no settling time removed it)
    no longer stops the test: the CLI exits 0 and every point carries the speed it reached."""
    from footenv.cli import main
    out = tmp_path / "toe10.json"
    assert main(["quasistatic", "--test", "toe10", "--fidelity", "fast", "--points", "4", "--quiet",
                 "--json", str(out)]) == 0
    r = json.loads(out.read_text())["tests"][0]
    assert len(r["rest_speed_reached_m_s"]) == len(r["force_N"]) == 5
    limit = 1e-2
    assert all(0.0 <= s <= limit for s in r["rest_speed_reached_m_s"])
    assert all(r["rest_speed_reached_m_s"][i] >= r["rest_speed_m_s"] for i in r["unsettled_points"])


def test_a_point_not_at_rest_is_reported_with_the_speed_it_reached_or_refused_above_the_limit():
    """A settling time (40 ms) too short for the tapered drag to bring the foot to rest:
    every loaded point is recorded with its speed above the rest speed, and listed; with a
    limit below those speeds the test stops instead."""
    from footenv.protocols.quasistatic import QuasiStaticError
    r = run_quasistatic("heel20", method="fixed-point", fidelity="fast", points=2, settle_time_s=0.04)
    assert r.unsettled_points == [1, 2]
    assert all(r.rest_speed_reached_m_s[i] > r.rest_speed_m_s for i in r.unsettled_points)
    with pytest.raises(QuasiStaticError, match="did not come to rest.*rest_speed_limit_m_s"):
        run_quasistatic("heel20", method="fixed-point", fidelity="fast", points=2, settle_time_s=0.04,
                        rest_speed_limit_m_s=1e-4)
    with pytest.raises(ValueError, match="rest_speed_limit_m_s"):
        run_quasistatic("heel20", method="fixed-point", fidelity="fast", points=2, rest_speed_limit_m_s=1e-5)
