"""Tests for footenv.analysis.rollover (shank-frame transform and Pratt circle fit)."""

import numpy as np
import pytest

from footenv.analysis.rollover import (
    CircleFit,
    hansen_transform,
    pratt_circle_fit,
    rollover_shape,
)


def _arc(center, radius, start_rad, stop_rad, n):
    angles = np.linspace(start_rad, stop_rad, n)
    return center[0] + radius * np.cos(angles), center[1] + radius * np.sin(angles)


def _rolling_rocker(radius_m, ankle_below_center_m, theta_rad, x0_m=0.1):
    """A rigid circular rocker rolling without slip on the ground y = 0.

    The rocker centre lies on the shank axis; the shank is rigidly attached, so
    the rocker turns with the pylon angle theta. Rolling from theta = 0 to theta
    moves the centre by -R*theta along x (clockwise rotation rolls forward).
    Returns lab-frame COP (the contact point) and ankle positions.
    """
    center_x = x0_m - radius_m * theta_rad
    center_y = np.full_like(theta_rad, radius_m)
    # The ankle sits on the shank axis, below the centre: axis direction (-sin, cos).
    ankle_x = center_x + ankle_below_center_m * np.sin(theta_rad)
    ankle_y = center_y - ankle_below_center_m * np.cos(theta_rad)
    cop_x = center_x
    cop_y = np.zeros_like(theta_rad)
    return cop_x, cop_y, ankle_x, ankle_y


# ---------------------------------------------------------------- circle fit


def test_full_circle_is_recovered_exactly():
    x, y = _arc((0.3, -0.2), 0.46, 0.0, 2 * np.pi, 73)
    fit = pratt_circle_fit(x[:-1], y[:-1])
    assert fit.radius_m == pytest.approx(0.46, rel=1e-12)
    assert fit.center_x_m == pytest.approx(0.3, abs=1e-12)
    assert fit.center_y_m == pytest.approx(-0.2, abs=1e-12)
    assert fit.rms_residual_m < 1e-12


def test_short_arc_is_recovered():
    # 40 degrees of a 46 cm circle far from the origin: the typical ROS case.
    x, y = _arc((1.5, 0.9), 0.46, np.radians(250), np.radians(290), 30)
    fit = pratt_circle_fit(x, y)
    assert fit.radius_m == pytest.approx(0.46, rel=1e-9)
    assert fit.center_x_m == pytest.approx(1.5, abs=1e-9)
    assert fit.center_y_m == pytest.approx(0.9, abs=1e-9)


def test_noisy_arc_radius_within_a_few_percent():
    rng = np.random.default_rng(12345)
    x, y = _arc((0.0, 0.38), 0.46, np.radians(245), np.radians(295), 200)
    noise_m = 0.001
    x = x + rng.normal(0.0, noise_m, x.size)
    y = y + rng.normal(0.0, noise_m, y.size)
    fit = pratt_circle_fit(x, y)
    assert fit.radius_m == pytest.approx(0.46, rel=0.03)
    assert fit.rms_residual_m == pytest.approx(noise_m, rel=0.3)


def test_fit_is_invariant_to_units_scale():
    x, y = _arc((2.0, 1.0), 0.46, 0.2, 1.2, 25)
    fit_m = pratt_circle_fit(x, y)
    fit_mm = pratt_circle_fit(x * 1000.0, y * 1000.0)
    assert fit_mm.radius_m == pytest.approx(fit_m.radius_m * 1000.0, rel=1e-10)


def test_circle_fit_to_dict():
    fit = CircleFit(center_x_m=0.1, center_y_m=-0.2, radius_m=0.46, rms_residual_m=0.003)
    assert fit.to_dict() == {"radius_m": 0.46, "center_m": [0.1, -0.2], "rms_residual_m": 0.003}


@pytest.mark.parametrize(
    "x, y, message",
    [
        ([0.0, 1.0], [0.0, 1.0], "at least 3 points"),
        ([0.0, 1.0, 2.0], [0.0, 1.0], "same length"),
        ([0.0, np.nan, 2.0], [0.0, 1.0, 0.0], "x must be finite; index 1"),
        ([0.0, 1.0, 2.0], [0.0, np.inf, 0.0], "y must be finite; index 1"),
        ([0.0, 1.0, 2.0, 3.0], [1.0, 2.0, 3.0, 4.0], "collinear"),
        ([0.5, 0.5, 0.5], [0.2, 0.2, 0.2], "coincide"),
        (["a", "b", "c"], [0.0, 1.0, 2.0], "x must be numeric"),
    ],
)
def test_circle_fit_rejects_bad_input(x, y, message):
    with pytest.raises(ValueError, match=message):
        pratt_circle_fit(x, y)


