"""Tests for the FootProsthesis FMU (footenv/fmu/) through FMPy: the build command, the
modelDescription, FMPy runs against the same run done directly on FootModel, status
codes and messages, FMU state save/restore and the instance lifecycle. The C-master
tests are in test_fmu_native.py. Every simulation here is a fraction of a second of stance."""

import argparse
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
if shutil.which("gcc") is None and shutil.which("cc") is None:
    pytest.skip("building the FMU's native library needs a C compiler (gcc or cc)", allow_module_level=True)

from fmpy import extract, read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import fmi2Error, fmi2Warning  # noqa: E402
from fmpy.simulation import instantiate_fmu  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

import footenv  # noqa: E402
from footenv.commands import fmu as fmu_command  # noqa: E402
from footenv.design import load_design  # noqa: E402
from footenv.fmu.interface import (SHIPPED_FOOT_BODIES, WORKER_TIMEOUT_DEFAULT_S,  # noqa: E402
                                   longest_honest_step_s)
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


# ------------------------------------------------------------------ build
def test_build_command_names_bad_destinations(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        _run_command(["build", "--out", str(tmp_path / "missing" / "foot.fmu")])
    with pytest.raises(ValueError, match="ending in .fmu"):
        _run_command(["build", "--out", str(tmp_path / "foot.zip")])


def test_build_to_a_file_name(tmp_path):
    from footenv.fmu.build import build_fmu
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
    expected["fidelity"] = ("parameter", "fixed", None)
    assert variables["fidelity"].start == "standard"
    expected["sole_layer"] = ("parameter", "fixed", None)
    # the realistic configuration's (footenv.chain.configurations), the default of the library too
    assert variables["sole_layer"].type == "String" and variables["sole_layer"].start == "mounts"
    expected["worker_timeout"] = ("parameter", "fixed", "s")
    assert float(variables["worker_timeout"].start) == WORKER_TIMEOUT_DEFAULT_S
    expected["hysteresis"] = ("parameter", "fixed", None)
    assert variables["hysteresis"].type == "Real" and float(variables["hysteresis"].start) == 0.1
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
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    assert "footenv" in md.description and "numpy, scipy and pymunk" in md.description


def test_model_structure_declares_no_direct_feedthrough(unpacked):
    """Outputs come from doStep with the inputs held over the step: no output depends
    directly on an input (no algebraic loop through the foot); at initialisation they
    depend on the pylon angle (the placement) and the parameters."""
    _, md = unpacked
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    assert [u.variable for u in md.outputs] == outputs
    assert all(u.dependencies == [] for u in md.outputs)
    initial = {u.variable.name: {d.name for d in u.dependencies} for u in md.initialUnknowns}
    parameters = {v.name for v in md.modelVariables if v.causality == "parameter"}
    assert set(initial) == {v.name for v in outputs}
    assert all(deps == parameters | {"pylon_angle"} for deps in initial.values())


def test_fmu_carries_the_footenv_code_and_no_python_library(fmu_file):
    import zipfile
    names = zipfile.ZipFile(fmu_file).namelist()
    assert "resources/footenv/physics/model.py" in names and "resources/footenv/data/designs/variflex.json" in names
    assert "binaries/linux64/FootProsthesis.so" in names
    assert not any("pythonfmu" in name for name in names)


# ------------------------------------------------------ FMPy vs direct
def test_fmpy_stance_run_matches_the_direct_model_run(fmu_file):
    signals = _stance_signals()
    result = simulate_fmu(str(fmu_file), start_time=0.0, stop_time=WINDOW_S, output_interval=COMM_STEP_S,
                          input=signals)
    direct = _direct_run(signals)
    assert np.allclose(result["time"], signals["time"])
    worst = {}
    for name in REAL_OUTPUTS:   # one model: the same numbers as FootModel
        scale = np.max(np.abs(direct[name]))
        worst[name] = float(np.max(np.abs(result[name] - direct[name])) / scale)
        assert worst[name] <= 1e-9, (name, worst[name])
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
    same steps, and the same foot as one 19.5 ms step: the FMU loses no time. The ideal foot
    (lossless and bare: its GRF rises past 100 N within the 19.5 ms, and no friction band blurs
    the comparison with the one long step)."""
    physics_step, comm_step, n = 7e-6, 1.3e-3, 15
    foot = Instance(unpacked, physics_step=physics_step, hysteresis=0.0, sole_layer="none")
    foot.initialise(pylon_angle=0.2)
    same_steps = FootModel("variflex", pylon="servo", physics_step_s=physics_step, configuration="ideal")
    one_step = FootModel("variflex", pylon="servo", physics_step_s=physics_step, configuration="ideal")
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
        assert any("steps only forward" in text for text in foot.errors())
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


def test_parameter_change_after_initialisation_is_an_error_and_the_instance_goes_on(unpacked):
    foot = Instance(unpacked)
    try:
        foot.initialise(pylon_angle=0.2)
        with pytest.raises(FMICallException) as failure:
            foot.set_parameters(young_modulus=30e9)
        assert failure.value.status == fmi2Error
        assert any("young_modulus is fixed" in text for text in foot.errors())
        foot.set(vertical_load=500.0)
        foot.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.005)
        assert foot.outputs()["in_contact"]
    finally:
        foot.close()


# ------------------------------------------------------------- errors
def test_non_finite_input_is_an_error_and_the_instance_goes_on(unpacked):
    """fmi2Error (not fmi2Fatal) naming the input and the value; the value is not taken,
    and the same instance keeps stepping with finite outputs."""
    foot = Instance(unpacked)
    try:
        foot.initialise(pylon_angle=0.2)
        for k, (name, value) in enumerate((n, x) for n in INPUTS for x in (math.nan, math.inf, -math.inf)):
            foot.set(pylon_angle=0.2, vertical_load=500.0, horizontal_load=0.0)
            with pytest.raises(FMICallException) as failure:
                foot.set(**{name: value})
            assert failure.value.status == fmi2Error
            assert f"input {name} = {value}" in foot.errors()[-1] and "finite" in foot.errors()[-1]
            foot.fmu.doStep(currentCommunicationPoint=k * 0.002, communicationStepSize=0.002)
            out = foot.outputs()
            assert all(math.isfinite(out[n]) for n in REAL_OUTPUTS)
        assert out["in_contact"]
    finally:
        foot.close()


@pytest.mark.parametrize("parameters, words", [
    ({"young_modulus": -1.0}, ("young_modulus", "-1.0", "must be > 0")),
    ({"design": "no-such-foot"}, ("'no-such-foot'", "unknown design", "variflex")),
    ({"design": "%s%n%d"}, ("'%s%n%d'", "unknown design")),   # not a printf format in the logger
    ({"design": "beam"}, ("'beam'", "wall base")),
])
def test_bad_parameter_is_an_error_and_reset_recovers(unpacked, parameters, words):
    foot = Instance(unpacked, **parameters)
    try:
        with pytest.raises(FMICallException) as failure:
            foot.initialise()
        assert failure.value.status == fmi2Error
        errors = foot.errors()
        assert errors and all(word in errors[0] for word in words), errors
        foot.fmu.reset()                     # the instance is usable: reset, then a good run
        foot.parameters = {}
        foot.initialise(pylon_angle=0.2)
        foot.set(vertical_load=500.0)
        foot.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.005)
        assert foot.outputs()["in_contact"]
    finally:
        foot.close()


def test_divergence_is_an_error_and_restoring_a_state_recovers(unpacked):
    foot = Instance(unpacked, physics_step=3e-4)   # ~20 times the stability limit
    try:
        foot.initialise()
        assert any(status == fmi2Warning and "stability limit" in text for status, text in foot.messages)
        saved = foot.fmu.getFMUstate()
        before = foot.outputs()
        foot.set(vertical_load=800.0)
        with pytest.raises(FMICallException) as failure:
            for k in range(10):
                foot.fmu.doStep(currentCommunicationPoint=k * 0.01, communicationStepSize=0.01)
        assert failure.value.status == fmi2Error
        assert any("diverged" in text for text in foot.errors())
        out = foot.outputs()
        assert all(math.isfinite(out[n]) for n in REAL_OUTPUTS)
        assert foot.fmu.getBooleanStatus(fmpy.fmi2.fmi2Terminated)
        with pytest.raises(FMICallException) as again:
            foot.fmu.doStep(currentCommunicationPoint=k * 0.01, communicationStepSize=0.01)
        assert again.value.status == fmi2Error and "diverged earlier" in foot.errors()[-1]
        foot.fmu.setFMUstate(saved)          # back to t = 0, where nothing had diverged
        assert foot.outputs() == before and not foot.fmu.getBooleanStatus(fmpy.fmi2.fmi2Terminated)
        foot.fmu.freeFMUstate(saved)
    finally:
        foot.close()


def test_state_restored_in_the_same_and_in_a_fresh_instance_repeats_the_run_bit_for_bit(unpacked):
    """Save at t = 30 ms, run on to 60 ms, restore, run again: the same outputs bit for
    bit; the serialised state, restored in a new instance, gives them too."""
    signals = _stance_signals(duration_s=0.06, step_s=0.005)

    def run(foot, first, last):
        rows = []
        for k in range(first, last):
            foot.set(**{n: float(signals[n][k]) for n in INPUTS})
            foot.fmu.doStep(currentCommunicationPoint=float(signals["time"][k]), communicationStepSize=0.005)
            rows.append(foot.outputs())
        return rows

    foot, fresh = Instance(unpacked), None
    try:
        foot.initialise(pylon_angle=float(signals["pylon_angle"][0]))
        run(foot, 0, 6)
        state = foot.fmu.getFMUstate()
        first = run(foot, 6, 12)
        foot.fmu.setFMUstate(state)
        assert run(foot, 6, 12) == first
        blob = foot.fmu.serializeFMUstate(state)
        fresh = Instance(unpacked)
        restored = fresh.fmu.deSerializeFMUstate(blob)
        fresh.fmu.setFMUstate(restored)
        assert run(fresh, 6, 12) == first
        assert first[-1]["in_contact"] and first[-1]["grf_vertical"] > 50.0
        with pytest.raises(FMICallException) as failure:    # not a state of this FMU
            fresh.fmu.deSerializeFMUstate(b"not a state")
        assert failure.value.status == fmi2Error
        broken = fresh.fmu.deSerializeFMUstate(blob[:len(blob) // 2])   # the right start, cut short
        with pytest.raises(FMICallException) as failure:
            fresh.fmu.setFMUstate(broken)
        assert failure.value.status == fmi2Error and "not a FootProsthesis FMU state" in fresh.errors()[-1]
        assert run(fresh, 12, 13)[0]["in_contact"]     # the instance kept its state and goes on
    finally:
        foot.close()
        if fresh is not None:
            fresh.close()


def test_missing_dependency_names_the_pip_command(fmu_file, tmp_path):
    """A Python without numpy, scipy and pymunk (a bare venv) as the worker's interpreter:
    instantiation fails with one message, through the FMI logger (once: not also on stderr),
    naming the interpreter and the exact pip command."""
    import venv
    bare = tmp_path / "bare venv"
    venv.EnvBuilder(with_pip=False, symlinks=True).create(bare)
    script = textwrap.dedent(f"""
        import shutil
        from fmpy import extract, read_model_description
        from fmpy.simulation import instantiate_fmu
        messages = []
        logger = lambda env, name, status, category, text: messages.append(text.decode())
        path = {str(fmu_file)!r}
        folder = extract(path)
        try:
            instantiate_fmu(folder, read_model_description(path), "CoSimulation", logger=logger)
        except Exception as exc:
            print("instantiate failed:", exc)
        shutil.rmtree(folder, ignore_errors=True)
        print("logged:", " | ".join(messages))
    """)
    env = {"PATH": "/usr/bin:/bin", "FOOTENV_FMU_PYTHON": str(bare / "bin" / "python")}
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, env=env)
    assert "instantiate failed" in run.stdout, run.stdout + run.stderr
    logged = run.stdout.split("logged:", 1)[1]
    command = f'"{bare / "bin" / "python"}" -m pip install "numpy>=1.24" "scipy>=1.10" "pymunk>=7"'
    assert "numpy, scipy, pymunk not found" in logged and command in logged, logged
    assert "numpy, scipy, pymunk not found" not in run.stderr, run.stderr


# ---------------------------------------------------------- lifecycle
def _children():
    """Process ids of this process's live (non-zombie) children and zombies, from /proc."""
    me = str(Path("/proc/self").resolve().name)
    found = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if fields[1] == me:
            found[int(stat.parent.name)] = fields[0]
    return found


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads /proc")
@pytest.mark.slow
def test_lifecycles_leave_no_worker_and_no_open_socket(unpacked):
    """Instantiate, initialise, step, terminate and free 6 times (every other one with an
    error): the same outputs every time, each worker ended and reaped, no socket left."""
    sockets = lambda: sum(1 for fd in Path("/proc/self/fd").iterdir()
                          if fd.exists() and "socket" in str(fd.readlink()))
    before_children, before_sockets = _children(), sockets()
    results = []
    for i in range(6):
        foot = Instance(unpacked)
        foot.initialise(pylon_angle=0.2)
        if i % 2:
            with pytest.raises(FMICallException):
                foot.set(vertical_load=math.nan)
        for k in range(2):
            foot.set(pylon_angle=0.2, vertical_load=500.0, horizontal_load=0.0)
            foot.fmu.doStep(currentCommunicationPoint=k * 0.001, communicationStepSize=0.001)
        results.append(foot.outputs())
        assert len(_children()) == len(before_children) + 1     # its worker
        foot.close()
        assert _children() == before_children and sockets() == before_sockets
    assert all(r == results[0] for r in results)
    assert results[0]["in_contact"]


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


def test_bench_command_reports_the_fmu_timings(tmp_path, capsys):
    """``footenv fmu bench`` runs (figures are measured, not checked: wall time is not
    asserted); the state it saved is restored by repeating the steps."""
    import json
    out = tmp_path / "fmu_bench.json"
    assert _run_command(["bench", "--steps", "3", "--repeats", "1", "--json", str(out)]) == 0
    r = json.loads(out.read_text())
    assert r["steps"] == 3 and r["state_at_s"] == pytest.approx(0.03)
    for key in ("instantiate_ms", "do_step_ms", "direct_step_ms", "real_time_factor", "state_restore_ms"):
        assert r[key] > 0.0, key
    assert "real-time factor" in capsys.readouterr().out
    with pytest.raises(ValueError, match="--steps 0"):
        _run_command(["bench", "--steps", "0"])


# ------------------------------------------------------------- FMI 3.0
@pytest.fixture(scope="module")
def fmu3_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fmu3")
    assert _run_command(["build", "--fmi-version", "3", "--out", str(folder)]) == 0
    return folder / "FootProsthesis.fmu"


def test_fmi3_fmu_validates_and_declares_the_same_interface(fmu3_file, unpacked):
    assert validate_fmu(str(fmu3_file)) == []
    md3, md2 = read_model_description(str(fmu3_file)), unpacked[1]
    assert md3.fmiVersion == "3.0" and md3.coSimulation.canGetAndSetFMUstate
    variables3 = {v.name: v for v in md3.modelVariables}
    assert variables3.pop("time").causality == "independent"
    for v2 in md2.modelVariables:
        v3 = variables3[v2.name]
        assert (v3.valueReference, v3.causality, v3.variability, v3.unit) == \
            (v2.valueReference, v2.causality, v2.variability, v2.unit), v2.name
    assert all(u.dependencies == [] for u in md3.outputs)


def test_fmi3_stance_run_matches_the_direct_model_and_the_fmi2_run(fmu3_file, fmu_file):
    signals = _stance_signals(duration_s=0.1)
    run3 = simulate_fmu(str(fmu3_file), start_time=0.0, stop_time=0.1, output_interval=COMM_STEP_S, input=signals)
    run2 = simulate_fmu(str(fmu_file), start_time=0.0, stop_time=0.1, output_interval=COMM_STEP_S, input=signals)
    direct = _direct_run(signals)
    for name in REAL_OUTPUTS:
        scale = np.max(np.abs(direct[name]))
        assert np.max(np.abs(run3[name] - direct[name])) / scale <= 1e-9, name
        assert np.array_equal(run3[name], run2[name]), name
    assert np.array_equal(run3["in_contact"], direct["in_contact"])


def test_fmi3_errors_and_state_restore(fmu3_file):
    """NaN input: fmi3Error, the instance goes on; a state saved, serialised and restored
    in the same and in a fresh instance repeats the steps bit for bit."""
    from fmpy.fmi3 import FMU3Slave
    md = read_model_description(str(fmu3_file))
    folder = extract(str(fmu3_file))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outputs = [vr[n] for n in REAL_OUTPUTS]
    messages = []
    logger = lambda env, status, category, message: messages.append((status, message.decode()))
    units = []
    try:
        def instance():
            fmu = FMU3Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier="FootProsthesis", instanceName="a")
            fmu.instantiate(logMessage=logger)
            units.append(fmu)
            return fmu

        def run(fmu, first, last):
            rows = []
            for k in range(first, last):
                fmu.setFloat64([vr["pylon_angle"], vr["vertical_load"], vr["horizontal_load"]], [0.2, 500.0, 0.0])
                fmu.doStep(currentCommunicationPoint=k * 0.005, communicationStepSize=0.005)
                rows.append(fmu.getFloat64(outputs) + [fmu.getBoolean([vr["in_contact"]])[0]])
            return rows

        foot = instance()
        foot.enterInitializationMode(startTime=0.0)
        foot.setFloat64([vr["pylon_angle"]], [0.2])
        foot.exitInitializationMode()
        with pytest.raises(FMICallException) as failure:
            foot.setFloat64([vr["vertical_load"]], [math.nan])
        assert failure.value.status == 3 and "vertical_load = nan" in messages[-1][1]
        run(foot, 0, 3)
        state = foot.getFMUState()
        first = run(foot, 3, 6)
        foot.setFMUState(state)
        assert run(foot, 3, 6) == first
        blob = foot.serializeFMUState(state)
        fresh = instance()
        fresh.setFMUState(fresh.deserializeFMUState(blob))
        assert run(fresh, 3, 6) == first and first[-1][-1]     # in contact
        assert fresh.getFloat64([0]) == [pytest.approx(0.03)]   # time
    finally:
        for fmu in units:
            fmu.terminate()
            fmu.freeInstance()
        shutil.rmtree(folder, ignore_errors=True)


