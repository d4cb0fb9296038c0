"""Import the measured stances of two public recordings into a folder for ``footenv bench --stances``.

The measured-stance benchmark (BENCHMARKS.md, "Measured stances from three sources") replays,
besides OpenSim's gait2354 walk, three stances from two public GitHub repositories. They are
not part of footenv; download them yourself:

* ``Qualisys.c3d`` from ``pyomeca/ezc3d-testFiles``: an overground walk, one stance per foot;
* ``maxSprintVirtualMarkers.trc`` and ``refGRF.mot`` (``ExpData/Data/``) and ``ikResults.mot``
  (``ExpData/IK/``) from ``aaronsfox/flash-running``: a maximal sprint.

Usage::

    python examples/public_stances.py --qualisys Qualisys.c3d --sprint DIR --out STANCES/
    footenv bench --stances STANCES/ --stances-only

(``DIR`` holds the three sprint files.) What this script decides, and why:

* The C3D holds no body mass: about 663 N is the mean of the two stances' vertical impulses over the
  step time between their heel strikes (the symmetric-gait estimate, :func:`step_body_weight`).
  Its toe marker is the first metatarsal head, so the sole is taken as 250 mm from the heel
  marker.
* The sprint's body mass (55.14 kg) and foot length (270 mm) are its C3D's ``PROCESSING``
  values. Its IK starts 1 ms after the contact, while the importer's 20 Hz low-pass moves the
  stance's start 6 ms earlier; the shank angle is extended back by two frames along the slope of
  its first two (:func:`extended_ik`) so the IK covers the stance. The IK's model writes knee flexion
  positive, which the importer reads from the data.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from footenv.stance.gait import find_stances, import_stance, read_trial, write_imported
from footenv.stance.opensim import shank_angle_from_ik

QUALISYS_FOOT_LENGTH_M = 0.250
SPRINT_BODY_WEIGHT_N = 55.14 * 9.81
SPRINT_FOOT_LENGTH_M = 0.270


def step_body_weight(trial) -> float:
    """Body weight [N] of a walk with one stance per plate (one per foot): the stances' mean
    vertical impulse over the time between their heel strikes (symmetric gait: over a stride of
    two steps the GRF's impulse is the body weight times the stride time)."""
    stances = find_stances(trial)
    if len(stances) != 2 or stances[0].plate == stances[1].plate:
        raise ValueError(f"{trial.source}: expected one stance on each of two plates, found {len(stances)}")
    t = trial.analog_time_s
    impulses = []
    for st in stances:
        plate = trial.plates[st.plate - 1]
        inside = (t >= st.start_s) & (t <= st.end_s)
        impulses.append(float(np.trapezoid(np.abs(plate.force_N[inside] @ plate.normal), t[inside])))
    return float(np.mean(impulses) / (stances[1].start_s - stances[0].start_s))


def extended_ik(path, frames: int = 2, side: str = "r"):
    """The IK's shank angle with its first ``frames`` frames extrapolated linearly back."""
    t, angle, how = shank_angle_from_ik(path, side)
    dt = t[1] - t[0]
    back = np.arange(frames, 0, -1)
    t = np.concatenate([t[0] - back * dt, t])
    angle = np.concatenate([angle[0] - back * (angle[1] - angle[0]), angle])
    return t, angle, f"{how}, its first frame extrapolated linearly back by {frames} frames"


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--qualisys", type=Path, help="Qualisys.c3d (pyomeca/ezc3d-testFiles)")
    parser.add_argument("--sprint", type=Path, help="folder with flash-running's maxSprintVirtualMarkers.trc, "
                                                   "refGRF.mot and ikResults.mot")
    parser.add_argument("--out", type=Path, required=True, help="folder to write the stance CSVs into")
    args = parser.parse_args(argv)
    if args.qualisys is None and args.sprint is None:
        parser.error("give --qualisys and/or --sprint")
    args.out.mkdir(parents=True, exist_ok=True)
    if args.qualisys is not None:
        trial = read_trial(args.qualisys)
        weight = step_body_weight(trial)
        for stance, prefix in ((1, "L"), (2, "R")):
            markers = {"knee": f"{prefix}_FLE", "ankle": f"{prefix}_FAL", "heel": f"{prefix}_FCC",
                       "toe": f"{prefix}_FM1"}
            imported = import_stance(trial, stance=stance, markers=markers, body_weight_N=weight,
                                     foot_length_m=QUALISYS_FOOT_LENGTH_M)
            path = write_imported(imported, args.out / f"qualisys_{prefix}.csv")
            print(f"wrote {path} (body weight {weight:.1f} N from the step's impulses)")
    if args.sprint is not None:
        d = args.sprint
        trial = read_trial(d / "maxSprintVirtualMarkers.trc", d / "refGRF.mot")
        imported = import_stance(trial, stance=2, side="r", markers="heel=RCAL,toe=RMT1",
                                 ik=extended_ik(d / "ikResults.mot"), body_weight_N=SPRINT_BODY_WEIGHT_N,
                                 foot_length_m=SPRINT_FOOT_LENGTH_M)
        path = write_imported(imported, args.out / "sprint_r.csv")
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
