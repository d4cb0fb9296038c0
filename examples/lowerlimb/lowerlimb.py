"""Lower-limb co-simulation: the prosthetic foot FMU under a body FMU over the stance leg.

Two FMI 2.0 co-simulation FMUs, both native libraries:

* ``FootProsthesis.fmu`` -- footenv's foot (``footenv fmu build``): pylon angle and
  the load on the pylon in; GRF, centre of pressure and ankle position out.
* ``StanceBody.fmu`` -- ``body_fmu.c`` here: the body as a point mass at the hip on a
  compliant stance leg from the hip to the foot's ankle (the spring-mass walking
  model; parameters from Winter's anthropometry and Geyer et al. 2006, cited in
  ``body_fmu.c``). Ankle position in; the leg's load on the pylon and the shank angle
  out.

So the GRF comes from the body's dynamics: the body falls onto the foot at heel
strike with its walking speed, the leg spring loads the pylon, the foot deflects
and rolls over, and the body vaults over it until the leg force returns to zero
(take-off). What this minimal body leaves out shows in the numbers: with no second
leg there is no double support, so the stance leg takes the whole weight from heel
strike on, its load peaks near 2 body weights (walking: about 1.2), a bouncing
spring-mass gait. On the thesis' lossless foot the body bounces off after about 0.4 s; the
default foot's shell takes up more of the rebound, so the leg load falls to about 50 N at
0.39 s without leaving the ground and the body rolls over the foot a second time, taking off
at about 0.76 s. The GRF ripples around the
smooth leg load: that is the foot model's own mode of the pylon on the foot (about
60 Hz, lightly damped in the thesis' lossless foot, damped in the default), excited by
the load held over each communication step; a prescribed smooth load ramp shows it too. At every communication point the master reads the ankle, gives it to
the body, reads the body's load and angle (which depend directly on the ankle:
``ModelStructure`` says so, and the foot's outputs depend on no input, so there is
no algebraic loop), gives those to the foot, and steps both.

The same loop runs twice: with FMPy (:func:`cosimulate_fmpy`) and with the C master
``cosim_master.c`` (:func:`cosimulate_c`, compiled here with the system compiler and
run from an empty environment). They call the same FMUs in the same order, so they
agree bit for bit. The plot shows the GRF, the leg load, the COP, the shank angle
and the hip height (mm, degrees, N).

With its default parameters (hysteresis 0.1, sole layer ``mounts``: footenv's realistic
foot, with the foot shell's dashpots) the ripple is about 0.3 % of the peak GRF (RMS of the
GRF minus its 20 Hz low-pass, 5 ms steps) and the peak GRF about 2.1 body weights. The
thesis' lossless bare chain on a rigid floor (``--hysteresis 0 --sole-layer none``) ripples
by about 20 % and peaks near 3 body weights, since the body bounces on a stiff undamped
spring; the laminate loss and the compliant mounts bring it to about 3 % together
(``--sole-layer mounts-only``), neither alone (19 % and 17 %), and the dashpots most of the
rest. ``--sole-layer shoe`` gives about 1 %, at 5-6 times the cost per step. What remains is the body's own
spring-mass bounce, which this minimal body (no second leg, no knee) keeps.

    python examples/lowerlimb/lowerlimb.py [--duration 0.8] [--step 0.005] [--plot lowerlimb.png]
                                           [--hysteresis H] [--sole-layer none|shoe|mounts|mounts-only]

Needs a C compiler, FMPy and matplotlib.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement, indent, tostring

import numpy as np

HERE = Path(__file__).resolve().parent
COLUMNS = ("time_s", "grf_vertical_N", "grf_horizontal_N", "cop_x_m", "ankle_x_m", "ankle_y_m", "in_contact",
           "vertical_load_N", "horizontal_load_N", "pylon_angle_rad", "hip_x_m", "hip_y_m", "leg_force_N")
# StanceBody's variables: (name, causality, unit, start, description); value references 1, 2, ...
BODY_VARIABLES = (
    ("ankle_x", "input", "m", 0.0, "ankle position on the foot, world x"),
    ("ankle_y", "input", "m", 0.1, "ankle position on the foot, world y"),
    ("vertical_load", "output", "N", None, "load of the leg on the pylon, vertical, positive down"),
    ("horizontal_load", "output", "N", None, "load of the leg on the pylon, horizontal, positive back (-x)"),
    ("pylon_angle", "output", "rad", None, "shank (hip-ankle line) angle from vertical, + = hip behind ankle"),
    ("hip_x", "output", "m", None, "hip position, world x"),
    ("hip_y", "output", "m", None, "hip position, world y"),
    ("leg_force", "output", "N", None, "compressive force along the leg"),
    ("leg_length", "output", "m", None, "hip-ankle distance"),
    ("body_mass", "parameter", "kg", 80.0, "body mass (the hip carries it less the stance shank and foot)"),
    ("height", "parameter", "m", 1.75, "body height (sets the leg's rest length, 0.491 x height)"),
    ("leg_stiffness", "parameter", "N/m", 20e3, "leg spring stiffness"),
    ("attack_angle", "parameter", "rad", 0.26, "leg angle from vertical at heel strike"),
    ("speed_x", "parameter", "m/s", 1.2, "hip velocity at heel strike, forward"),
    ("speed_y", "parameter", "m/s", -0.1, "hip velocity at heel strike, upward"),
)
UNITS = {"m": {"m": 1}, "N": {"kg": 1, "m": 1, "s": -2}, "rad": {"rad": 1}, "kg": {"kg": 1},
         "N/m": {"kg": 1, "s": -2}, "m/s": {"m": 1, "s": -1}}


def compiler() -> str:
    found = shutil.which(os.environ.get("CC") or "gcc") or shutil.which("cc")
    if not found:
        raise RuntimeError("this example needs a C compiler (gcc or cc)")
    return found


def body_model_description(guid: str) -> str:
    root = Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": "StanceBody", "guid": guid, "generationTool": "footenv example",
        "description": "Body over the stance leg: hip point mass on a compliant leg to the ankle",
        "variableNamingConvention": "flat", "numberOfEventIndicators": "0"})
    SubElement(root, "CoSimulation", {"modelIdentifier": "StanceBody", "canHandleVariableCommunicationStepSize": "true",
                                      "canNotUseMemoryManagementFunctions": "true"})
    units = SubElement(root, "UnitDefinitions")
    for unit in sorted({v[2] for v in BODY_VARIABLES}):
        SubElement(SubElement(units, "Unit", {"name": unit}), "BaseUnit", {k: str(e) for k, e in UNITS[unit].items()})
    SubElement(root, "DefaultExperiment", {"startTime": "0.0", "stepSize": "0.005"})
    variables = SubElement(root, "ModelVariables")
    for vr, (name, causality, unit, start, text) in enumerate(BODY_VARIABLES, start=1):
        attrs = {"name": name, "valueReference": str(vr), "causality": causality, "description": text,
                 "variability": "fixed" if causality == "parameter" else "continuous"}
        if causality == "parameter":
            attrs["initial"] = "exact"
        real = {"unit": unit}
        if start is not None:
            real["start"] = repr(start)
        SubElement(SubElement(variables, "ScalarVariable", attrs), "Real", real)
    index = {v[0]: i for i, v in enumerate(BODY_VARIABLES, start=1)}
    structure = SubElement(root, "ModelStructure")
    outputs, initial = SubElement(structure, "Outputs"), SubElement(structure, "InitialUnknowns")
    ankle = f"{index['ankle_x']} {index['ankle_y']}"
    parameters = " ".join(str(index[v[0]]) for v in BODY_VARIABLES if v[1] == "parameter")
    for name, causality, *_ in BODY_VARIABLES:
        if causality == "output":
            direct = "" if name in ("hip_x", "hip_y") else ankle   # the hip is state only
            SubElement(outputs, "Unknown", {"index": str(index[name]), "dependencies": direct})
            SubElement(initial, "Unknown", {"index": str(index[name]), "dependencies": f"{ankle} {parameters}"})
    indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(root, encoding="unicode") + "\n"


def build_body_fmu(out: Path) -> Path:
    """Compile body_fmu.c and pack StanceBody.fmu at ``out``."""
    guid = "{" + str(uuid.uuid4()) + "}"
    with tempfile.TemporaryDirectory(prefix="stancebody_") as folder:
        library = Path(folder) / "StanceBody.so"
        subprocess.run([compiler(), "-std=gnu11", "-O2", "-Wall", "-Wextra", "-fPIC", "-shared",
                        "-fvisibility=hidden", f'-DBODY_GUID="{guid}"', "-o", str(library),
                        str(HERE / "body_fmu.c"), "-lm"], check=True)
        with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as fmu:
            fmu.writestr("modelDescription.xml", body_model_description(guid))
            fmu.write(library, "binaries/linux64/StanceBody.so")
    return out


def build_fmus(folder) -> tuple[Path, Path]:
    """FootProsthesis.fmu and StanceBody.fmu in ``folder``."""
    from footenv.fmu.build import build_fmu

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    return build_fmu(folder / "FootProsthesis.fmu"), build_body_fmu(folder / "StanceBody.fmu")


class _Unit:
    def __init__(self, path):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.md = read_model_description(str(path))
        self.folder = extract(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.folder,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=self.md.modelName)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()

    def get(self, *names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def set(self, **values):
        self.fmu.setReal([self.vr[n] for n in values], [float(v) for v in values.values()])

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.folder, ignore_errors=True)


def cosimulate_fmpy(foot_fmu, body_fmu, duration_s=0.8, step_s=0.005, hysteresis=None, sole_layer=None) -> dict:
    """The coupled run with FMPy (the loop of cosim_master.c); a dict of arrays per COLUMNS.
    ``hysteresis`` and ``sole_layer`` set the foot's parameters of those names (None: its start value)."""
    foot, body = _Unit(foot_fmu), _Unit(body_fmu)
    rows = []
    try:
        if hysteresis is not None:
            foot.set(hysteresis=hysteresis)
        if sole_layer is not None:
            foot.fmu.setString([foot.vr["sole_layer"]], [sole_layer])
        body_weight = 9.81 * body.get("body_mass")[0]
        foot.set(pylon_angle=body.get("pylon_angle")[0], vertical_load=0.0, horizontal_load=0.0)
        foot.fmu.exitInitializationMode()
        ankle_x, ankle_y = foot.get("ankle_x", "ankle_y")
        body.set(ankle_x=ankle_x, ankle_y=ankle_y)
        body.fmu.exitInitializationMode()
        loaded, k = False, 0
        while True:
            t = k * step_s
            grf_v, grf_h, cop, ankle_x, ankle_y = foot.get("grf_vertical", "grf_horizontal", "cop_x", "ankle_x",
                                                           "ankle_y")
            contact = bool(foot.fmu.getBoolean([foot.vr["in_contact"]])[0])
            body.set(ankle_x=ankle_x, ankle_y=ankle_y)
            load_v, load_h, angle, hip_x, hip_y, force = body.get(
                "vertical_load", "horizontal_load", "pylon_angle", "hip_x", "hip_y", "leg_force")
            rows.append((t, grf_v, grf_h, cop, ankle_x, ankle_y, contact, load_v, load_h, angle, hip_x, hip_y, force))
            loaded = loaded or force > 0.1 * body_weight
            if (loaded and force == 0.0) or t + 0.5 * step_s > duration_s:
                break
            foot.set(pylon_angle=angle, vertical_load=load_v, horizontal_load=load_h)
            foot.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step_s)
            body.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step_s)
            k += 1
    finally:
        foot.close()
        body.close()
    return {name: np.array(column) for name, column in zip(COLUMNS, zip(*rows))}