def _fmu_equals_model(unpacked, angle, load, steps, **parameter):
    """Run the FMU with ``parameter`` and FootModel with the same keyword ``steps`` steps of
    5 ms under ``load`` at ``angle``; the last step's outputs of both."""
    foot = Instance(unpacked, **parameter)
    try:
        foot.initialise(pylon_angle=angle)
        model = FootModel(parameter.pop("design", "variflex"), pylon="servo", **parameter)
        model.place(angle)
        for k in range(steps):
            foot.set(pylon_angle=angle, vertical_load=load, horizontal_load=0.0)
            foot.fmu.doStep(currentCommunicationPoint=k * 0.005, communicationStepSize=0.005)
            model.set_pylon_angle(angle)
            model.set_pylon_force((0.0, -load))
            s = model.step(0.005)
        return foot.outputs(), s
    finally:
        foot.close()


def _refused_at_initialisation(unpacked, **parameter) -> str:
    """An FMU instance with a bad ``parameter``: initialising it is an fmi2Error and the
    instance resets; its first error message."""
    foot = Instance(unpacked, **parameter)
    try:
        with pytest.raises(FMICallException) as failure:
            foot.initialise()
        assert failure.value.status == fmi2Error
        message = foot.errors()[0]
        foot.fmu.reset()
        return message
    finally:
        foot.close()


