"""Pictures of results (matplotlib, no display needed). Millimetres and degrees on axes."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _check_target(path, suffixes) -> Path:
    path = Path(path)
    if path.suffix.lower() not in suffixes:
        raise ValueError(f"{path}: expected a file ending in {' or '.join(suffixes)}")
    if not path.parent.is_dir() and str(path.parent):
        raise ValueError(f"{path}: folder {path.parent} does not exist")
    return path


SYNTHETIC_LABEL = "SYNTHETIC DATA - not measured"
# Length of the GRF arrow for a force of one body weight [m], in the replay's GIF and in the
# environment's frames alike (footenv.envs.render), so the two pictures compare.
GRF_ARROW_M_PER_BW = 0.15


def label_synthetic(fig, synthetic: bool = True) -> None:
    """Stamp a figure made from synthetic data, bottom right, where no axis label sits."""
    if synthetic:
        fig.text(0.985, 0.012, SYNTHETIC_LABEL, ha="right", va="bottom", fontsize=9, color="#b00020",
                 fontweight="bold", bbox=dict(boxstyle="round,pad=0.25", fc="#fff3f3", ec="#b00020", lw=0.8))


def run_title(what: str, design: str, young_modulus_Pa: float, fidelity: str | None = None) -> str:
    """'what, design, E = 55 GPa[, fidelity X]': every figure names what was simulated."""
    text = f"{what}: {design}, E = {young_modulus_Pa / 1e9:g} GPa"
    return text + (f", fidelity {fidelity_name(fidelity)}" if fidelity else "")


def fidelity_name(fidelity) -> str:
    """The preset's name, given the name or a preset object with a ``name``."""
    return str(getattr(fidelity, "name", fidelity))


def _percent_stance(result) -> np.ndarray:
    t = np.array(result.time_s, dtype=float)
    return 100.0 * t / t[-1]


def _cop_percent(result, x_m) -> np.ndarray:
    """x in the foot frame [m] as % of the sole length, 0 % at the heel end (the CSV's convention)."""
    heel, toe = result.metrics["foot_heel_x_m"], result.metrics["foot_toe_x_m"]
    x = np.array([np.nan if v is None else v for v in x_m], dtype=float)
    return 100.0 * (x - heel) / (toe - heel)


def _fit_window(ax, result, stance_pct) -> None:
    """Shade the part of stance whose samples the roll-over fit used."""
    times = (result.ros or {}).get("time_s")
    if times:
        duration = float(result.time_s[-1])
        ax.axvspan(100 * min(times) / duration, 100 * max(times) / duration, color="#999999", alpha=0.12,
                   lw=0, label="ROS fit window")


def plot_replay(result, path) -> Path:
    """GRF (% BW), COP (% foot, 0 = heel) and deflections against % stance; the ROS at equal aspect."""
    path = _check_target(path, (".png", ".pdf", ".svg"))
    fig = replay_figure(result)
    fig.savefig(path, dpi=110)
    _pyplot().close(fig)
    return path


