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


def plot_replay(result, path) -> Path:
    """GRF applied vs simulated, COP, marker deflections and the roll-over shape."""
    path = _check_target(path, (".png", ".pdf", ".svg"))
    plt = _pyplot()
    t = np.array(result.time_s)
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5))
    label = " (SYNTHETIC reference data)" if result.synthetic_data else ""
    fig.suptitle(f"Stance replay, {result.mode} mode, {result.design}, "
                 f"E = {result.young_modulus_Pa / 1e9:g} GPa{label}")
    ax = axes[0, 0]
    ax.plot(t, -np.array(result.applied_vertical_N), "k--", label="applied load (vertical)")
    ax.plot(t, result.grf_vertical_N, label="GRF vertical")
    ax.plot(t, -np.array(result.applied_horizontal_N), "k:", label="applied load (AP)")
    ax.plot(t, result.grf_horizontal_N, label="GRF AP")
    ax.set_xlabel("time [s]"), ax.set_ylabel("force [N]"), ax.legend(fontsize=8), ax.grid(alpha=0.3)
    ax = axes[0, 1]
    cop = np.array([np.nan if c is None else c for c in result.cop_foot_m]) * 1e3
    ax.plot(t, np.array(result.cop_reference_m) * 1e3, "k--", label="reference")
    ax.plot(t, cop, label="simulated")
    ax.set_xlabel("time [s]"), ax.set_ylabel("COP along the foot [mm]"), ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax = axes[1, 0]
    for key in ("back", "mid", "front"):
        ax.plot(t, np.array(result.deflection_m[key]) * 1e3, label=f"Foot{key.capitalize()}")
    ax.set_xlabel("time [s]"), ax.set_ylabel("marker deflection [mm]"), ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax = axes[1, 1]
    if result.ros:
        pts = np.array(result.ros["points_m"]) * 1e3
        ax.plot(pts[:, 0], pts[:, 1], ".", label="ROS points")
        cx, cy = np.array(result.ros["center_m"]) * 1e3
        r = result.ros["radius_m"] * 1e3
        a = np.linspace(0, 2 * np.pi, 400)
        ax.plot(cx + r * np.cos(a), cy + r * np.sin(a), "-", lw=0.8,
                label=f"Pratt fit, R = {r / 10:.1f} cm")
        ax.set_xlim(pts[:, 0].min() - 40, pts[:, 0].max() + 40)
        ax.set_ylim(pts[:, 1].min() - 40, pts[:, 1].max() + 40)
        ax.set_aspect("equal")
        ax.legend(fontsize=8)
    ax.set_xlabel("shank frame x [mm]"), ax.set_ylabel("shank frame y [mm]"), ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def animate_replay(result, path, fps: int = 20) -> Path:
    """A GIF of the foot rolling over the ground (needs ``record_poses``)."""
    path = _check_target(path, (".gif",))
    if not result.poses_m:
        raise ValueError("the replay has no recorded poses (run it with record_poses=True)")
    plt = _pyplot()
    from matplotlib.animation import FuncAnimation, PillowWriter
    poses = np.array(result.poses_m) * 1e3
    fig, ax = plt.subplots(figsize=(6, 3.6))
    lines = [ax.plot([], [], "-", lw=2.5, color="C0")[0] for _ in range(poses.shape[1])]
    cop_dot, = ax.plot([], [], "v", color="C3", ms=8)
    ax.axhline(0, color="k", lw=1)
    ax.set_xlim(poses[..., 0].min() - 30, poses[..., 0].max() + 30)
    ax.set_ylim(-20, poses[..., 1].max() + 20)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]"), ax.set_ylabel("y [mm]")
    title = ax.set_title("")
    step = max(1, len(poses) // 60)

    def draw(k):
        for line, seg in zip(lines, poses[k]):
            line.set_data(seg[:, 0], seg[:, 1])
        cop = result.cop_m[k]
        cop_dot.set_data([cop * 1e3] if cop is not None else [], [0.0] if cop is not None else [])
        title.set_text(f"t = {result.time_s[k]:.2f} s, GRF = {result.grf_vertical_N[k]:.0f} N")
        return lines + [cop_dot, title]

    anim = FuncAnimation(fig, draw, frames=range(0, len(poses), step), blit=False)
    anim.save(path, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return path


def plot_ros(points, path, mode: str = "contact", synthetic: bool = True) -> Path:
    """Roll-over shape points and fitted circles, one colour per Young's modulus."""
    path = _check_target(path, (".png", ".pdf", ".svg"))
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    a = np.linspace(0, 2 * np.pi, 600)
    lo, hi = [np.inf, np.inf], [-np.inf, -np.inf]
    for i, p in enumerate(points):
        pts = np.array(p.points_m) * 1e3
        cx, cy = np.array(p.center_m) * 1e3
        r = p.radius_m * 1e3
        ax.plot(pts[:, 0], pts[:, 1], ".", color=f"C{i}", ms=4)
        ax.plot(cx + r * np.cos(a), cy + r * np.sin(a), "-", color=f"C{i}", lw=0.8,
                label=f"E = {p.young_modulus_Pa / 1e9:g} GPa: R = {r / 10:.1f} cm")
        lo = np.minimum(lo, pts.min(axis=0))
        hi = np.maximum(hi, pts.max(axis=0))
    ax.set_xlim(lo[0] - 30, hi[0] + 30)
    ax.set_ylim(lo[1] - 30, hi[1] + 30)
    ax.set_aspect("equal")
    ax.set_xlabel("shank frame x [mm]"), ax.set_ylabel("shank frame y [mm]")
    data = "SYNTHETIC reference stance" if synthetic else "user stance data"
    ax.set_title(f"Roll-over shape ({mode} replay, {data})")
    ax.legend(fontsize=8), ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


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


def plot_preset_study(study: dict, path, presets: dict | None = None) -> Path:
    """Accuracy against cost: each study case's replay wall time against its errors
    (vertical GRF RMS, marker deflection RMS, lowest-three frequencies), with the
    measured presets marked."""
    path = _check_target(path, (".png", ".pdf", ".svg"))
    plt = _pyplot()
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
            value = p.get(key if key != "compliance_error_percent" else "static_error_percent")
            if value is not None:
                ax.scatter([p["replay_contact_s"]], [max(value, 1e-4)], marker="*", s=180, edgecolor="k",
                           facecolor="none", zorder=5)
                ax.annotate(name, (p["replay_contact_s"], max(value, 1e-4)), fontsize=9, weight="bold",
                            xytext=(6, -10), textcoords="offset points")
        ax.set_xscale("log"), ax.set_yscale("log")
        ax.set_xlabel("contact replay of the 1.23 s stance, wall time [s]")
        ax.set_ylabel(label, fontsize=9)
        ax.grid(alpha=0.3, which="both")
    axes[0, 0].legend(fontsize=7, loc="upper right")
    fig.suptitle("Fidelity presets: accuracy against the thesis chain at the reference solver, "
                 "against cost\n(labels: keel + heel joints kept; stars: the presets as measured by the bench; "
                 "SYNTHETIC stance)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