def test_fidelity_parameter_selects_the_model_preset(unpacked):
    """The FMU's fidelity parameter is FootModel's ``fidelity``: a run at each non-default
    preset equals the direct model at that preset; an unknown name is an fmi2Error
    naming the presets, and the instance resets."""
    _, md = unpacked
    variables = {v.name: v for v in md.modelVariables}
    from footenv.chain import fidelity
    assert variables["fidelity"].start == fidelity.DEFAULT_FIDELITY
    for name in fidelity.FIDELITY_NAMES:
        if name == fidelity.DEFAULT_FIDELITY:
            continue
        out, s = _fmu_equals_model(unpacked, 0.2, 500.0, 3, fidelity=name)
        assert out["grf_vertical"] == pytest.approx(s.grf_vertical_N, rel=1e-9), name
        assert out["deflection_back"] == pytest.approx(s.deflection_m["back"], rel=1e-9), name
    message = _refused_at_initialisation(unpacked, fidelity="no-such-preset")
    assert "'no-such-preset'" in message and fidelity.DEFAULT_FIDELITY in message


def test_sole_layer_parameter_gives_the_shod_model(unpacked):
    """The FMU's sole_layer parameter is FootModel's ``sole_layer``: the shod FMU equals the
    shod model, step for step; an unknown layer is an fmi2Error naming the allowed ones."""
    out, s = _fmu_equals_model(unpacked, 0.1, 400.0, 4, sole_layer="shoe")
    assert out["grf_vertical"] == pytest.approx(s.grf_vertical_N, rel=1e-9)
    assert out["deflection_back"] == pytest.approx(s.deflection_m["back"], rel=1e-9)
    message = _refused_at_initialisation(unpacked, sole_layer="sandal")
    assert "'sandal'" in message and "shoe" in message