# ---------------------------------------------------------------- transform


def test_transform_with_vertical_pylon_is_a_translation():
    ros_x, ros_y = hansen_transform([0.15, -0.05], [0.0, 0.0], 0.05, 0.08, 0.0)
    np.testing.assert_allclose(ros_x, [0.10, -0.10])
    np.testing.assert_allclose(ros_y, [-0.08, -0.08])


def test_transform_sign_convention_foot_ahead():
    # Pylon tilted foot-ahead (+theta, knee behind the ankle): below the ankle the
    # pylon axis leans forward, so a COP straight below the ankle lies *behind*
    # the axis in the shank frame, as a heel contact should.
    ros_x, ros_y = hansen_transform(0.0, 0.0, 0.0, 0.1, 0.3)
    assert ros_x[0] == pytest.approx(-0.1 * np.sin(0.3))
    assert ros_x[0] < 0
    assert ros_y[0] == pytest.approx(-0.1 * np.cos(0.3))
    # Foot behind (-theta): the same point is in front of the axis.
    ros_x, _ = hansen_transform(0.0, 0.0, 0.0, 0.1, -0.3)
    assert ros_x[0] > 0


def test_transform_preserves_distance_to_ankle():
    rng = np.random.default_rng(7)
    cop_x, cop_y = rng.uniform(-0.1, 0.2, 50), rng.uniform(-0.01, 0.01, 50)
    ankle_x, ankle_y = rng.uniform(0.0, 0.1, 50), rng.uniform(0.07, 0.09, 50)
    theta = rng.uniform(-0.4, 0.4, 50)
    ros_x, ros_y = hansen_transform(cop_x, cop_y, ankle_x, ankle_y, theta)
    np.testing.assert_allclose(np.hypot(ros_x, ros_y), np.hypot(cop_x - ankle_x, cop_y - ankle_y))


def test_transform_matches_hansen_formula_with_hansen_definitions():
    rng = np.random.default_rng(3)
    cop_x, cop_y = rng.uniform(-0.1, 0.2, 40), np.zeros(40)
    ankle_x, ankle_y = rng.uniform(0.0, 0.1, 40), rng.uniform(0.07, 0.09, 40)
    theta = rng.uniform(-0.4, 0.4, 40)
    d = np.hypot(cop_x - ankle_x, cop_y - ankle_y)
    alpha_h = np.arctan2(cop_x - ankle_x, ankle_y - cop_y)
    beta = np.pi / 2 - (-theta) - alpha_h
    ros_x, ros_y = hansen_transform(cop_x, cop_y, ankle_x, ankle_y, theta)
    np.testing.assert_allclose(ros_x, d * np.cos(beta), atol=1e-15)
    np.testing.assert_allclose(ros_y, -d * np.sin(beta), atol=1e-15)
    # The literal formula (alpha from atan(dx/dy), theta as here) is the x-mirror.
    alpha_literal = np.arctan((cop_x - ankle_x) / (cop_y - ankle_y))
    beta_literal = np.pi / 2 - theta - alpha_literal
    np.testing.assert_allclose(-ros_x, d * np.cos(beta_literal), atol=1e-15)
    np.testing.assert_allclose(ros_y, -d * np.sin(beta_literal), atol=1e-15)


def test_rolling_rocker_gives_its_radius_in_the_shank_frame():
    radius_m, ankle_below_center_m = 0.46, 0.38
    theta = np.linspace(0.35, -0.35, 60)  # heel strike (foot ahead) to toe-off
    cop_x, cop_y, ankle_x, ankle_y = _rolling_rocker(radius_m, ankle_below_center_m, theta)
    # The ankle really moves in the lab frame, and the COP progresses forward.
    assert np.ptp(ankle_x) > 0.05 and np.all(np.diff(cop_x) > 0)

    ros_x, ros_y, fit = rollover_shape(cop_x, cop_y, ankle_x, ankle_y, theta)
    assert fit.radius_m == pytest.approx(radius_m, rel=1e-6)
    # Rocker centre in the shank frame: on the pylon axis, above the ankle.
    assert fit.center_x_m == pytest.approx(0.0, abs=1e-9)
    assert fit.center_y_m == pytest.approx(ankle_below_center_m, abs=1e-9)
    # Heel-strike points lie behind the pylon axis, toe-off points in front.
    assert ros_x[0] < 0 < ros_x[-1]
    assert np.all(np.diff(ros_x) > 0)
    assert np.all(ros_y < 0)