def replay_figure(result):
    """The figure of :func:`plot_replay` (matplotlib Figure, not saved)."""
    plt = _pyplot()
    pct = _percent_stance(result)
    bw = result.body_weight_N
    fig, axes = plt.subplots(2, 2, figsize=(12, 10), gridspec_kw=dict(height_ratios=(1, 1.25)))
    fig.suptitle(run_title(f"Stance replay ({result.mode} mode)", result.design, result.young_modulus_Pa,
                           getattr(result, "fidelity", None))
                 + f"\nbody weight {bw:.0f} N, sole layer: "
                 + (getattr(result, "sole_layer", None) or {}).get("name", "none (bare foot)") + ", data: "
                 + ("SYNTHETIC reference stance" if result.synthetic_data else str(result.data_source)))
    ax = axes[0, 0]
    ax.plot(pct, -100 * np.array(result.applied_vertical_N) / bw, "k--", label="applied load, vertical")
    m = getattr(result, "metrics", {}) or {}
    smooth = (f" (above 30 Hz: RMS {m['grf_highpass_rms_percent_bw']:.2f}, peak "
              f"{m['grf_highpass_peak_percent_bw']:.2f} % BW)" if "grf_highpass_rms_percent_bw" in m else "")
    ax.plot(pct, 100 * np.array(result.grf_vertical_N) / bw, color="C0", label="GRF vertical" + smooth)
    ax.plot(pct, -100 * np.array(result.applied_horizontal_N) / bw, "k:", label="applied load, AP")
    ax.plot(pct, 100 * np.array(result.grf_horizontal_N) / bw, color="C1", label="GRF AP (+ forward)")
    ax.set_ylabel("force [% body weight]")
    ax = axes[0, 1]
    ax.plot(pct, _cop_percent(result, result.cop_reference_m), "k--", label="reference")
    ax.plot(pct, _cop_percent(result, result.cop_foot_m), color="C2", label="simulated")
    ax.set_ylabel("COP along the foot [% of sole length]\n0 % = heel end, 100 % = toe end")
    ax.set_ylim(-5, 105)
    ax = axes[1, 0]
    for key in ("back", "mid", "front"):
        ax.plot(pct, np.array(result.deflection_m[key]) * 1e3, label=f"Foot{key.capitalize()}")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_ylabel("marker deflection [mm]\n(distance to TibiaUpFront - unloaded)")
    for ax in (axes[0, 0], axes[0, 1], axes[1, 0]):
        _fit_window(ax, result, pct)
        ax.set_xlabel("stance [%]")
        ax.set_xlim(0, 100)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    _ros_panel(axes[1, 1], [(result.ros, "C0", None)])
    label_synthetic(fig, result.synthetic_data)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return fig


def _ros_label(ros: dict) -> str:
    """Radius, centre, arc, residual and window of a roll-over fit, for a legend."""
    cx, cy = np.array(ros["center_m"]) * 1e3
    text = (f"R = {ros['radius_m'] * 100:.1f} cm, centre ({cx:.0f}, {cy:.0f}) mm,\n"
            f"arc {ros.get('arc_length_m', 0.0) * 1e3:.0f} mm, RMS residual {ros.get('rms_residual_m', 0.0) * 1e3:.2f} mm")
    w = ros.get("window")
    if w:
        text += (f"; window {w['start_time_s']:.2f}-{w['end_time_s']:.2f} s, {w['points']} points\n"
                 f"(load > {w['load_threshold_bw']:g} BW, COP moved > {w['progression_tolerance_m'] * 1e3:.1f} mm "
                 f"from its heel and toe rests)")
    return text


def _ros_panel(ax, fits, margin_mm: float = 30.0) -> None:
    """Roll-over points and fitted circles in the shank frame, at equal aspect (circles stay round).

    ``fits``: [(ros dict, colour, label prefix)]; the points shown are those in the fit window.
    The view spans the points and the ankle (the frame's origin), so the shape is seen at its
    height under the ankle, not as a thin strip; the legend sits below the axes, off the data.
    """
    a = np.linspace(0, 2 * np.pi, 600)
    lo, hi = np.zeros(2), np.zeros(2)          # the ankle, the shank frame's origin, is in view
    for ros, colour, prefix in fits:
        if not ros:
            continue
        pts = np.array(ros["points_m"]) * 1e3
        cx, cy = np.array(ros["center_m"]) * 1e3
        r = ros["radius_m"] * 1e3
        ax.plot(pts[:, 0], pts[:, 1], ".", color=colour, ms=4,
                label=(f"{prefix}: " if prefix else "") + "COP in the fit window")
        ax.plot(cx + r * np.cos(a), cy + r * np.sin(a), "-", color=colour, lw=0.9,
                label=(f"{prefix}: " if prefix else "") + "Pratt fit, " + _ros_label(ros))
        lo, hi = np.minimum(lo, pts.min(axis=0)), np.maximum(hi, pts.max(axis=0))
    if any(ros for ros, _, _ in fits):
        ax.plot([0.0], [0.0], "+", color="k", ms=10, mew=1.5, label="ankle (origin of the shank frame)")
        ax.set_xlim(lo[0] - margin_mm, hi[0] + margin_mm)
        ax.set_ylim(lo[1] - margin_mm, hi[1] + margin_mm)
        ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=1, frameon=False)
    ax.set_aspect("equal", adjustable="box")
    ax.set_title("roll-over shape (shank frame, equal scales)", fontsize=10)
    ax.set_xlabel("along the foot from the ankle [mm]")
    ax.set_ylabel("up the shank from the ankle [mm]")
    ax.grid(alpha=0.3)