# ------------------------------------------------- a design's own material
STIFF_MODULUS_PA = 70e9      # a laminate stiffer than variflex's 55 GPa


@pytest.fixture(scope="module")
def stiff_design(tmp_path_factory) -> Path:
    """The variflex design with a 70 GPa laminate and twice its joint damping, as a design file."""
    from footenv.design import design_from_dict

    raw = json.loads((Path(footenv.__file__).parent / "data" / "designs" / "variflex.json").read_text())
    raw["name"] = "variflex-70GPa"
    raw["material"]["young_modulus_Pa"] = STIFF_MODULUS_PA
    raw["material"]["damping_Nms_per_rad"] *= 2.0
    design_from_dict(raw)                       # a valid design
    path = tmp_path_factory.mktemp("designs") / "variflex_70GPa.json"
    path.write_text(json.dumps(raw))
    return path


def _slave_run(steps, angle=0.1, load=600.0, **parameters):
    """A FootSlave with ``parameters`` stepped ``steps`` times 5 ms under ``load``; the slave."""
    from footenv.fmu.interface import BY_NAME
    from footenv.fmu.slave import FootSlave

    slave = FootSlave()
    slave.enter_initialization_mode()
    for name, value in parameters.items():
        slave.set(BY_NAME[name].type, [BY_NAME[name].vr], [value])
    slave.set("Real", [BY_NAME["pylon_angle"].vr], [angle])
    slave.exit_initialization_mode()
    for k in range(steps):
        slave.set("Real", [BY_NAME[n].vr for n in INPUTS], [angle, load, 0.0])
        slave.do_step(k * 0.005, 0.005)
    return slave