def test_rolling_rocker_is_not_a_circle_without_the_shank_rotation():
    # Guard: ignoring the pylon angle gives a different (wrong) radius, so the
    # rocker test above really checks the rotation.
    theta = np.linspace(0.35, -0.35, 60)
    cop_x, cop_y, ankle_x, ankle_y = _rolling_rocker(0.46, 0.38, theta)
    _, _, fit = rollover_shape(cop_x, cop_y, ankle_x, ankle_y, 0.0)
    assert abs(fit.radius_m - 0.46) / 0.46 > 0.05


def test_rollover_shape_mask_selects_samples():
    theta = np.linspace(0.35, -0.35, 40)
    cop_x, cop_y, ankle_x, ankle_y = _rolling_rocker(0.3, 0.22, theta)
    cop_x = cop_x.copy()
    cop_x[:5] += 0.05  # corrupt samples that the mask drops
    mask = np.ones(40, dtype=bool)
    mask[:5] = False
    ros_x, ros_y, fit = rollover_shape(cop_x, cop_y, ankle_x, ankle_y, theta, mask=mask)
    assert ros_x.shape == ros_y.shape == (35,)
    assert fit.radius_m == pytest.approx(0.3, rel=1e-9)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"cop_x_m": [0.0, 0.1, 0.2]}, "same length"),
        ({"pylon_angle_rad": [0.1, np.nan, 0.0, 0.0]}, "pylon_angle_rad must be finite; index 1"),
        ({"ankle_y_m": [[0.1]]}, "ankle_y_m must be a scalar or a 1-D array"),
    ],
)
def test_transform_rejects_bad_input(kwargs, message):
    args = {
        "cop_x_m": [0.0, 0.1, 0.2, 0.3],
        "cop_y_m": 0.0,
        "ankle_x_m": 0.05,
        "ankle_y_m": 0.08,
        "pylon_angle_rad": [0.2, 0.1, 0.0, -0.1],
    }
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        hansen_transform(**args)


@pytest.mark.parametrize(
    "mask, message",
    [
        ([1, 1, 0, 1], "boolean"),
        (np.array([True, False]), r"shape \(4,\)"),
    ],
)
def test_rollover_shape_rejects_bad_mask(mask, message):
    theta = np.linspace(0.3, -0.3, 4)
    cop_x, cop_y, ankle_x, ankle_y = _rolling_rocker(0.3, 0.2, theta)
    with pytest.raises(ValueError, match=message):
        rollover_shape(cop_x, cop_y, ankle_x, ankle_y, theta, mask=mask)


def test_pratt_fit_matches_constrained_least_squares_on_noisy_data():
    # Independent reference: Pratt's fit is the eigenvector of the moment matrix
    # M = Z^T Z / n with the smallest non-negative generalised eigenvalue for the
    # constraint B^2 + C^2 - 4AD = 1 (circle A(x^2+y^2) + Bx + Cy + D = 0).
    scipy_linalg = pytest.importorskip("scipy.linalg")
    rng = np.random.default_rng(2024)
    angles = np.linspace(np.radians(245), np.radians(295), 30)
    x = 0.2 + 0.46 * np.cos(angles) + rng.normal(0.0, 0.01, angles.size)
    y = 0.4 + 0.46 * np.sin(angles) + rng.normal(0.0, 0.01, angles.size)
    design = np.column_stack([x * x + y * y, x, y, np.ones_like(x)])
    moments = design.T @ design / x.size
    constraint = np.array(
        [[0, 0, 0, -2], [0, 1, 0, 0], [0, 0, 1, 0], [-2, 0, 0, 0]], dtype=float
    )
    eigenvalues, vectors = scipy_linalg.eig(moments, constraint)
    eigenvalues = eigenvalues.real
    candidates = [i for i in range(4) if np.isfinite(eigenvalues[i]) and eigenvalues[i] >= 0]
    a, b, c, d = vectors[:, min(candidates, key=lambda i: eigenvalues[i])].real
    expected_radius = np.sqrt(b * b + c * c - 4 * a * d) / (2 * abs(a))

    fit = pratt_circle_fit(x, y)
    assert fit.radius_m == pytest.approx(expected_radius, rel=1e-9)
    assert fit.center_x_m == pytest.approx(-b / (2 * a), abs=1e-9)
    assert fit.center_y_m == pytest.approx(-c / (2 * a), abs=1e-9)


