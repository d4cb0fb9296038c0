"""Wall time of the FootProsthesis FMU (``footenv fmu bench``): worker start, a 10 ms
``doStep`` over the reference stance against the same step taken directly on
:class:`footenv.model.FootModel`, the real-time factor, and FMU state save/restore.

The FMU is driven through FMPy's ``FMU2Slave`` (the native library in this
process, the model in its worker process); the direct steps run in this process.
"""

from __future__ import annotations

import shutil
import statistics
import tempfile
import time
from pathlib import Path


MAX_DO_STEPS = 3000     # steps × repeats of one benchmark: about a minute of 10 ms doSteps near real time


def _stance_inputs(n_steps: int, step_s: float):
    from footenv.protocols.stance_task import DEFAULT_BODY_WEIGHT_N, pylon_load_N
    from footenv.stance.stances import load_stance

    stance = load_stance()
    rows = []
    for k in range(n_steps):
        t = min(k * step_s, stance.duration_s)
        fx, fy = pylon_load_N(stance, t, DEFAULT_BODY_WEIGHT_N)
        rows.append((stance.interpolate(t)["pylon_angle_rad"], -fy, -fx))
    return rows


def measure(steps: int = 60, step_s: float = 0.01, repeats: int = 3, fidelity: str | None = None) -> dict:
    """Medians in ms (see module doc); ``real_time_factor`` = wall time / simulated time
    of the FMU's doSteps (< 1 is faster than real time). ``fidelity``: the FMU's fidelity
    parameter (None: its start value, the model's default)."""
    from footenv.common import validation as v
    steps, repeats = v.positive_int("steps", steps), v.positive_int("repeats", repeats)
    if steps * repeats > MAX_DO_STEPS:
        raise ValueError(f"steps = {steps}, repeats = {repeats}: {steps * repeats:,} doSteps, above the cap of "
                         f"{MAX_DO_STEPS:,} per benchmark (each a 10 ms step, about 10 ms of wall time or more)")
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    from footenv.physics.model import FootModel

    from .build import build_fmu
    from .slave import FootSlave

    inputs = _stance_inputs(steps, step_s)
    with tempfile.TemporaryDirectory(prefix="footenv_fmu_bench_") as tmp:
        path = build_fmu(Path(tmp) / "FootProsthesis.fmu")
        md = read_model_description(str(path))
        folder = extract(str(path))
        vr = {v.name: v.valueReference for v in md.modelVariables}
        start_ms, step_ms, direct_ms, save_ms, restore_ms, totals = [], [], [], [], [], []
        try:
            for _ in range(repeats):
                fmu = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier="FootProsthesis",
                                instanceName="bench")
                t0 = time.perf_counter()
                fmu.instantiate()
                start_ms.append((time.perf_counter() - t0) * 1e3)
                fmu.setupExperiment(startTime=0.0)
                fmu.enterInitializationMode()
                if fidelity is not None:
                    fmu.setString([vr["fidelity"]], [fidelity])
                fmu.setReal([vr["pylon_angle"]], [inputs[0][0]])
                fmu.exitInitializationMode()
                walls = []
                for k, row in enumerate(inputs):
                    fmu.setReal([vr["pylon_angle"], vr["vertical_load"], vr["horizontal_load"]], list(row))
                    t0 = time.perf_counter()
                    fmu.doStep(currentCommunicationPoint=k * step_s, communicationStepSize=step_s)
                    walls.append(time.perf_counter() - t0)
                step_ms.append(statistics.median(walls) * 1e3)
                totals.append(sum(walls))
                t0 = time.perf_counter()
                state = fmu.getFMUstate()
                save_ms.append((time.perf_counter() - t0) * 1e3)
                t0 = time.perf_counter()
                fmu.setFMUstate(state)
                restore_ms.append((time.perf_counter() - t0) * 1e3)
                fmu.freeFMUstate(state)
                fmu.terminate()
                fmu.freeInstance()
                # the same steps on the model directly, with the FMU's model arguments
                slave = FootSlave()
                if fidelity is not None:
                    slave.values["fidelity"] = fidelity
                model = FootModel(slave.values["design"], **slave.model_arguments())
                model.place(inputs[0][0])
                walls = []
                for angle, vertical, horizontal in inputs:
                    t0 = time.perf_counter()
                    FootSlave.advance(model, angle, vertical, horizontal, step_s)
                    walls.append(time.perf_counter() - t0)
                direct_ms.append(statistics.median(walls) * 1e3)
        finally:
            shutil.rmtree(folder, ignore_errors=True)
    do_step = statistics.median(step_ms)
    direct = statistics.median(direct_ms)
    from footenv.chain.fidelity import DEFAULT_FIDELITY

    return {"steps": steps, "step_s": step_s, "repeats": repeats, "fidelity": fidelity or DEFAULT_FIDELITY,
            "instantiate_ms": statistics.median(start_ms), "do_step_ms": do_step, "direct_step_ms": direct,
            "overhead_ratio": do_step / direct,
            "real_time_factor": statistics.median(totals) / (steps * step_s),
            "state_save_ms": statistics.median(save_ms),
            "state_restore_ms": statistics.median(restore_ms), "state_at_s": steps * step_s}