def _model_run(steps, design, angle=0.1, load=600.0, **arguments):
    model = FootModel(design, pylon="servo", **arguments)
    model.place(angle)
    for _ in range(steps):
        model.set_pylon_angle(angle)
        model.set_pylon_force((0.0, -load))
        s = model.step(0.005)
    return model, s


def test_design_parameter_keeps_the_design_files_own_modulus_and_damping(stiff_design):
    """A design file's own Young's modulus (70 GPa) and damping are the model's when the
    young_modulus and damping parameters are left at their start values (variflex's 55 GPa):
    the slave's model is FootModel(design) and its outputs equal that model's bit for bit;
    the stiffer laminate deflects less than variflex under the same load."""
    slave = _slave_run(4, design=str(stiff_design))
    model, s = _model_run(4, str(stiff_design))
    assert slave.model.young_modulus_Pa == model.young_modulus_Pa == STIFF_MODULUS_PA
    assert slave.model.damping == model.damping == 0.02
    assert slave.values["young_modulus"] == STIFF_MODULUS_PA and slave.values["damping"] == 0.02
    assert slave.values["grf_vertical"] == s.grf_vertical_N
    assert slave.values["deflection_back"] == s.deflection_m["back"]
    variflex = _slave_run(4)
    assert variflex.model.young_modulus_Pa == load_design("variflex").material.young_modulus_Pa
    assert abs(slave.values["deflection_back"]) < abs(variflex.values["deflection_back"])
    # the set-parameter record travels with the FMU state
    restored = type(slave)()
    restored.set_state(slave.get_state())
    assert restored.overridden == set() and restored.model.young_modulus_Pa == STIFF_MODULUS_PA


def test_young_modulus_set_by_the_master_replaces_the_design_files_own(stiff_design):
    """Setting young_modulus, even to its start value, replaces the design's modulus: the
    model is FootModel(design, young_modulus_Pa=55 GPa), the design's damping stays."""
    start = load_design("variflex").material.young_modulus_Pa
    slave = _slave_run(3, design=str(stiff_design), young_modulus=start)
    model, s = _model_run(3, str(stiff_design), young_modulus_Pa=start)
    assert slave.model.young_modulus_Pa == start and slave.model.damping == 0.02
    assert slave.values["deflection_back"] == s.deflection_m["back"]
    restored = type(slave)()
    restored.set_state(slave.get_state())
    assert restored.overridden == {"young_modulus"}
    slave.reset()
    assert slave.overridden == set() and slave.values["young_modulus"] == start


