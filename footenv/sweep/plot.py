"""Figures of a sweep's results table (matplotlib, no display needed).

Three panels, each drawn from whatever the sweep varied:

1. roll-over shape radius against Young's modulus, coloured by the lamina
   thickness scale;
2. a category chart: bench secant stiffness against body weight, coloured by
   the peak deflection of the front marker in the stance replay, so one reads
   which stiffness keeps a user of a given weight within a deflection;
3. energy return against heel stiffness (the heel bench test's secant stiffness
   if the sweep ran one, else the heel stiffness factor), coloured by damping.

Units on the axes: cm, N/mm, kg, mm, %. Failed cases are left out and counted.
"""

from __future__ import annotations

import numpy as np

from .store import read_results

GRAVITY_M_S2 = 9.81


def _column(rows, name):
    values = [r.get(name) for r in rows]
    if all(x is None for x in values):
        return None
    return np.array([np.nan if x is None else float(x) for x in values])


def _empty(ax, title, why):
    ax.set_title(title)
    ax.text(0.5, 0.5, why, ha="center", va="center", transform=ax.transAxes, wrap=True, fontsize=9)
    ax.set_xticks([]), ax.set_yticks([])


def _scatter(fig, ax, x, y, c, clabel, **kwargs):
    ok = np.isfinite(x) & np.isfinite(y)
    if c is not None and np.nanmax(c) > np.nanmin(c):
        sc = ax.scatter(x[ok], y[ok], c=c[ok], cmap="viridis", edgecolors="k", linewidths=0.3, **kwargs)
        fig.colorbar(sc, ax=ax, label=clabel)
    else:
        label = kwargs.pop("label", None)
        if c is not None and label is None:
            label = f"{clabel} = {np.nanmin(c):.3g}"
        ax.scatter(x[ok], y[ok], edgecolors="k", linewidths=0.3, label=label, **kwargs)
    return int(ok.sum())


def plot_sweep(results_path, out_path) -> list[str]:
    """Write the figure; returns notes on what could not be drawn."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows, meta = read_results(results_path)
    ok = [r for r in rows if r.get("status") == "ok"]
    notes = []
    failed = len(rows) - len(ok)
    if failed:
        notes.append(f"{failed} failed case(s) left out")
    if not ok:
        raise ValueError(f"{results_path}: no successful case to plot")
    fig, axes = plt.subplots(1, 3, figsize=(17, 5.2))
    name = (meta.get("spec") or {}).get("name") or str(results_path)
    fig.suptitle(f"Sweep {name}: {len(ok)} case(s)" + (f", {failed} failed" if failed else ""))

    # 1. ROS radius against E, coloured by thickness
    ax = axes[0]
    ros, e = _column(ok, "ros_radius_m"), _column(ok, "young_modulus_GPa")
    if ros is None:
        _empty(ax, "roll-over radius", "no stance replay in this sweep\n(protocols.replay)")
        notes.append("panel 1: no stance replay")
    else:
        _scatter(fig, ax, e, 100 * ros, _column(ok, "thickness_scale"), "thickness scale", s=36)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
        ax.set_xlabel("Young's modulus E [GPa]"), ax.set_ylabel("roll-over shape radius [cm]")
        ax.set_title("roll-over radius against E and thickness")
        ax.grid(alpha=0.3)

    # 2. category chart: bench stiffness against body weight
    ax = axes[1]
    bench = [c for c in (ok[0].keys()) if c.startswith("bench_") and c.endswith("_secant_stiffness_N_per_m")]
    weight = _column(ok, "body_weight_N")
    if not bench:
        _empty(ax, "category chart", "no bench test in this sweep\n(protocols.bench)")
        notes.append("panel 2: no bench test")
    else:
        colour = _column(ok, "deflection_front_peak_m")
        colour = None if colour is None else 1e3 * np.abs(colour)
        markers = "osD^"
        for i, col in enumerate(bench[:4]):
            test = col[len("bench_"):-len("_secant_stiffness_N_per_m")]
            kwargs = dict(marker=markers[i], s=40, label=test)
            if i == 0:
                _scatter(fig, ax, weight / GRAVITY_M_S2, _column(ok, col) / 1e3, colour,
                         "peak front-marker deflection [mm]", **kwargs)
            else:                       # one colour bar for all tests
                c = colour
                okm = np.isfinite(_column(ok, col))
                if c is not None and np.nanmax(c) > np.nanmin(c):
                    ax.scatter((weight / GRAVITY_M_S2)[okm], (_column(ok, col) / 1e3)[okm], c=c[okm],
                               cmap="viridis", edgecolors="k", linewidths=0.3, **kwargs)
                else:
                    ax.scatter((weight / GRAVITY_M_S2)[okm], (_column(ok, col) / 1e3)[okm],
                               edgecolors="k", linewidths=0.3, **kwargs)
        legend = ax.legend(fontsize=8, title="bench test")
        for handle in getattr(legend, "legend_handles", None) or getattr(legend, "legendHandles", []):
            handle.set_facecolor("lightgrey")      # the marker says the test; colour is the bar's
        ax.set_xlabel("body weight [kg]"), ax.set_ylabel("bench secant stiffness [N/mm]")
        ax.set_title("category chart: stiffness against body weight")
        ax.grid(alpha=0.3)
        if np.nanmax(weight) == np.nanmin(weight):
            notes.append("panel 2: the sweep did not vary body_weight_N")

    # 3. energy return against heel stiffness
    ax = axes[2]
    eta = _column(ok, "energy_return_percent")
    heel_cols = [c for c in bench if c.startswith("bench_heel")]
    if eta is None:
        _empty(ax, "energy return", "no energy return in this sweep\n(protocols.energy_return)")
        notes.append("panel 3: no energy return")
    else:
        if heel_cols:
            x, xlabel = _column(ok, heel_cols[0]) / 1e3, f"heel stiffness ({heel_cols[0][6:12]} secant) [N/mm]"
        else:
            x, xlabel = _column(ok, "heel_stiffness_scale"), "heel stiffness factor"
        _scatter(fig, ax, x, eta, _column(ok, "damping_Nms_per_rad"), "damping [N·m·s/rad]", s=36)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
        ax.set_xlabel(xlabel), ax.set_ylabel("energy return over the stance [%]")
        ax.set_title("energy return against heel stiffness")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out_path, dpi=110)
    plt.close(fig)
    return notes