# ----------------------------------------------- the stated method (window)
from footenv.analysis.rollover import rollover_by_window, rollover_window  # noqa: E402


def test_window_drops_the_stationary_heel_and_toe_runs_and_the_unloaded_ends():
    t = np.linspace(0.0, 1.0, 101)
    load = np.where((t > 0.1) & (t < 0.9), 0.8, 0.05)               # loaded 0.11 .. 0.89 s
    cop = np.clip((t - 0.3) / 0.4, 0.0, 1.0) * 0.25 - 0.05          # heel still until 0.3 s, toe still after 0.7 s
    w = rollover_window(t, cop, load, foot_length_m=0.25)
    assert w.progression_tolerance_m == pytest.approx(0.005)          # 2 % of the foot length
    # the window starts at the last heel sample within 5 mm of the start, ends at the first toe sample
    assert w.start_time_s == pytest.approx(0.30, abs=0.011) and w.end_time_s == pytest.approx(0.70, abs=0.011)
    assert w.dropped_heel_points > 15 and w.dropped_toe_points > 15
    assert np.all(load[w.start:w.end + 1] > 0.2)
    with pytest.raises(ValueError, match="loaded samples"):
        rollover_window(t, cop, np.zeros_like(t), foot_length_m=0.25)


def test_rocker_on_the_ground_arc_and_window_from_its_rolling():
    """A wheel of radius R rolling on the ground with the shank fixed to it: the window
    drops at most the first and last sample (within 5 mm of the ends), the fit returns R,
    the centre at the ankle, and the arc R·Δθ over the window."""
    radius = 0.4
    theta = np.linspace(0.3, -0.3, 61)
    t = np.linspace(0.0, 0.6, 61)
    ankle_x, ankle_y = -radius * theta, np.full_like(theta, radius)     # no slip: centre at the ankle
    cop_x = ankle_x.copy()
    w = rollover_window(t, cop_x, np.ones_like(t), foot_length_m=0.25)
    assert w.start <= 1 and w.end >= 59
    shape = rollover_by_window(w, cop_x, 0.0, ankle_x, ankle_y, theta)
    assert shape.fit.radius_m == pytest.approx(radius, rel=1e-9)
    assert shape.fit.center_x_m == pytest.approx(0.0, abs=1e-9)
    assert shape.arc_length_m == pytest.approx(radius * abs(theta[w.end] - theta[w.start]), rel=1e-9)
    d = shape.to_dict()
    assert {"radius_m", "center_m", "rms_residual_m", "arc_length_m", "window", "points_m"} <= set(d)


def rocker_design(radius_m: float, segments: int = 40, span_deg: float = 70.0, thickness_m: float = 0.01):
    """A rigid circular rocker: one lamina on an arc whose sole surface has radius ``radius_m``.

    Every segment but the first is rigid to its neighbour; the first joins the pylon by
    one joint, made stiff with a 1 TPa modulus (the model needs at least one joint); under
    a body-weight load it turns by about 0.2 mrad.
    """
    from footenv.design import design_from_dict
    mid = radius_m - thickness_m / 2                       # capsules of radius h/2 on the mid-line
    phis = np.radians(np.linspace(-span_deg / 2, span_deg / 2, segments + 1))
    poly = [[float(mid * np.sin(p)), float(radius_m - mid * np.cos(p))] for p in phis]
    names = [f"sr{i}" for i in range(1, segments + 1)]
    return design_from_dict({
        "name": "rocker", "description": "rigid circular rocker (test)",
        "material": {"young_modulus_Pa": 1e12, "density_kg_m3": 1800.0, "damping_Nms_per_rad": 0.01},
        "laminas": [{"name": "keel", "polyline_m": poly, "segments": segments, "width_m": 0.05,
                     "thickness_m": thickness_m}],
        "rigid_segments": names[1:], "sole_segments": names,
        "base": {"kind": "pylon", "axis_bottom_m": [0.0, 0.1], "axis_top_m": [0.0, 0.4], "mass_kg": 0.4,
                 "ankle_m": [0.0, 0.1], "load_point_m": [0.0, 0.4]},
        "markers": {"TibiaUpFront": {"on": "base", "position_m": [0.0, 0.35]},
                    "FootBack": {"on": "keel", "arc_fraction": 0.1},
                    "FootMid": {"on": "keel", "arc_fraction": 0.5},
                    "FootFront": {"on": "keel", "arc_fraction": 0.9}},
    })