def _guid(folder: Path) -> str:
    return re.search(r'guid="([^"]+)"', (folder / "modelDescription.xml").read_text()).group(1)


def cosimulate_c(foot_fmu, body_fmu, duration_s=0.8, step_s=0.005, workdir=None, hysteresis=None,
                 sole_layer=None) -> dict:
    """The coupled run with the C master cosim_master.c, started from an empty environment."""
    from fmpy import read_model_description

    expected = {"FootProsthesis": {"pylon_angle": 1, "vertical_load": 2, "horizontal_load": 3, "grf_vertical": 4,
                                   "grf_horizontal": 5, "cop_x": 6, "ankle_x": 11, "ankle_y": 12, "in_contact": 13,
                                   "sole_layer": 19, "hysteresis": 21},
                "StanceBody": {name: vr for vr, (name, *_) in enumerate(BODY_VARIABLES, start=1)}}
    for path in (foot_fmu, body_fmu):        # the value references compiled into cosim_master.c
        md = read_model_description(str(path))
        found = {v.name: v.valueReference for v in md.modelVariables}
        assert all(found[n] == vr for n, vr in expected[md.modelName].items()), (md.modelName, found)
    with tempfile.TemporaryDirectory(prefix="lowerlimb_c_", dir=workdir) as folder:
        folder = Path(folder).resolve()
        master = folder / "cosim_master"
        subprocess.run([compiler(), "-std=gnu11", "-O2", "-Wall", "-Wextra", "-o", str(master),
                        str(HERE / "cosim_master.c"), "-ldl"], check=True)
        dirs = []
        for path in (foot_fmu, body_fmu):
            target = folder / Path(path).stem
            zipfile.ZipFile(path).extractall(target)
            dirs += [str(target), _guid(target)]
        # the master takes both or neither; one left out keeps the FMU's start value
        starts = {v.name: v.start for v in read_model_description(str(foot_fmu)).modelVariables}
        foot_parameters = ([] if hysteresis is None and sole_layer is None else
                           [repr(float(starts["hysteresis"] if hysteresis is None else hysteresis)),
                            starts["sole_layer"] if sole_layer is None else sole_layer])
        run = subprocess.run(["env", "-i", str(master), *dirs, repr(duration_s), repr(step_s), *foot_parameters],
                             capture_output=True, text=True, timeout=600)
        if run.returncode != 0:
            raise RuntimeError(f"cosim_master exited with {run.returncode}: {run.stderr}")
    lines = run.stdout.strip().splitlines()
    assert tuple(lines[0].split(",")) == COLUMNS
    data = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
    out = {name: data[:, i] for i, name in enumerate(COLUMNS)}
    out["in_contact"] = out["in_contact"].astype(bool)
    out["returncode"] = run.returncode
    return out


