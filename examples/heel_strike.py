"""Fast heel strikes on the servo pylon: the largest pivot gap of the foot's chain.

The pylon starts at +0.3 rad (heel down; -0.2 rad for the toe-down row) and turns 0.6 rad in
0.2 s while the load rises to F within the time given, in 1 ms steps. For each preset it prints
the largest distance between the two anchors of any pivot joint [mm] (the divergence tolerance is
in the header), or DIV where the model raised ``SimulationDiverged``, for three feet:

* ``default``: the realistic foot with its pivot correction (``footenv.chain.configurations``);
* ``before``: the same foot with Chipmunk's own pivot correction and order and the preset's
  iterations (10 at ``fast``, 7 at ``standard``: the default foot before the pivot correction);
* ``ideal``: the thesis' lossless bare foot.

BENCHMARKS.md ("The pivot correction") has the table this prints.

    python examples/heel_strike.py [--fidelity standard fast]
"""

from __future__ import annotations

import argparse

from footenv.chain.fidelity import FIDELITY_NAMES
from footenv.model import FootModel, SimulationDiverged

# (load [N], its rise time [s], starting pylon angle [rad])
STRIKES = ((2640.0, 0.040, 0.3), (3000.0, 0.030, 0.3), (3000.0, 0.020, 0.3), (3500.0, 0.030, 0.3),
           (2000.0, 0.010, 0.3), (2640.0, 0.040, -0.2))
STEP_S = 1e-3
DURATION_S = 0.2
TURN_RAD = 0.6


def feet(fidelity: str) -> dict:
    """The three feet's keyword arguments at ``fidelity``."""
    before = {"pivot_correction_s": None, "iterations": 7 if fidelity == "standard" else 10}
    return {"default": {}, "before": before, "ideal": {"configuration": "ideal"}}


def largest_gap_m(fidelity: str, load_N: float, rise_s: float, start_rad: float, **kwargs) -> float | None:
    """The largest pivot gap [m] over the heel strike, or None if the model diverged."""
    model = FootModel("variflex", pylon="servo", fidelity=fidelity, **kwargs)
    model.place(start_rad)
    steps = int(round(DURATION_S / STEP_S))
    largest = 0.0
    try:
        for i in range(steps):
            t = (i + 1) * STEP_S
            model.set_pylon_angle(start_rad - TURN_RAD * t / DURATION_S)
            model.set_pylon_force((0.0, -load_N * min(1.0, t / rise_s)))
            model.step(STEP_S)
            largest = max(largest, model.assembly.joint_separation_max_m())
    except SimulationDiverged:
        return None
    return largest


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--fidelity", nargs="+", choices=FIDELITY_NAMES, default=["standard", "fast"])
    args = parser.parse_args(argv)
    for fidelity in args.fidelity:
        cases = feet(fidelity)
        tolerance = FootModel("variflex", pylon="servo", fidelity=fidelity).settings.divergence_tolerance_m
        print(f"{fidelity}: largest pivot gap [mm] (divergence tolerance {tolerance * 1e3:.3f} mm)")
        print(f"  {'load':>26}  " + "  ".join(f"{name:>8}" for name in cases))
        for load, rise, start in STRIKES:
            row = []
            for kwargs in cases.values():
                gap = largest_gap_m(fidelity, load, rise, start, **kwargs)
                row.append("DIV" if gap is None else f"{gap * 1e3:.2f}")
            label = f"{load:.0f} N in {rise * 1e3:.0f} ms from {start:+.1f} rad"
            print(f"  {label:>26}  " + "  ".join(f"{x:>8}" for x in row), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
