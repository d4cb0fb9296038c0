"""Co-simulation with FMPy: the foot FMU coupled to a COP-feedback controller FMU.

Two FMI 2.0 co-simulation units are stepped by the
small master loop in :func:`cosimulate` (FMPy's ``FMU2Slave`` calls, fixed
communication step, outputs exchanged at every communication point):

* ``FootProsthesis.fmu`` (footenv's foot, ``footenv fmu build``) carries the body
  load of the synthetic reference stance on its pylon (80 kg body weight):
  ``vertical_load`` = vertical GRF, ``horizontal_load`` = AP GRF of the data.
* ``CopController.fmu``, built with PythonFMU from the :class:`CopController` class
  in this file, sets the foot's ``pylon_angle`` so that the measured centre of
  pressure follows a target: the reference stance's COP, mapped from heel end
  to toe end of the undeformed sole. It is a PI controller on the COP error
  ``e = cop_target - cop_x`` [m]:
  ``pylon_angle = angle_start - kp * e - ki * integral(e dt)``, integrating
  only while the foot is on the ground and not while the angle is saturated.
  A COP behind its target tilts the pylon forward (angle down), which rolls
  the COP toward the toe.

The plot (``--plot``, default ``cosim_fmpy.png``) shows the COP and its target,
the pylon angle the controller chose next to the reference stance's angle, and
the vertical GRF next to the applied load; the plot uses mm and degrees.

    python examples/cosim_fmpy.py [--duration 1.23] [--step 0.01] [--plot FILE] [--out-dir DIR]

Needs FMPy (footenv's ``fmu`` extra), PythonFMU for the controller (``pip install pythonfmu``;
footenv's ``dev`` extra has it, footenv itself does not use it), a C compiler and matplotlib. One
second of stance costs about 4 s of computer time.
"""

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Initial


class CopController(Fmi2Slave):
    """PI controller from the COP error [m] to the pylon angle [rad] (see module doc)."""

    description = ("PI controller: pylon angle [rad] from the centre-of-pressure error [m] of a foot; "
                   "example unit of footenv's examples/cosim_fmpy.py.")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.cop_x = 0.0
        self.cop_target = 0.0
        self.in_contact = False
        self.pylon_angle = 0.0
        self.kp = 0.5
        self.ki = 100.0
        self.angle_start = 0.0
        self.angle_min = -0.6
        self.angle_max = 0.6
        self._integral = 0.0
        for name, text in (("cop_x", "measured centre of pressure, world x [m]"),
                           ("cop_target", "target centre of pressure, world x [m]")):
            self.register_variable(Real(name, description=text, causality=Fmi2Causality.input,
                                        variability=Fmi2Variability.continuous))
        self.register_variable(Boolean("in_contact", description="the foot is on the ground (integrate only then)",
                                       causality=Fmi2Causality.input, variability=Fmi2Variability.discrete))
        self.register_variable(Real("pylon_angle", description="commanded pylon angle [rad]",
                                    causality=Fmi2Causality.output, variability=Fmi2Variability.continuous))
        for name, text in (("kp", "proportional gain [rad/m]"), ("ki", "integral gain [rad/(m.s)]"),
                           ("angle_start", "pylon angle with no error and no integral [rad]"),
                           ("angle_min", "smallest commanded angle [rad]"),
                           ("angle_max", "largest commanded angle [rad]")):
            self.register_variable(Real(name, description=text, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed, initial=Fmi2Initial.exact))

    def to_xml(self, model_options=None):
        """PythonFMU's modelDescription plus the ModelStructure/InitialUnknowns FMI 2.0 asks for."""
        from xml.etree.ElementTree import SubElement

        root = super().to_xml(model_options or {})
        structure = root.find("ModelStructure")
        initial = SubElement(structure, "InitialUnknowns")
        for unknown in structure.find("Outputs"):
            SubElement(initial, "Unknown", {"index": unknown.get("index")})
        return root

    def exit_initialization_mode(self):
        self._integral = 0.0
        self.pylon_angle = self._command(0.0)

    def _command(self, error_m: float) -> float:
        angle = self.angle_start - self.kp * error_m - self.ki * self._integral
        return min(self.angle_max, max(self.angle_min, angle))

    def do_step(self, current_time, step_size):
        error = self.cop_target - self.cop_x if self.in_contact else 0.0
        unclamped = self.angle_start - self.kp * error - self.ki * (self._integral + error * step_size)
        if self.angle_min < unclamped < self.angle_max:   # no wind-up while saturated
            self._integral += error * step_size
        self.pylon_angle = self._command(error)
        return True