def test_built_fmus_run_a_design_file_at_its_own_modulus(unpacked, fmu3_file, stiff_design):
    """Through FMPy, FMI 2.0 and 3.0: the design file runs at its own 70 GPa (read back from
    young_modulus after initialisation) and its outputs equal FootModel(design)'s."""
    foot = Instance(unpacked, design=str(stiff_design))
    try:
        foot.initialise(pylon_angle=0.1)
        assert foot.fmu.getReal([foot.vr["young_modulus"]]) == [STIFF_MODULUS_PA]
    finally:
        foot.close()
    out, s = _fmu_equals_model(unpacked, 0.1, 600.0, 4, design=str(stiff_design))
    assert out["grf_vertical"] == s.grf_vertical_N
    assert out["deflection_back"] == s.deflection_m["back"]
    signals = np.array([(0.0, 0.1, 600.0, 0.0), (1.0, 0.1, 600.0, 0.0)],
                       dtype=[("time", float), ("pylon_angle", float), ("vertical_load", float),
                              ("horizontal_load", float)])
    # the thesis' lossless bare foot: 20 ms after the step load the default foot (friction and
    # mounts in its transient) deflects within 1 % at both moduli; the lossless one shows the
    # stiffer laminate
    result = simulate_fmu(str(fmu3_file), start_time=0.0, stop_time=0.02, output_interval=0.005,
                          input=signals, start_values={"design": str(stiff_design), "hysteresis": 0.0,
                                                       "sole_layer": "none"},
                          output=["deflection_back", "young_modulus"])
    _, s = _model_run(4, str(stiff_design), configuration="ideal")
    _, at_55GPa = _model_run(4, "variflex", configuration="ideal")
    assert result["young_modulus"][-1] == STIFF_MODULUS_PA
    # simulate_fmu's communication points are sums of steps: the same run within rounding
    assert result["deflection_back"][-1] == pytest.approx(s.deflection_m["back"], rel=1e-9)
    assert result["deflection_back"][-1] != pytest.approx(at_55GPa.deflection_m["back"], rel=0.01)


# ------------------------------------------------------------ wire protocol
def test_checked_in_wire_header_is_the_one_generated_from_the_op_table():
    """native/wire.h is exactly wire.c_header(), so the C library and the worker share the op
    codes; a header that drifted makes the build refuse to compile."""
    from footenv.fmu import wire

    assert wire.HEADER.read_text(encoding="utf-8") == wire.c_header()
    for op in wire.Op:
        assert f"OP_{op.name} = {op.value}," in wire.c_header()
    assert wire.request_format(wire.Op.DO_STEP) == "=ddi" and wire.reply_format(wire.Op.STATUS) == "=di"
    with pytest.raises(ValueError, match="not fixed-size"):
        wire.request_format(wire.Op.GET_REAL)


def test_build_refuses_a_wire_header_that_drifted(tmp_path):
    from footenv.fmu import wire

    drifted = tmp_path / "wire.h"
    drifted.write_text(wire.c_header().replace("OP_QUIT = 1", "OP_QUIT = 7"), encoding="utf-8")
    with pytest.raises(RuntimeError, match="python -m footenv.fmu.wire"):
        wire.check_header(drifted)
    wire.check_header()


# ------------------------------------------------------- no hangs, no wrong times
FMI3_LIBRARY = Path(footenv.__file__).resolve().parent / "fmu" / "native" / "footprosthesis3.c"


def test_default_worker_timeout_exceeds_the_longest_step_the_budget_allows():
    """No honest call reaches the default: a communication step at the work budget's cap takes
    about MAX_SUBSTEPS · SUBSTEP_COST_PER_BODY · bodies = 162 s for the shipped foot (its chain
    and the realistic configuration's mounts); the default is at least 4 times that."""
    assert SHIPPED_FOOT_BODIES == len(FootModel("variflex", pylon="servo").assembly.bodies) + \
        len(FootModel("variflex", pylon="servo").assembly.pad_bodies)
    assert WORKER_TIMEOUT_DEFAULT_S >= 4 * longest_honest_step_s()


class _Fmu3:
    """An FMPy FMU3Slave of the FMI 3.0 FMU with its log messages collected as (status, text)."""

    def __init__(self, fmu3_file):
        from fmpy.fmi3 import FMU3Slave
        self.md = read_model_description(str(fmu3_file))
        self.folder = extract(str(fmu3_file))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages = []
        self.fmu = FMU3Slave(guid=self.md.guid, unzipDirectory=self.folder, modelIdentifier="FootProsthesis",
                             instanceName="foot3")
        self.fmu.instantiate(logMessage=lambda env, status, category, message: self.messages.append(
            (status, message.decode())))

    def raw_do_step(self, t, h):
        """fmi3DoStep called directly (FMPy raises on an error and drops the out arguments):
        (status, terminateSimulation, lastSuccessfulTime)."""
        from ctypes import byref, c_bool, c_double
        event, terminate, early, last = c_bool(), c_bool(), c_bool(), c_double(math.nan)
        status = self.fmu.dll.fmi3DoStep(self.fmu.component, t, h, False, byref(event), byref(terminate),
                                         byref(early), byref(last))
        return status, terminate.value, last.value

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.folder, ignore_errors=True)