@pytest.mark.parametrize("radius", [0.25, 0.45])
def test_rigid_rocker_rolled_in_contact_mode_returns_its_radius(radius):
    """Known answer: a rigid circular rocker replayed through the shipped stance in contact
    mode rolls on its arc, so the roll-over shape is that arc: radius within 2 %."""
    from footenv.protocols.replay import replay
    r = replay("contact", design=rocker_design(radius))
    assert r.ros["radius_m"] == pytest.approx(radius, rel=0.02)
    assert r.ros["rms_residual_m"] < 1e-3
    assert r.ros["window"]["points"] > 50


# ------------------------------------------------------- comparing runs
from footenv.analysis.rollover import refit_on_times, shared_window, window_sensitivity  # noqa: E402


def _window(start, end):
    return {"start_time_s": start, "end_time_s": end}


def test_shared_window_is_the_intersection_of_the_runs_windows():
    t = np.round(np.arange(0.0, 1.2, 0.01), 10)
    w = shared_window([_window(0.13, 1.10), _window(0.13, 1.09), _window(0.15, 1.08)], t)
    assert (w.start_time_s, w.end_time_s, w.points) == (0.15, 1.08, 94)
    assert "intersection" in w.rule
    with pytest.raises(ValueError, match="share 2 samples"):
        shared_window([_window(0.10, 0.20), _window(0.19, 0.40)], t)


def test_refit_on_a_sub_window_of_points_on_a_circle_gives_that_circle():
    """Points on a circle of radius 0.3 m: any sub-window fits R = 0.3 m, and the radius
    does not hang on the window's ends (sensitivity 0 within rounding)."""
    t = np.arange(40) * 0.01
    angle = np.linspace(-0.6, 0.6, t.size) - np.pi / 2
    points = np.column_stack([0.05 + 0.3 * np.cos(angle), 0.35 + 0.3 * np.sin(angle)])
    fit = refit_on_times(points, t, 0.10, 0.30)
    assert fit["points"] == 21
    assert fit["radius_m"] == pytest.approx(0.3, rel=1e-12)
    assert fit["center_m"] == pytest.approx([0.05, 0.35], abs=1e-12)
    assert fit["arc_length_m"] == pytest.approx(0.3 * 1.2 * 20 / 39, rel=1e-9)
    s = window_sensitivity(points, t, 0.10, 0.30)
    assert set(s["radius_m"]) == {"start_one_later", "start_one_earlier", "end_one_earlier", "end_one_later"}
    assert s["largest_change_percent"] < 1e-9


def test_the_radius_of_a_flattening_shape_hangs_on_its_window_end():
    """A shape that flattens towards the toe (a circle, then a straight run): one more end
    sample on the straight part raises the radius, and the sensitivity says so."""
    t = np.arange(30) * 0.01
    angle = np.linspace(-0.5, 0.3, 25) - np.pi / 2
    arc = np.column_stack([0.3 * np.cos(angle), 0.3 + 0.3 * np.sin(angle)])
    tangent = np.array([-np.sin(angle[-1]), np.cos(angle[-1])])
    flat = arc[-1] + np.outer(np.arange(1, 6) * 0.01, tangent)
    points = np.vstack([arc, flat])
    on_arc = refit_on_times(points, t, 0.0, 0.24)["radius_m"]
    longer = refit_on_times(points, t, 0.0, 0.29)["radius_m"]
    assert on_arc == pytest.approx(0.3, rel=1e-9) and longer > 1.02 * on_arc
    assert window_sensitivity(points, t, 0.0, 0.24)["largest_change_percent"] > 0.0