def build_fmus(folder):
    """Build FootProsthesis.fmu and CopController.fmu into ``folder``; return their paths."""
    from pathlib import Path

    from pythonfmu import FmuBuilder

    from footenv.fmu.build import build_fmu

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    foot = build_fmu(folder / "FootProsthesis.fmu")
    controller = FmuBuilder.build_FMU(Path(__file__).resolve(), dest=folder / "CopController.fmu")
    return foot, Path(controller)


class _Unit:
    """One instantiated co-simulation FMU, with its variables by name."""

    def __init__(self, path, start_time, parameters):
        from fmpy import extract, read_model_description
        from fmpy.simulation import instantiate_fmu

        self.md = read_model_description(str(path))
        self.folder = extract(str(path))
        self.fmu = instantiate_fmu(self.folder, self.md, "CoSimulation")
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.fmu.setupExperiment(startTime=start_time)
        self.fmu.enterInitializationMode()
        self.set(**parameters)

    def set(self, **values):
        for name, value in values.items():
            if isinstance(value, bool):
                self.fmu.setBoolean([self.vr[name]], [value])
            else:
                self.fmu.setReal([self.vr[name]], [float(value)])

    def get(self, *names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def get_bool(self, name):
        return bool(self.fmu.getBoolean([self.vr[name]])[0])

    def close(self):
        import shutil

        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.folder, ignore_errors=True)


def cosimulate(foot_fmu, controller_fmu, duration_s, step_s, kp=0.5, ki=100.0, body_weight_N=None):
    """Run the coupled co-simulation; returns a dict of arrays (SI units) per channel.
    ``body_weight_N`` defaults to the stance replay's (80 kg)."""
    import numpy as np

    from footenv.model import FootModel
    from footenv.protocols.stance_task import DEFAULT_BODY_WEIGHT_N, sole_ends_x_m
    from footenv.stance import load_stance

    body_weight_N = DEFAULT_BODY_WEIGHT_N if body_weight_N is None else body_weight_N
    stance = load_stance()
    heel_x, toe_x = sole_ends_x_m(FootModel("variflex"))

    def stance_at(t):
        ref = stance.interpolate(min(t, stance.duration_s))
        target = heel_x + ref["cop_fraction"] * (toe_x - heel_x)
        return ref, target

    ref, target = stance_at(0.0)
    angle0 = ref["pylon_angle_rad"]
    foot = _Unit(foot_fmu, 0.0, {})
    controller = _Unit(controller_fmu, 0.0, {"kp": kp, "ki": ki, "angle_start": angle0})
    rows = []
    try:
        controller.set(cop_x=target, cop_target=target, in_contact=False)
        controller.fmu.exitInitializationMode()
        angle = controller.get("pylon_angle")[0]
        foot.set(pylon_angle=angle, vertical_load=ref["grf_vertical_bw"] * body_weight_N,
                 horizontal_load=ref["grf_ap_bw"] * body_weight_N)
        foot.fmu.exitInitializationMode()
        n_steps = int(round(duration_s / step_s))
        for k in range(n_steps):
            t = k * step_s
            ref, target = stance_at(t)
            cop_x, grf_v = foot.get("cop_x", "grf_vertical")
            contact = foot.get_bool("in_contact")
            angle = controller.get("pylon_angle")[0]
            load_v, load_h = ref["grf_vertical_bw"] * body_weight_N, ref["grf_ap_bw"] * body_weight_N
            rows.append((t, angle, ref["pylon_angle_rad"], cop_x, target, contact, grf_v, load_v))
            # exchange, then step both units over [t, t + step]
            foot.set(pylon_angle=angle, vertical_load=load_v, horizontal_load=load_h)
            controller.set(cop_x=cop_x, cop_target=target, in_contact=contact)
            foot.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step_s)
            controller.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step_s)
    finally:
        foot.close()
        controller.close()
    names = ("time_s", "pylon_angle_rad", "reference_angle_rad", "cop_x_m", "cop_target_m", "in_contact",
             "grf_vertical_N", "vertical_load_N")
    columns = list(zip(*rows))
    return {name: np.array(column) for name, column in zip(names, columns)}