# short, but long enough for exitInitializationMode (the model's build) on a loaded machine
STOPPED_TIMEOUT_S = 5.0


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.slow
def test_a_stopped_worker_makes_do_step_fatal_within_worker_timeout(version, unpacked, fmu3_file):
    """SIGSTOP the worker: doStep returns Fatal after worker_timeout (5 s here), not never; the
    message names the timeout and how to raise it; the worker is killed and reaped."""
    before = _children()
    if version == 2:
        foot = Instance(unpacked, worker_timeout=STOPPED_TIMEOUT_S)
        foot.initialise()
        fmu, messages = foot.fmu, foot.messages
    else:
        foot = _Fmu3(fmu3_file)
        fmu, messages = foot.fmu, foot.messages
        fmu.enterInitializationMode(startTime=0.0)
        fmu.setFloat64([foot.vr["worker_timeout"]], [STOPPED_TIMEOUT_S])
        fmu.exitInitializationMode()
    try:
        (worker,) = set(_children()) - set(before)
        os.kill(worker, signal.SIGSTOP)
        started = time.monotonic()
        with pytest.raises(FMICallException) as failure:
            fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
        waited = time.monotonic() - started
        assert failure.value.status == 4        # fmi2Fatal / fmi3Fatal
        assert STOPPED_TIMEOUT_S <= waited < STOPPED_TIMEOUT_S + 2.0, waited
        fatal = [text for status, text in messages if status == 4][0]
        assert f"no reply to fmi{version}DoStep within worker_timeout = {STOPPED_TIMEOUT_S:g} s" in fatal
        assert "FOOTENV_FMU_TIMEOUT_S" in fatal
        assert worker not in _children()        # killed and reaped
    finally:
        fmu.freeInstance()           # all a Fatal instance allows
        if version == 3:
            shutil.rmtree(foot.folder, ignore_errors=True)


def test_worker_timeout_must_be_positive(unpacked):
    foot = Instance(unpacked)
    try:
        foot.fmu.setupExperiment(startTime=0.0)
        foot.fmu.enterInitializationMode()
        for bad, words in ((0.0, "> 0"), (-1.0, "> 0"), (math.inf, "finite number")):
            with pytest.raises(FMICallException) as failure:
                foot.set_parameters(worker_timeout=bad)
            assert failure.value.status == fmi2Error
            assert f"worker_timeout = {bad!r}" in foot.errors()[-1] and words in foot.errors()[-1]
        assert foot.fmu.getReal([foot.vr["worker_timeout"]]) == [WORKER_TIMEOUT_DEFAULT_S]
    finally:
        foot.close()


# physics_step 3e-4 s is ~20 times the stability limit: two steps of 10 µs (one substep each, below
# the limit) succeed, the third, of 10 ms in 34 substeps, diverges
DIVERGING_STEPS_S = (1e-5, 1e-5, 0.01)


def test_last_successful_time_after_a_diverged_step_is_the_previous_steps_end(unpacked, fmu3_file):
    """A step that diverges does not reach its end: fmi2GetRealStatus(fmi2LastSuccessfulTime)
    and fmi3DoStep's lastSuccessfulTime give the end of the last step that succeeded (20 µs),
    the time the outputs hold, not the failed step's end (10.02 ms)."""
    good_end = DIVERGING_STEPS_S[0] + DIVERGING_STEPS_S[1]
    foot = Instance(unpacked, physics_step=3e-4)
    try:
        foot.initialise()
        foot.set(vertical_load=800.0)
        foot.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=DIVERGING_STEPS_S[0])
        foot.fmu.doStep(currentCommunicationPoint=DIVERGING_STEPS_S[0], communicationStepSize=DIVERGING_STEPS_S[1])
        held = foot.outputs()
        with pytest.raises(FMICallException) as failure:
            foot.fmu.doStep(currentCommunicationPoint=good_end, communicationStepSize=DIVERGING_STEPS_S[2])
        assert failure.value.status == fmi2Error and "diverged" in foot.errors()[-1]
        assert foot.fmu.getRealStatus(fmpy.fmi2.fmi2LastSuccessfulTime) == good_end
        assert foot.outputs() == held and f"outputs keep the values of t = {good_end!r} s" in foot.errors()[-1]
    finally:
        foot.close()

    foot = _Fmu3(fmu3_file)
    try:
        foot.fmu.enterInitializationMode(startTime=0.0)
        foot.fmu.setFloat64([foot.vr["physics_step"]], [3e-4])
        foot.fmu.exitInitializationMode()
        foot.fmu.setFloat64([foot.vr["vertical_load"]], [800.0])
        t, results = 0.0, []
        for h in DIVERGING_STEPS_S:
            results.append(foot.raw_do_step(t, h))
            t = results[-1][2]
        assert [status for status, _, _ in results] == [0, 0, 3]
        assert results[1][2] == good_end and results[2][1]          # terminateSimulation
        assert results[2][2] == good_end                             # lastSuccessfulTime
        assert foot.fmu.getFloat64([0]) == [good_end]                # time, as the outputs
    finally:
        foot.close()


