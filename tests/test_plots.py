"""Figures follow biomechanics conventions: % stance, GRF in % BW, COP from the heel,
round roll-over circles, the SYNTHETIC label and a title naming design and E."""

from __future__ import annotations

import numpy as np
import pytest

from footenv.plots import SYNTHETIC_LABEL, animate_replay, replay_figure, ros_figure
from footenv.protocols.replay import ReplayResult, RosPoint

BW = 784.8
HEEL_X, TOE_X = -0.075, 0.19


def fake_replay(synthetic=True, n=50) -> ReplayResult:
    """A replay-shaped result with known curves (drawing only, no physics)."""
    t = np.linspace(0.0123, 1.23, n)
    s = t / t[-1]
    r = ReplayResult("contact", "variflex", 55e9, 0.01, BW, synthetic, "test", 0.01, 7e-6)
    r.time_s = t.tolist()
    r.applied_vertical_N = (-0.8 * BW * np.sin(np.pi * s)).tolist()
    r.applied_horizontal_N = [0.0] * n
    r.grf_vertical_N = (0.8 * BW * np.sin(np.pi * s)).tolist()
    r.grf_horizontal_N = [0.0] * n
    cop = HEEL_X + s * (TOE_X - HEEL_X)
    r.cop_m = cop.tolist()
    r.cop_reference_m = cop.tolist()
    r.cop_foot_m = cop.tolist()
    r.deflection_m = {k: (0.001 * s).tolist() for k in ("back", "mid", "front")}
    angles = np.linspace(-0.5, 0.5, 20)
    r.ros = {"radius_m": 0.3, "center_m": [0.05, 0.2], "rms_residual_m": 0.0,
             "points_m": [[0.05 + 0.3 * np.sin(a), 0.2 - 0.3 * np.cos(a)] for a in angles],
             "time_s": r.time_s[5:45]}
    r.metrics = {"foot_heel_x_m": HEEL_X, "foot_toe_x_m": TOE_X}
    r.poses_m = [[[[x, 0.01], [x + 0.02, 0.01]] for x in np.linspace(HEEL_X, TOE_X, 5)]] * n
    return r


def _texts(fig):
    return [t.get_text() for t in fig.texts] + [fig._suptitle.get_text() if fig._suptitle else ""]


@pytest.mark.parametrize("synthetic", [True, False])
def test_replay_figure_conventions(synthetic):
    fig = replay_figure(fake_replay(synthetic))
    grf, cop, deflection, ros = fig.axes[:4]
    for ax in (grf, cop, deflection):
        assert ax.get_xlabel() == "stance [%]" and ax.get_xlim() == (0, 100)
    assert "% body weight" in grf.get_ylabel()
    peak = max(line.get_ydata().max() for line in grf.get_lines() if line.get_label() == "GRF vertical")
    assert peak == pytest.approx(80.0, rel=1e-3)               # 0.8 BW drawn as 80 %
    assert "0 % = heel end" in cop.get_ylabel()
    sim = next(line for line in cop.get_lines() if line.get_label() == "simulated")
    assert sim.get_ydata()[0] == pytest.approx(1.0)      # s = 0.01 of the way from the heel
    assert sim.get_ydata()[-1] == pytest.approx(100.0)                                # toe at 100 %
    assert ros.get_aspect() == 1.0                              # equal aspect: circles are round
    assert any(p.get_label() == "ROS fit window" for p in grf.patches)
    assert (SYNTHETIC_LABEL in _texts(fig)) == synthetic
    title = _texts(fig)[-1]
    assert "variflex" in title and "E = 55 GPa" in title


def test_ros_figure_is_round_and_names_design_and_moduli():
    points = [RosPoint(e, 0.3, [0.05, 0.2], 0.0, [[0.05, -0.1], [0.1, -0.09], [0.0, -0.09]], 1.0)
              for e in (55e9, 75e9)]
    fig = ros_figure(points, design="lowprofile")
    ax = fig.axes[0]
    assert ax.get_aspect() == 1.0
    assert "lowprofile" in ax.get_title() and "E = 55, 75 GPa" in ax.get_title()
    assert SYNTHETIC_LABEL in _texts(fig)