def plot(run, path, reference=None):
    """GRF and leg load [N], COP [mm], shank angle [deg], hip height [mm] against time."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = run["time_s"]
    fig, axes = plt.subplots(4, 1, figsize=(7, 9), sharex=True)
    axes[0].plot(t, run["grf_vertical_N"], label="vertical GRF (foot FMU)")
    axes[0].plot(t, run["grf_horizontal_N"], label="horizontal GRF (foot FMU)")
    axes[0].plot(t, run["vertical_load_N"], "k--", lw=1, label="leg load on pylon, vertical (body FMU)")
    if reference is not None:
        axes[0].plot(reference["time_s"], reference["grf_vertical_N"], ":", color="grey",
                     label="vertical GRF, C master run")
    axes[0].set_ylabel("force [N]")
    contact = run["in_contact"]
    axes[1].plot(t[contact], run["cop_x_m"][contact] * 1e3, label="COP x")
    axes[1].plot(t, run["ankle_x_m"] * 1e3, "k--", lw=1, label="ankle x")
    axes[1].set_ylabel("x [mm]")
    axes[2].plot(t, np.degrees(run["pylon_angle_rad"]), label="shank angle from vertical (+ = hip behind ankle)")
    axes[2].set_ylabel("angle [deg]")
    axes[3].plot(t, run["hip_y_m"] * 1e3, label="hip height")
    axes[3].set_ylabel("y [mm]")
    axes[3].set_xlabel("time from heel strike [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    fig.suptitle("FootProsthesis.fmu + StanceBody.fmu: one stance, GRF from the body's dynamics")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)


def ripple(run, cutoff_hz: float = 20.0) -> tuple[float, float]:
    """The GRF's ripple over the loaded stance (leg force above 10 % of the peak GRF): the RMS
    of the vertical GRF minus its zero-phase low-pass at ``cutoff_hz`` [N], and the peak GRF [N]."""
    from scipy.signal import butter, filtfilt

    t, grf = run["time_s"], run["grf_vertical_N"]
    b, a = butter(2, cutoff_hz / (0.5 / float(t[1] - t[0])), "low")
    loaded = run["leg_force_N"] > 0.1 * grf.max()
    residual = (grf - filtfilt(b, a, grf))[loaded]
    return float(np.sqrt(np.mean(residual ** 2))), float(grf.max())


def main(argv=None) -> int:
    import argparse
    import time

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=0.8, help="longest run [s] (default 0.8; stops at take-off)")
    parser.add_argument("--step", type=float, default=0.005, help="communication step [s] (default 0.005)")
    parser.add_argument("--plot", default="lowerlimb.png", help="plot file (default lowerlimb.png)")
    parser.add_argument("--hysteresis", type=float, default=None,
                        help="the foot FMU's laminate loss (parameter hysteresis, 0-0.5; default its start value, 0.1; 0 for the thesis' lossless foot)")
    parser.add_argument("--sole-layer", default=None, choices=("none", "shoe", "mounts", "mounts-only"),
                        help="the foot FMU's sole layer (parameter sole_layer; default its start value, mounts; none for the thesis' bare foot)")
    args = parser.parse_args(argv)
    if not (args.duration > 0 and 0 < args.step <= args.duration):
        parser.error("--duration and --step must be > 0, with --step <= --duration")
    with tempfile.TemporaryDirectory(prefix="lowerlimb_") as scratch:
        foot_fmu, body_fmu = build_fmus(scratch)
        start = time.perf_counter()
        run = cosimulate_fmpy(foot_fmu, body_fmu, args.duration, args.step, args.hysteresis, args.sole_layer)
        wall_fmpy = time.perf_counter() - start
        start = time.perf_counter()
        c_run = cosimulate_c(foot_fmu, body_fmu, args.duration, args.step, hysteresis=args.hysteresis,
                             sole_layer=args.sole_layer)
        wall_c = time.perf_counter() - start
    same = all(np.array_equal(run[n], c_run[n]) for n in COLUMNS)
    t_end = run["time_s"][-1]
    print(f"stance of {t_end:.3f} s in {len(run['time_s']) - 1} steps of {args.step:g} s: "
          f"FMPy {wall_fmpy:.1f} s wall, C master {wall_c:.1f} s wall (exit code {c_run['returncode']})")
    print(f"peak vertical GRF {run['grf_vertical_N'].max():.0f} N "
          f"({run['grf_vertical_N'].max() / (9.81 * 80.0):.2f} body weights), "
          f"COP from {run['cop_x_m'][run['in_contact']].min() * 1e3:.0f} to "
          f"{run['cop_x_m'][run['in_contact']].max() * 1e3:.0f} mm, shank angle "
          f"{np.degrees(run['pylon_angle_rad'][0]):.1f} to {np.degrees(run['pylon_angle_rad'][-1]):.1f} deg")
    if len(run["time_s"]) > 12:
        rms, peak = ripple(run)
        print(f"GRF ripple (GRF minus its 20 Hz low-pass, loaded stance): RMS {rms:.0f} N, "
              f"{100 * rms / peak:.1f} % of the peak GRF")
    print(f"FMPy and C master runs identical: {same}")
    print(f"plot: {plot(run, args.plot, reference=c_run)}")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
