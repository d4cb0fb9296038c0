"""Tests for the FootProsthesis FMU (fmu/): the build command, the modelDescription,
FMPy runs against the same run done directly on FootModel, error reporting and the
instance lifecycle. Every simulation here is a fraction of a second of stance."""

import argparse
import gc
import math
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pythonfmu")
fmpy = pytest.importorskip("fmpy")

from fmpy import extract, read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import fmi2Error, fmi2Warning  # noqa: E402
from fmpy.simulation import instantiate_fmu  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from footenv.commands import fmu as fmu_command  # noqa: E402
from footenv.design import load_design  # noqa: E402
from footenv.model import FootModel  # noqa: E402
from footenv.protocols.replay import DEFAULT_BODY_WEIGHT_N, pylon_load_N  # noqa: E402
from footenv.stance import load_stance  # noqa: E402

COMM_STEP_S = 0.01
WINDOW_S = 0.25          # heel strike into loading response of the reference stance
REAL_OUTPUTS = ("grf_vertical", "grf_horizontal", "cop_x", "deflection_back", "deflection_mid",
                "deflection_front", "pylon_moment", "ankle_x", "ankle_y")
INPUTS = ("pylon_angle", "vertical_load", "horizontal_load")


# ---------------------------------------------------------------- fixtures
def _run_command(argv):
    parser = argparse.ArgumentParser()
    fmu_command.add_arguments(parser)
    return fmu_command.run(parser.parse_args(argv))


@pytest.fixture(scope="module")
def fmu_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fmu")
    assert _run_command(["build", "--out", str(folder)]) == 0
    return folder / "FootProsthesis.fmu"


@pytest.fixture(scope="module")
def unpacked(fmu_file):
    folder = extract(str(fmu_file))
    yield folder, read_model_description(str(fmu_file))
    shutil.rmtree(folder, ignore_errors=True)


class Instance:
    """An FMU2Slave with FMI logging on; log messages collected as (status, text)."""

    def __init__(self, unpacked, **parameters):
        self.folder, self.md = unpacked
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages = []
        self._logger = lambda env, name, status, category, message: self.messages.append(
            (status, message.decode()))
        self.fmu = instantiate_fmu(self.folder, self.md, "CoSimulation", debug_logging=True,
                                   logger=self._logger)
        self.parameters = parameters

    def initialise(self, pylon_angle=0.0):
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.set_parameters(**self.parameters)
        self.set(pylon_angle=pylon_angle)
        self.fmu.exitInitializationMode()

    def set_parameters(self, **parameters):
        for name, value in parameters.items():
            if isinstance(value, str):
                self.fmu.setString([self.vr[name]], [value])
            else:
                self.fmu.setReal([self.vr[name]], [float(value)])

    def set(self, **inputs):
        self.fmu.setReal([self.vr[n] for n in inputs], list(inputs.values()))

    def outputs(self):
        values = self.fmu.getReal([self.vr[n] for n in REAL_OUTPUTS])
        out = dict(zip(REAL_OUTPUTS, values))
        out["in_contact"] = bool(self.fmu.getBoolean([self.vr["in_contact"]])[0])
        return out

    def errors(self):
        return [text for status, text in self.messages if status == fmi2Error]

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def _stance_signals(duration_s=WINDOW_S, step_s=COMM_STEP_S):
    """Reference-stance inputs on the communication grid, with the FMU's load signs:
    vertical_load = -Fy and horizontal_load = -Fx of the force on the pylon."""
    stance = load_stance()
    times = np.arange(0.0, duration_s + step_s / 2, step_s)
    rows = []
    for t in times:
        fx, fy = pylon_load_N(stance, t, DEFAULT_BODY_WEIGHT_N)
        rows.append((t, stance.interpolate(t)["pylon_angle_rad"], -fy, -fx))
    return np.array(rows, dtype=[("time", float)] + [(n, float) for n in INPUTS])


def _direct_run(signals, physics_step_s=None):
    """The same run on FootModel: the stance's pylon force and angle at the start of each
    step, held over it. Returns the outputs at every communication point."""
    stance = load_stance()
    model = FootModel("variflex", pylon="servo", physics_step_s=physics_step_s)
    model.place(float(signals["pylon_angle"][0]))
    records = [model.sensors()]
    times = signals["time"]
    for k in range(len(times) - 1):
        model.set_pylon_angle(stance.interpolate(times[k])["pylon_angle_rad"])
        model.set_pylon_force(pylon_load_N(stance, times[k], DEFAULT_BODY_WEIGHT_N))
        records.append(model.step(times[k + 1] - times[k]))
    out = {name: [] for name in REAL_OUTPUTS + ("in_contact",)}
    for s in records:
        out["grf_vertical"].append(s.grf_vertical_N)
        out["grf_horizontal"].append(s.grf_horizontal_N)
        out["cop_x"].append(s.cop_x_m if s.cop_x_m is not None else s.ankle_m[0])
        for key in ("back", "mid", "front"):
            out[f"deflection_{key}"].append(s.deflection_m[key])
        out["pylon_moment"].append(s.pylon_moment_Nm)
        out["ankle_x"].append(s.ankle_m[0])
        out["ankle_y"].append(s.ankle_m[1])
        out["in_contact"].append(s.in_contact)
    return {name: np.array(values) for name, values in out.items()}