def test_gif_is_written_with_one_frame_per_step_group(tmp_path):
    from PIL import Image
    path = animate_replay(fake_replay(n=12), tmp_path / "r.gif")
    with Image.open(path) as im:
        assert im.n_frames == 12 and im.size == (640, 440)


def test_titles_name_the_fidelity_preset_when_the_result_has_one():
    result = fake_replay()
    result.fidelity = "fast"
    assert "fidelity fast" in _texts(replay_figure(result))[-1]

    class Preset:
        name = "thesis"
    result.fidelity = Preset()
    assert "fidelity thesis" in _texts(replay_figure(result))[-1]


def _ros_axes(fig):
    return next(ax for ax in fig.axes if ax.get_title().startswith("roll-over")
                or ax.get_title().startswith("Roll-over"))


@pytest.mark.parametrize("which", ["replay", "ros"])
def test_roll_over_legend_sits_off_the_data_and_the_panel_is_not_a_strip(which):
    """The legend's box lies wholly below the axes (it cannot hide a point), the panel is at
    equal aspect, and it is at least a third as tall as it is wide."""
    points = [RosPoint(e, 0.3, [0.05, 0.2], 0.0, [[0.05, -0.1], [0.1, -0.09], [0.0, -0.09]], 1.0)
              for e in (55e9, 75e9)]
    fig = replay_figure(fake_replay()) if which == "replay" else ros_figure(points, design="variflex")
    fig.canvas.draw()
    ax = _ros_axes(fig)
    box, legend = ax.get_window_extent(), ax.get_legend().get_window_extent()
    assert legend.y1 <= box.y0, f"legend top {legend.y1:.0f} px is above the axes' bottom {box.y0:.0f} px"
    assert ax.get_aspect() == 1.0
    assert box.height >= box.width / 3
    other = [a.get_window_extent() for a in fig.axes if a is not ax]
    assert all(box.width >= 0.9 * o.width for o in other)       # as wide as the other panels


def test_gif_and_environment_draw_the_grf_arrow_at_one_scale():
    """One constant, metres per body weight, for both pictures of the GRF."""
    from footenv.analysis import plots
    from footenv.envs import render
    assert render.GRF_ARROW_M_PER_BW is plots.GRF_ARROW_M_PER_BW
    assert "arrow_mm_per_bw = 120" not in open(plots.__file__, encoding="utf-8").read()


def test_a_one_test_quasistatic_figure_keeps_its_whole_title(tmp_path):
    """The suptitle fits inside a one-column figure (it was cut at both sides)."""
    from types import SimpleNamespace
    from footenv.commands import quasistatic
    import matplotlib.pyplot as plt
    r = SimpleNamespace(name="heel20", method="fixed-point", tangent_stiffness_ratio=0.9, deflection_m=[0, 0.01],
                        force_N=[0, 400], contact_x_m=[-0.02, -0.03], tilt_deg=20, touch="heel",
                        design="a-long-design-name-k12h9", young_modulus_Pa=55e9, fidelity="standard",
                        unloading_force_N=[400, 0], unloading_deflection_m=[0.0102, 0.0002], hysteresis_percent=3.0,
                        hysteresis=0.1)
    figures = []
    original = plt.close
    plt.close = lambda fig=None: figures.append(fig)
    try:
        quasistatic.plot_curves(tmp_path / "q.png", [r])
    finally:
        plt.close = original
    fig = figures[-1]
    renderer = fig.canvas.get_renderer()
    title = fig._suptitle.get_window_extent(renderer)
    assert title.x0 >= 0 and title.x1 <= fig.bbox.width
    assert "a-long-design-name-k12h9" in fig._suptitle.get_text()
    original(fig)


def test_the_highpass_figure_refuses_a_non_boolean_subtract_load(tmp_path):
    from footenv.plots import plot_grf_highpass
    with pytest.raises(ValueError, match="subtract_load"):
        plot_grf_highpass([fake_replay()], ["a"], tmp_path / "f.png", subtract_load="no")