def plot(run, path):
    """Three panels: COP and target [mm], pylon angle [deg], vertical GRF and load [N]."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    t = run["time_s"]
    fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    contact = run["in_contact"]
    axes[0].plot(t, run["cop_target_m"] * 1e3, "k--", label="target (reference stance COP)")
    axes[0].plot(t[contact], run["cop_x_m"][contact] * 1e3, label="measured COP (in contact)")
    axes[0].set_ylabel("COP x [mm]")
    axes[1].plot(t, np.degrees(run["reference_angle_rad"]), "k--", label="reference stance")
    axes[1].plot(t, np.degrees(run["pylon_angle_rad"]), label="controller output")
    axes[1].set_ylabel("pylon angle [deg]")
    axes[2].plot(t, run["vertical_load_N"], "k--", label="applied vertical load")
    axes[2].plot(t, run["grf_vertical_N"], label="vertical GRF (foot FMU)")
    axes[2].set_ylabel("force [N]")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    fig.suptitle("FootProsthesis.fmu + CopController.fmu, co-simulated with FMPy\n"
                 "load and targets from the SYNTHETIC reference stance")
    from footenv.plots import label_synthetic
    label_synthetic(fig)              # the load and the targets come from the synthetic stance
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main(argv=None) -> int:
    import argparse
    import tempfile
    import time

    import numpy as np

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=1.23,
                        help="simulated time [s] (default 1.23, the reference stance)")
    parser.add_argument("--step", type=float, default=0.01, help="communication step [s] (default 0.01)")
    parser.add_argument("--kp", type=float, default=0.5, help="proportional gain [rad/m] (default 0.5)")
    parser.add_argument("--ki", type=float, default=100.0, help="integral gain [rad/(m.s)] (default 100)")
    parser.add_argument("--plot", default="cosim_fmpy.png", help="plot file (default cosim_fmpy.png)")
    parser.add_argument("--out-dir", help="folder for the two FMUs (default: a temporary folder)")
    args = parser.parse_args(argv)
    if not (args.duration > 0 and args.step > 0 and args.step <= args.duration):
        parser.error("--duration and --step must be > 0, with --step <= --duration")
    with tempfile.TemporaryDirectory(prefix="cosim_fmpy_") as scratch:
        foot_fmu, controller_fmu = build_fmus(args.out_dir or scratch)
        start = time.perf_counter()
        run = cosimulate(foot_fmu, controller_fmu, args.duration, args.step, args.kp, args.ki)
        wall = time.perf_counter() - start
    loaded = run["in_contact"] & (run["vertical_load_N"] > 0.2 * run["vertical_load_N"].max())
    error_mm = (run["cop_x_m"] - run["cop_target_m"])[loaded] * 1e3
    print(f"co-simulated {args.duration:g} s in {len(run['time_s'])} steps of {args.step:g} s, "
          f"{wall:.1f} s wall")
    print(f"COP tracking error while loaded (> 20 % of peak load): RMS {np.sqrt(np.mean(error_mm ** 2)):.1f} mm, "
          f"max {np.max(np.abs(error_mm)):.1f} mm")
    chosen, reference = np.degrees(run["pylon_angle_rad"]), np.degrees(run["reference_angle_rad"])
    print(f"pylon angle chosen: {chosen.max():.1f} to {chosen.min():.1f} deg "
          f"(reference stance {reference.max():.1f} to {reference.min():.1f} deg)")
    print(f"plot: {plot(run, args.plot)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