def _rss_MB():
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    raise RuntimeError("no VmRSS in /proc/self/status")


# ------------------------------------------------------------------ build
def test_build_command_names_bad_destinations(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        _run_command(["build", "--out", str(tmp_path / "missing" / "foot.fmu")])
    with pytest.raises(ValueError, match="ending in .fmu"):
        _run_command(["build", "--out", str(tmp_path / "foot.zip")])


def test_build_to_a_file_name(tmp_path):
    from fmu.build import build_fmu
    path = build_fmu(tmp_path / "custom.fmu")
    assert path == tmp_path / "custom.fmu" and path.is_file()
    assert read_model_description(str(path)).coSimulation.modelIdentifier == "FootProsthesis"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["custom.fmu"]  # no temporary left


# --------------------------------------------------------- description
def test_fmpy_validation_reports_no_problems(fmu_file):
    assert validate_fmu(str(fmu_file)) == []


def test_model_description_declares_the_interface(unpacked):
    _, md = unpacked
    expected = {
        "pylon_angle": ("input", "continuous", "rad"),
        "vertical_load": ("input", "continuous", "N"),
        "horizontal_load": ("input", "continuous", "N"),
        "grf_vertical": ("output", "continuous", "N"),
        "grf_horizontal": ("output", "continuous", "N"),
        "cop_x": ("output", "continuous", "m"),
        "deflection_back": ("output", "continuous", "m"),
        "deflection_mid": ("output", "continuous", "m"),
        "deflection_front": ("output", "continuous", "m"),
        "pylon_moment": ("output", "continuous", "N.m"),
        "ankle_x": ("output", "continuous", "m"),
        "ankle_y": ("output", "continuous", "m"),
        "in_contact": ("output", "discrete", None),
        "young_modulus": ("parameter", "fixed", "Pa"),
        "damping": ("parameter", "fixed", "N.m.s/rad"),
        "design": ("parameter", "fixed", None),
        "physics_step": ("parameter", "fixed", "s"),
    }
    variables = {v.name: v for v in md.modelVariables}
    assert set(variables) == set(expected)
    for name, (causality, variability, unit) in expected.items():
        var = variables[name]
        assert (var.causality, var.variability, var.unit) == (causality, variability, unit), name
        assert var.description and len(var.description) > 20, name
    assert variables["design"].type == "String" and variables["design"].start == "variflex"
    material = load_design("variflex").material
    assert float(variables["young_modulus"].start) == material.young_modulus_Pa
    assert float(variables["damping"].start) == material.damping_Nms_per_rad
    assert md.coSimulation.canHandleVariableCommunicationStepSize
    assert "footenv" in md.description and "Python" in md.description


# ------------------------------------------------------ FMPy vs direct
def test_fmpy_stance_run_matches_the_direct_model_run(fmu_file):
    signals = _stance_signals()
    result = simulate_fmu(str(fmu_file), start_time=0.0, stop_time=WINDOW_S, output_interval=COMM_STEP_S,
                          input=signals)
    direct = _direct_run(signals)
    assert np.allclose(result["time"], signals["time"])
    worst = {}
    for name in REAL_OUTPUTS:
        scale = np.max(np.abs(direct[name]))
        worst[name] = float(np.max(np.abs(result[name] - direct[name])) / scale)
        assert worst[name] <= 0.01, (name, worst[name])
    assert np.array_equal(result["in_contact"], direct["in_contact"])
    print("\nFMPy vs direct, max |difference| / max |direct|:",
          ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))
    # the loads' signs: in (quasi-)equilibrium the GRF balances the load applied over the step
    loaded = signals["vertical_load"][:-1] > 100.0
    grf_v, grf_h = result["grf_vertical"][1:][loaded], result["grf_horizontal"][1:][loaded]
    load_v, load_h = signals["vertical_load"][:-1][loaded], signals["horizontal_load"][:-1][loaded]
    assert 0.85 < grf_v.mean() / load_v.mean() < 1.15
    assert 0.7 < grf_h.mean() / load_h.mean() < 1.3