def animate_replay(result, path, fps: int = 20) -> Path:
    """A GIF of the foot rolling over the ground (needs ``record_poses``): GRF arrow and COP marked."""
    path = _check_target(path, (".gif",))
    if not result.poses_m:
        raise ValueError("the replay has no recorded poses (run it with record_poses=True)")
    plt = _pyplot()
    from matplotlib.animation import FuncAnimation, PillowWriter
    poses = np.array(result.poses_m) * 1e3
    bw = result.body_weight_N
    arrow_mm_per_bw = GRF_ARROW_M_PER_BW * 1e3
    peak_grf_bw = max(np.max(np.abs(result.grf_vertical_N)), bw) / bw
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    lines = [ax.plot([], [], "-", lw=2.5, color="C0")[0] for _ in range(poses.shape[1])]
    lines[0].set_label("foot (segments)")
    cop_dot, = ax.plot([], [], "v", color="C3", ms=9, label="COP")
    grf_line, = ax.plot([], [], "-", color="C1", lw=2.5, label=f"GRF ({arrow_mm_per_bw:g} mm = 1 BW)")
    grf_head, = ax.plot([], [], "^", color="C1", ms=7)
    ax.axhline(0, color="k", lw=1)
    ax.set_xlim(poses[..., 0].min() - 40, poses[..., 0].max() + 40)
    ax.set_ylim(-15, max(poses[..., 1].max(), peak_grf_bw * arrow_mm_per_bw) + 25)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm] (ground frame)"), ax.set_ylabel("y [mm]")
    ax.legend(loc="upper right", fontsize=8)
    title = ax.set_title("", fontsize=9)
    fig.suptitle(run_title("Stance replay", result.design, result.young_modulus_Pa,
                           getattr(result, "fidelity", None)), fontsize=10)
    label_synthetic(fig, result.synthetic_data)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    step = max(1, len(poses) // 60)
    duration = float(result.time_s[-1])

    def draw(k):
        for line, seg in zip(lines, poses[k]):
            line.set_data(seg[:, 0], seg[:, 1])
        cop = result.cop_m[k]
        if cop is None:
            for artist in (cop_dot, grf_line, grf_head):
                artist.set_data([], [])
        else:
            x0 = cop * 1e3
            fx = result.grf_horizontal_N[k] / bw * arrow_mm_per_bw
            fy = result.grf_vertical_N[k] / bw * arrow_mm_per_bw
            cop_dot.set_data([x0], [0.0])
            grf_line.set_data([x0, x0 + fx], [0.0, fy])
            grf_head.set_data([x0 + fx], [fy])
        title.set_text(f"stance {100 * result.time_s[k] / duration:3.0f} %   vertical GRF "
                       f"{100 * result.grf_vertical_N[k] / bw:3.0f} % BW")
        return lines + [cop_dot, grf_line, grf_head, title]

    anim = FuncAnimation(fig, draw, frames=range(0, len(poses), step), blit=False)
    anim.save(path, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return path


def plot_ros(points, path, mode: str = "contact", synthetic: bool = True, design: str = "",
             fidelity: str | None = None) -> Path:
    """Roll-over shape points and fitted circles, one colour per Young's modulus, at equal aspect."""
    path = _check_target(path, (".png", ".pdf", ".svg"))
    fig = ros_figure(points, mode, synthetic, design, fidelity)
    fig.savefig(path, dpi=110)
    _pyplot().close(fig)
    return path


def ros_figure(points, mode: str = "contact", synthetic: bool = True, design: str = "",
               fidelity: str | None = None):
    """The figure of :func:`plot_ros` (matplotlib Figure, not saved)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8.5, 7.2))
    fits = [(dict(points_m=p.points_m, center_m=p.center_m, radius_m=p.radius_m,
                  rms_residual_m=p.rms_residual_m, arc_length_m=getattr(p, "arc_length_m", 0.0),
                  window=getattr(p, "window", None)), f"C{i}",
             f"E = {p.young_modulus_Pa / 1e9:g} GPa") for i, p in enumerate(points)]
    _ros_panel(ax, fits)
    moduli = ", ".join(f"{p.young_modulus_Pa / 1e9:g}" for p in points)
    title = f"Roll-over shape ({mode} replay): {design or 'foot'}, E = {moduli} GPa"
    title += f", fidelity {fidelity_name(fidelity)}" if fidelity else ""
    data = "SYNTHETIC reference stance" if synthetic else "user stance data"
    ax.set_title(f"{title}\n{data}; shank frame, equal scales", fontsize=10)
    label_synthetic(fig, synthetic)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return fig


def plot_scaling(rows, path) -> Path:
    """Cost and accuracy against the number of segments."""
    path = _check_target(path, (".png", ".pdf", ".svg"))
    plt = _pyplot()
    n = np.array([r["segments"] for r in rows])
    fig, axes = plt.subplots(2, 2, figsize=(10, 7))
    ax = axes[0, 0]
    ax.loglog(n, [r["replay_stance_estimate_s"] for r in rows], "o-", label="stance replay (estimated from its first 0.15 s)")
    ax.loglog(n, [r["quasistatic_toe20_s"] for r in rows], "s-", label="quasi-static toe20")
    ax.set_xlabel("segments N"), ax.set_ylabel("wall time [s]"), ax.legend(fontsize=8), ax.grid(alpha=0.3)
    ax = axes[0, 1]
    ax.loglog(n, [r["physics_step_s"] for r in rows], "o-")
    ax.set_xlabel("segments N"), ax.set_ylabel("physics step [s]"), ax.grid(alpha=0.3)
    ax = axes[1, 0]
    ax.semilogx(n, [r["beam_error_percent_fey_miller"] for r in rows], "o-", label="Fey/Miller law")
    ax.semilogx(n, [r["beam_error_percent_analytic"] for r in rows], "s-", label="thesis law")
    ax.set_xlabel("segments N"), ax.set_ylabel("beam tip deflection error [%]"), ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax = axes[1, 1]
    ax.semilogx(n, [r["toe_300N_deflection_m"] * 1e3 for r in rows], "o-", label="toe, 300 N (static)")
    ax.semilogx(n, [r["heel_150N_deflection_m"] * 1e3 for r in rows], "s-", label="heel, 150 N (static)")
    ax.semilogx(n, [r["toe20_deflection_at_max_m"] * 1e3 for r in rows], "^-", label="toe20 test at 400 N")
    ax.set_xlabel("segments N"), ax.set_ylabel("Vari-Flex deflection [mm]"), ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def wrapped_title(text: str, width_in: float, fontsize: float = 12.0) -> str:
    """``text`` broken at words into lines that fit a figure ``width_in`` inches wide (a
    suptitle is not wrapped by matplotlib and runs off a narrow figure)."""
    import textwrap
    chars = max(20, int(width_in * 72 / (0.55 * fontsize)))    # a character is about 0.55 em wide
    return "\n".join(textwrap.fill(line, chars) for line in text.splitlines())


def plot_grf_highpass(results, labels, path, *, subtract_load: bool = False) -> Path:
    """Vertical GRF and its high-pass residual above 30 Hz (% BW) for several contact
    replays, e.g. before and after structural damping; RMS and peak over loaded stance
    (footenv.analysis.grf) in the legend. ``subtract_load`` filters the GRF minus the applied
    load instead (the chatter the foot adds, without the load's own content: the measured-stance
    benchmark's residual, :mod:`footenv.benchmarks.gait`)."""
    from .grf import CUTOFF_HZ, ORDER, grf_highpass
    from scipy.signal import butter, filtfilt
    if not isinstance(subtract_load, bool):
        raise ValueError(f"subtract_load = {subtract_load!r}: expected True or False")
    path = _check_target(path, (".png", ".pdf", ".svg"))
    plt = _pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    synthetic = False
    for i, (result, label) in enumerate(zip(results, labels)):
        bw = result.body_weight_N
        pct = _percent_stance(result)
        grf = np.array(result.grf_vertical_N)
        load = -np.array(result.applied_vertical_N)
        hp = grf_highpass(result.time_s, grf, load, bw, subtract_load=subtract_load)
        b, a = butter(ORDER, CUTOFF_HZ, btype="highpass", fs=hp.sample_rate_hz)
        axes[0].plot(pct, 100 * grf / bw, color=f"C{i}", lw=1.0, label=label)
        axes[1].plot(pct, 100 * filtfilt(b, a, grf - load if subtract_load else grf) / bw, color=f"C{i}", lw=1.0,
                     label=f"{label}: RMS {hp.rms_percent_bw:.2f} % BW, peak {hp.peak_percent_bw:.2f} % BW")
        synthetic = synthetic or result.synthetic_data
    axes[0].plot(pct, -100 * np.array(results[0].applied_vertical_N) / results[0].body_weight_N, "k--",
                 lw=0.8, label="applied load")
    axes[0].set_ylabel("vertical GRF [% body weight]")
    what = "GRF minus load" if subtract_load else "GRF"
    axes[1].set_ylabel(f"{what} above {CUTOFF_HZ:g} Hz [% BW]\n(4th-order Butterworth, zero phase)")
    axes[1].set_xlabel("stance [%]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_xlim(0, 100)
    fig.suptitle(run_title("GRF smoothness (contact replay)", results[0].design, results[0].young_modulus_Pa))
    label_synthetic(fig, synthetic)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_preset_study(study: dict, path, presets: dict | None = None) -> Path:
    """Accuracy against cost: each study case's replay wall time against its errors
    (vertical GRF RMS, marker deflection RMS, lowest-three frequencies), with the
    measured presets marked."""
    path = _check_target(path, (".png", ".pdf", ".svg"))
    plt = _pyplot()
    from matplotlib.ticker import FormatStrFormatter, NullFormatter
    rows = study["rows"]
    panels = (("grf_rms_percent_bw", "vertical GRF RMS difference [% BW]"),
              ("deflection_rms_percent", "marker deflection RMS difference [% of peak]"),
              ("frequency_error_percent", "lowest three frequencies, largest error [%]"),
              ("compliance_error_percent", "clamped toe/heel compliance error [%]"))
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    markers = {None: "o", 0.02: "s", 0.05: "^"}
    for ax, (key, label) in zip(axes.flat, panels):
        for shift in sorted({r["rotary_inertia_shift"] for r in rows}, key=lambda s: -1 if s is None else s):
            sel = [r for r in rows if r["rotary_inertia_shift"] == shift]
            ax.scatter([r["replay_contact_s"] for r in sel], [max(r[key], 1e-4) for r in sel],
                       marker=markers.get(shift, "x"), s=28, alpha=0.8,
                       label="no rotary scaling" if shift is None else f"rotary scaling, {shift * 100:g} % shift")
            for r in sel:
                ax.annotate(f"{r['keel_joints']}+{r['heel_joints']}", (r["replay_contact_s"], max(r[key], 1e-4)),
                            fontsize=6, xytext=(3, 2), textcoords="offset points")
        for name, p in (presets or {}).items():
            if key == "compliance_error_percent":
                value = max(p["detail"]["statics"]["compliance_error_percent"].values())
            else:
                value = p.get(key)
            if value is not None:
                ax.scatter([p["replay_contact_s"]], [max(value, 1e-4)], marker="*", s=180, edgecolor="k",
                           facecolor="none", zorder=5)
                ax.annotate(name, (p["replay_contact_s"], max(value, 1e-4)), fontsize=9, weight="bold",
                            xytext=(6, -10), textcoords="offset points")
        ax.set_xscale("log"), ax.set_yscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xticks([0.1, 0.2, 0.3, 0.5, 1, 2, 3, 5, 10])
        ax.xaxis.set_major_formatter(FormatStrFormatter("%g"))
        wall = [r["replay_contact_s"] for r in rows]
        ax.set_xlim(0.8 * min(wall), 1.25 * max(wall))
        ax.set_xlabel("contact replay of the 1.23 s stance, wall time [s]")
        ax.set_ylabel(label, fontsize=9)
        ax.grid(alpha=0.3, which="both")
    axes[0, 0].legend(fontsize=7, loc="upper right")
    fig.suptitle("Fidelity presets: accuracy against the thesis chain at the reference solver, "
                 "against cost\n(labels: keel + heel joints kept; stars: the presets as measured by the bench; "
                 "an error of 0 is drawn at 1e-4; SYNTHETIC stance)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