def _fmi3_functions() -> set:
    """The FMI 3.0 functions: those the FMI 3.0 library exports (it implements the whole API)."""
    text = FMI3_LIBRARY.read_text()
    names = set(re.findall(r"FMI3_EXPORT[^(;]*?\b(fmi3\w+)\s*\(", text))
    for kind in re.findall(r"^NO_VARIABLES\((\w+),", text, flags=re.M):
        names |= {f"fmi3Get{kind}", f"fmi3Set{kind}"}
    return names


def _fmi3_faults(vr):
    """FMI 3.0 calls that fail, as (call on the FMPy slave, FMI function the message must name)."""
    nan, t = math.nan, vr["time"]
    return [
        (lambda f: f.setFloat64([vr["vertical_load"]], [nan]), "fmi3SetFloat64"),
        (lambda f: f.setFloat64([t], [1.0]), "fmi3SetFloat64"),
        (lambda f: f.getFloat64([999]), "fmi3GetFloat64"),
        (lambda f: f.setFloat64([vr["young_modulus"]], [1e9]), "fmi3SetFloat64"),
        (lambda f: f.setBoolean([vr["in_contact"]], [True]), "fmi3SetBoolean"),
        (lambda f: f.doStep(currentCommunicationPoint=0.5, communicationStepSize=0.01), "fmi3DoStep"),
        (lambda f: f.doStep(currentCommunicationPoint=0.0, communicationStepSize=-0.01), "fmi3DoStep"),
        (lambda f: f.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e300), "fmi3DoStep"),
        (lambda f: f.exitInitializationMode(), "fmi3ExitInitializationMode"),
        (lambda f: f.setFMUState(f.deserializeFMUState(b"FOOTFMU7" + b"\0" * 8)), "fmi3SetFMUState"),
        (lambda f: f.setInt32([1], [1]), "fmi3SetInt32"),
    ]


def test_fmi3_messages_name_fmi3_functions(fmu3_file):
    """Each failing FMI 3.0 call's message starts with the function called, every function a
    message names is one fmi3.h declares, and none is an FMI 2.0 name."""
    known = _fmi3_functions()
    assert {"fmi3DoStep", "fmi3SetFloat64", "fmi3SetFMUState", "fmi3SetInt32"} <= known
    assert not {"fmi3SetReal", "fmi3SetupExperiment", "fmi3SetFMUstate"} & known
    foot = _Fmu3(fmu3_file)
    try:
        foot.fmu.enterInitializationMode(startTime=0.0)
        foot.fmu.exitInitializationMode()
        for call, function in _fmi3_faults(foot.vr):
            foot.messages.clear()
            with pytest.raises(FMICallException):
                call(foot.fmu)
            errors = [text for status, text in foot.messages if status >= 3]
            assert errors and errors[0].startswith(function + ":"), (function, errors)
            for text in errors:
                assert "fmi2" not in text, text
                assert set(re.findall(r"\bfmi3\w+", text)) <= known, text
    finally:
        foot.close()


def test_slave_messages_of_fmi3_name_no_fmi2_function():
    """The same without the library: FootSlave(fmi_version=3) in every phase."""
    from footenv.fmu.slave import FmiError, FootSlave
    from footenv.fmu.interface import BY_NAME
    known = _fmi3_functions()
    slave = FootSlave(fmi_version=3)
    messages = []
    calls = [lambda: slave.do_step(0.0, 0.01), lambda: slave.exit_initialization_mode(),
             lambda: slave.setup_experiment(False, 0.0, math.nan, False, 0.0),
             lambda: slave.get("Real", [999]), lambda: slave.set("Real", [BY_NAME["worker_timeout"].vr], [0.0]),
             lambda: slave.set_state(b"nonsense")]
    for call in calls:
        with pytest.raises(FmiError) as failure:
            call()
        messages.append(str(failure.value))
    slave.setup_experiment(False, 0.0, 0.0, False, 0.0)
    slave.enter_initialization_mode()
    slave.exit_initialization_mode()
    for call in (lambda: slave.setup_experiment(False, 0.0, 0.0, False, 0.0),
                 lambda: slave.set("Real", [BY_NAME["damping"].vr], [1.0]),
                 lambda: slave.do_step(0.0, math.nan)):
        with pytest.raises(FmiError) as failure:
            call()
        messages.append(str(failure.value))
    slave.terminate()
    with pytest.raises(FmiError) as failure:
        slave.set("Real", [BY_NAME["vertical_load"].vr], [1.0])
    messages.append(str(failure.value))
    for text in messages:
        assert "fmi2" not in text and re.findall(r"\bfmi3\w+", text), text
        assert set(re.findall(r"\bfmi3\w+", text)) <= known, text