def test_communication_step_that_is_not_a_multiple_of_the_physics_step(unpacked):
    """15 steps of 1.3 ms (185.7 physics steps each) give the model's own run with the
    same steps, and the same foot as one 19.5 ms step: the FMU loses no time."""
    physics_step, comm_step, n = 7e-6, 1.3e-3, 15
    foot = Instance(unpacked, physics_step=physics_step)
    foot.initialise(pylon_angle=0.2)
    same_steps = FootModel("variflex", pylon="servo", physics_step_s=physics_step)
    one_step = FootModel("variflex", pylon="servo", physics_step_s=physics_step)
    try:
        for model in (same_steps, one_step):
            model.place(0.2)
            model.set_pylon_angle(0.2)
            model.set_pylon_force((0.0, -600.0))
        for k in range(n):
            foot.set(pylon_angle=0.2, vertical_load=600.0, horizontal_load=0.0)
            foot.fmu.doStep(currentCommunicationPoint=k * comm_step, communicationStepSize=comm_step)
            s = same_steps.step(comm_step)
        whole = one_step.step(n * comm_step)
        out = foot.outputs()
        assert out["grf_vertical"] == pytest.approx(s.grf_vertical_N, rel=1e-9)
        assert out["deflection_back"] == pytest.approx(s.deflection_m["back"], rel=1e-9)
        assert out["grf_vertical"] > 100.0    # it did load the foot
        assert out["deflection_back"] == pytest.approx(whole.deflection_m["back"], rel=0.01)
        assert out["ankle_y"] == pytest.approx(whole.ankle_m[1], rel=1e-3)
        # the FMU kept the master's time: a step from any other time is refused
        with pytest.raises(FMICallException):
            foot.fmu.doStep(currentCommunicationPoint=(n - 1) * comm_step, communicationStepSize=comm_step)
        assert any("no rollback" in text for text in foot.errors())
    finally:
        foot.close()


def test_reset_restarts_from_the_start_values(unpacked):
    foot = Instance(unpacked, young_modulus=40e9)
    try:
        runs = []
        for attempt in range(2):
            foot.initialise(pylon_angle=0.3)
            for k in range(5):
                foot.set(pylon_angle=0.3, vertical_load=400.0, horizontal_load=-30.0)
                foot.fmu.doStep(currentCommunicationPoint=k * 0.005, communicationStepSize=0.005)
            runs.append(foot.outputs())
            foot.fmu.reset()
            # after fmi2Reset the parameters are back at their start values
            start_value = load_design("variflex").material.young_modulus_Pa
            assert foot.fmu.getReal([foot.vr["young_modulus"]])[0] == start_value
        assert runs[0] == runs[1]
        assert runs[0]["grf_vertical"] > 50.0
    finally:
        foot.close()


def test_parameter_change_after_initialisation_is_refused(unpacked):
    foot = Instance(unpacked)
    try:
        foot.initialise()
        with pytest.raises(FMICallException):
            foot.set_parameters(young_modulus=30e9)
        assert any("young_modulus is fixed" in text for text in foot.errors())
    finally:
        foot.close()


# ------------------------------------------------------------- errors
@pytest.mark.parametrize("name", INPUTS)
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_input_is_an_error_with_a_message(unpacked, name, value):
    foot = Instance(unpacked)
    try:
        foot.initialise()
        with pytest.raises(FMICallException) as failure:
            foot.set(**{name: value})
        assert failure.value.status >= fmi2Error
        assert any(f"input {name} = {value}" in text and "finite" in text for text in foot.errors())
        # the bad value was not taken: the instance still steps and its outputs are finite
        foot.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.002)
        out = foot.outputs()
        assert all(math.isfinite(out[n]) for n in REAL_OUTPUTS)
    finally:
        foot.close()


@pytest.mark.parametrize("parameters, words", [
    ({"young_modulus": -1.0}, ("young_modulus", "-1.0", "must be > 0")),
    ({"design": "no-such-foot"}, ("'no-such-foot'", "unknown design", "variflex")),
    ({"design": "%s%n%d"}, ("'%s%n%d'", "unknown design")),   # not a printf format in the logger
    ({"design": "beam"}, ("'beam'", "wall base")),
])
def test_bad_parameter_fails_initialisation_with_a_message(unpacked, parameters, words):
    foot = Instance(unpacked, **parameters)
    try:
        with pytest.raises(FMICallException) as failure:
            foot.initialise()
        assert failure.value.status >= fmi2Error
        errors = foot.errors()
        assert errors and all(word in errors[0] for word in words), errors
    finally:
        foot.close()


def test_divergence_inside_do_step_is_an_error_not_nan_outputs(unpacked):
    foot = Instance(unpacked, physics_step=3e-4)   # ~20 times the stability limit
    try:
        foot.initialise()
        assert any(status == fmi2Warning and "stability limit" in text for status, text in foot.messages)
        foot.set(vertical_load=800.0)
        with pytest.raises(FMICallException) as failure:
            for k in range(10):
                foot.fmu.doStep(currentCommunicationPoint=k * 0.01, communicationStepSize=0.01)
        assert failure.value.status >= fmi2Error
        assert any("diverged" in text for text in foot.errors())
        out = foot.outputs()
        assert all(math.isfinite(out[n]) for n in REAL_OUTPUTS)
        with pytest.raises(FMICallException):
            foot.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
        assert "diverged earlier" in foot.errors()[-1]
    finally:
        foot.close()


def test_missing_footenv_on_the_host_is_reported(fmu_file):
    script = textwrap.dedent(f"""
        import shutil
        import sys
        sys.modules["footenv"] = None      # as if footenv were not installed
        from fmpy import extract, read_model_description
        from fmpy.simulation import instantiate_fmu
        messages = []
        logger = lambda env, name, status, category, text: messages.append(text.decode())
        path = {str(fmu_file)!r}
        folder = extract(path)
        try:
            instantiate_fmu(folder, read_model_description(path), "CoSimulation",
                            debug_logging=True, logger=logger)
        except Exception as exc:
            print("instantiate failed:", exc)
        shutil.rmtree(folder, ignore_errors=True)
        print("logged:", " | ".join(messages))
    """)
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert "instantiate failed" in run.stdout, run.stdout + run.stderr
    logged = run.stdout.split("logged:", 1)[1]
    for text in (logged, run.stderr):
        assert "cannot import it" in text and "pip install footenv" in text, text


# ---------------------------------------------------------- lifecycle
def _live(kind):
    gc.collect()
    return sum(1 for obj in gc.get_objects() if type(obj).__name__ == kind)


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads VmRSS from /proc")
def test_fifty_lifecycles_in_one_process_do_not_leak_or_fail(unpacked):
    """Instantiate, initialise, step, terminate and free 50 times, every fifth with an
    error: every run gives the same outputs, no slave or model outlives its instance,
    and memory stays flat (one leaked FootModel per lifecycle would add ~0.5 MB each)."""
    results, rss = [], {}
    before = {kind: _live(kind) for kind in ("FootProsthesis", "FootModel", "Space")}
    for i in range(50):
        foot = Instance(unpacked)
        foot.initialise(pylon_angle=0.2)
        if i % 5 == 4:
            with pytest.raises(FMICallException):
                foot.set(vertical_load=math.nan)
        for k in range(2):
            foot.set(pylon_angle=0.2, vertical_load=500.0, horizontal_load=0.0)
            foot.fmu.doStep(currentCommunicationPoint=k * 0.001, communicationStepSize=0.001)
        results.append(foot.outputs())
        foot.close()
        if i in (24, 49):
            gc.collect()
            rss[i] = _rss_MB()
    assert all(r == results[0] for r in results)
    assert results[0]["in_contact"]
    assert {kind: _live(kind) for kind in before} == before
    growth_MB = rss[49] - rss[24]
    print(f"\nRSS growth over the last 25 lifecycles: {growth_MB:.2f} MB")
    assert growth_MB < 5.0


# ------------------------------------------------------------ example
def test_cosimulation_example_couples_the_foot_to_the_cop_controller(tmp_path, monkeypatch):
    """examples/cosim_fmpy.py: the controller FMU closes the loop on the foot FMU's COP."""
    import importlib.util

    monkeypatch.setattr(sys, "path", list(sys.path))      # the builder adds the example's folder
    monkeypatch.delitem(sys.modules, "cosim_fmpy", raising=False)  # and imports it by this name
    path = Path(__file__).resolve().parents[1] / "examples" / "cosim_fmpy.py"
    spec = importlib.util.spec_from_file_location("cosim_fmpy_example", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    foot_fmu, controller_fmu = example.build_fmus(tmp_path)
    assert validate_fmu(str(controller_fmu)) == []
    run = example.cosimulate(foot_fmu, controller_fmu, duration_s=0.3, step_s=COMM_STEP_S)
    loaded = run["in_contact"] & (run["time_s"] > 0.1)
    assert loaded.sum() >= 15
    # the controller reacts to the COP error and keeps the COP near its target
    assert np.ptp(run["pylon_angle_rad"]) > np.radians(1.0)
    error = np.abs(run["cop_x_m"] - run["cop_target_m"])[loaded]
    assert error.mean() < 0.015
    assert np.all(np.isfinite(run["grf_vertical_N"]))
    assert example.plot(run, tmp_path / "cosim.png").stat().st_size > 10_000
