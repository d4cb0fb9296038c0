"""Benchmarks: wall time of every face against the thesis' figures, and the
accuracy of the default settings against the reference configuration.

Timings are medians of repeated runs on one process (one core). Accuracy is
measured, not assumed: the default settings are compared with the slowest,
most accurate configuration the model offers (``REFERENCE``: a quarter of the
stability limit as step, 40 solver iterations, contacts read on every substep,
unscaled inertia), over the stance replay in contact mode.
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from dataclasses import dataclass

import numpy as np

from .protocols.replay import replay
from . import validation as v

# the most accurate configuration of the model (see the module doc)
REFERENCE = {"step_safety": 0.25, "iterations": 40, "contact_samples": None, "inertia_scale": 1.0}


def machine_info() -> dict:
    """CPU, Python and pymunk versions of this machine."""
    import pymunk
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(),
            "pymunk": pymunk.version, "chipmunk": pymunk.chipmunk_version.split("-")[0],
            "numpy": np.__version__, "platform": platform.platform()}


def timed(fn, repeats: int) -> dict:
    """Median, min and max wall time [s] of ``fn()`` over ``repeats`` runs."""
    times = []
    for _ in range(v.positive_int("repeats", repeats)):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return {"median_s": statistics.median(times), "min_s": min(times), "max_s": max(times),
            "repeats": len(times)}


@dataclass
class SignalError:
    grf_error_percent: float          # max |ΔGRF| over loaded samples / peak GRF
    deflection_error_percent: float   # max over markers of max |Δdeflection| / peak |deflection|
    cop_error_mm: float

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def replay_error(result, reference) -> SignalError:
    """Errors of one contact replay against another run of the same stance."""
    applied = -np.array(reference.applied_vertical_N)
    loaded = applied > 0.2 * reference.body_weight_N
    g, g0 = np.array(result.grf_vertical_N), np.array(reference.grf_vertical_N)
    grf = float(np.max(np.abs(g - g0)[loaded]) / np.max(np.abs(g0)) * 100)
    defl = 0.0
    for key in ("back", "mid", "front"):
        d, d0 = np.array(result.deflection_m[key]), np.array(reference.deflection_m[key])
        defl = max(defl, float(np.max(np.abs(d - d0)) / np.max(np.abs(d0)) * 100))
    c = np.array([np.nan if x is None else x for x in result.cop_foot_m])
    c0 = np.array([np.nan if x is None else x for x in reference.cop_foot_m])
    cop = float(np.nanmax(np.abs(c - c0)[loaded]) * 1e3)
    return SignalError(grf, defl, cop)


def truncated_stance(stance, duration_s: float):
    """The first ``duration_s`` of a stance (for quick runs and scaling studies)."""
    from .stance import StanceData
    keep = stance.time_s <= v.positive("duration_s", duration_s) + 1e-12
    if keep.sum() < 10:
        raise ValueError(f"duration_s = {duration_s}: keeps fewer than 10 samples")
    return StanceData(*(getattr(stance, f)[keep] for f in
                        ("time_s", "pylon_angle_rad", "grf_vertical_bw", "grf_ap_bw", "cop_fraction")),
                      synthetic=stance.synthetic, source=f"{stance.source} (first {duration_s} s)")


def bench_quasistatic(repeats: int) -> dict:
    """Wall time of each bench test with the contact method (median of ``repeats``)."""
    from .protocols.quasistatic import BENCH_TESTS, run_quasistatic
    per_test = {name: timed(lambda name=name: run_quasistatic(name, method="contact"), repeats)
                for name in BENCH_TESTS}
    slowest = max(per_test, key=lambda n: per_test[n]["median_s"])
    return {"per_test": per_test, "slowest": slowest, "max_median_s": per_test[slowest]["median_s"]}


def bench_env(steps: int, repeats: int, seed: int = 0) -> dict:
    """Environment steps per second with random actions, default settings."""
    import gymnasium as gym
    rates = []
    for r in range(v.positive_int("repeats", repeats)):
        env = gym.make("footenv/FootStance-v0")
        env.reset(seed=seed + r)
        env.action_space.seed(seed + r)
        done, n = 0, 0
        start = time.perf_counter()
        while n < steps:
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            n += 1
            if terminated or truncated:
                env.reset()
        rates.append(n / (time.perf_counter() - start))
        env.close()
    return {"median_steps_per_s": statistics.median(rates), "min_steps_per_s": min(rates),
            "max_steps_per_s": max(rates), "steps": steps, "repeats": len(rates)}


def bench_fmu(steps: int, repeats: int) -> dict:
    """Cost of an FMU doStep at 10 ms against the same model step taken directly.

    The two are interleaved step by step on the same stance input so that
    machine load affects both alike.
    """
    import tempfile
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from footenv.fmu.build import build_fmu
    from .model import FootModel
    from .protocols.replay import pylon_load_N, DEFAULT_BODY_WEIGHT_N
    from .stance import load_stance

    stance = load_stance()
    comm = 0.01
    with tempfile.TemporaryDirectory() as tmp:
        path = build_fmu(f"{tmp}/FootProsthesis.fmu")
        md = read_model_description(path)
        folder = extract(path, unzipdir=f"{tmp}/unzipped")
        vr = {var.name: var.valueReference for var in md.modelVariables}
        ratios, fmu_ms, direct_ms = [], [], []
        for _ in range(v.positive_int("repeats", repeats)):
            fmu = FMU2Slave(guid=md.guid, unzipDirectory=folder,
                            modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
            fmu.instantiate()
            fmu.setupExperiment(startTime=0.0)
            fmu.setReal([vr["pylon_angle"]], [float(stance.pylon_angle_rad[0])])
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            model = FootModel("variflex", pylon="servo")
            model.place(float(stance.pylon_angle_rad[0]))
            t_fmu = t_direct = 0.0
            for k in range(steps):
                t1 = (k + 1) * comm
                angle = stance.interpolate(t1)["pylon_angle_rad"]
                fx, fy = pylon_load_N(stance, t1 - comm / 2, DEFAULT_BODY_WEIGHT_N)
                start = time.perf_counter()
                fmu.setReal([vr["pylon_angle"], vr["vertical_load"], vr["horizontal_load"]], [angle, -fy, -fx])
                fmu.doStep(currentCommunicationPoint=k * comm, communicationStepSize=comm)
                fmu.getReal([vr[n] for n in ("grf_vertical", "grf_horizontal", "cop_x", "deflection_back",
                                             "deflection_mid", "deflection_front", "pylon_moment",
                                             "ankle_x", "ankle_y")])
                t_fmu += time.perf_counter() - start
                start = time.perf_counter()
                model.set_pylon_angle(angle)
                model.set_pylon_force((fx, fy))
                model.step(comm)
                t_direct += time.perf_counter() - start
            fmu.terminate()
            fmu.freeInstance()
            fmu_ms.append(t_fmu / steps * 1e3)
            direct_ms.append(t_direct / steps * 1e3)
            ratios.append(t_fmu / t_direct)
    return {"median_ratio": statistics.median(ratios), "fmu_do_step_ms": statistics.median(fmu_ms),
            "direct_step_ms": statistics.median(direct_ms), "steps": steps, "repeats": len(ratios)}


def bench_accuracy(stance=None) -> dict:
    """Default settings against the reference configuration, contact replay."""
    solver = {k: REFERENCE[k] for k in ("step_safety", "iterations", "contact_samples")}
    ref = replay("contact", stance, solver=solver, inertia_scale=REFERENCE["inertia_scale"])
    default = replay("contact", stance)
    err = replay_error(default, ref)
    return {**err.to_dict(), "reference": dict(REFERENCE), "reference_wall_time_s": ref.wall_time_s,
            "stance_duration_s": default.time_s[-1]}


# the model's numerical settings before the performance work, for before/after tables
BASELINE_SOLVER = {"step_safety": 0.5, "iterations": 20, "contact_samples": None}


class solver_defaults:
    """Temporarily replace :attr:`FootModel.SOLVER_DEFAULTS` (every face uses them)."""

    def __init__(self, settings: dict):
        from .model import FootModel
        unknown = set(settings) - set(FootModel.SOLVER_DEFAULTS)
        if unknown:
            raise ValueError(f"solver defaults: unknown {sorted(unknown)}; "
                             f"allowed: {sorted(FootModel.SOLVER_DEFAULTS)}")
        self.settings = settings

    def __enter__(self):
        from .model import FootModel
        self.saved = dict(FootModel.SOLVER_DEFAULTS)
        FootModel.SOLVER_DEFAULTS = {**self.saved, **self.settings}
        return self

    def __exit__(self, *exc):
        from .model import FootModel
        FootModel.SOLVER_DEFAULTS = self.saved
        return False


def run_bench(quick: bool = False, progress: bool = True, baseline: bool = False) -> dict:
    """Every row of the benchmark table (see BENCHMARKS.md); with ``baseline``
    also the same rows with :data:`BASELINE_SOLVER`, in the same run."""
    out = _run_rows(quick, progress)
    if baseline:
        from .model import FootModel
        with solver_defaults(BASELINE_SOLVER):
            out["baseline"] = _run_rows(quick, progress, accuracy=True)
            out["baseline"]["solver_defaults"] = dict(FootModel.SOLVER_DEFAULTS)
    return out


def _run_rows(quick: bool, progress: bool, accuracy: bool = True) -> dict:
    from .model import FootModel
    from .stance import load_stance
    repeats = 1 if quick else 3
    stance = load_stance()
    accuracy_stance = stance           # the accuracy row is defined over the whole stance
    rows = [
        ("replay_contact", lambda: timed(lambda: replay("contact"), repeats)),
        ("replay_prescribed_grf", lambda: timed(lambda: replay("prescribed-grf"), repeats)),
        ("quasistatic", lambda: bench_quasistatic(repeats)),
        ("env", lambda: bench_env(100 if quick else 500, repeats)),
        ("fmu", lambda: bench_fmu(20 if quick else 100, repeats)),
        ("accuracy", lambda: bench_accuracy(accuracy_stance)),
    ]
    detail = {}
    iterator = rows
    if progress:
        from tqdm import tqdm
        iterator = tqdm(rows, desc="bench", unit="row")
    for name, fn in iterator:
        detail[name] = fn()
    results = {
        "replay_contact_s": detail["replay_contact"]["median_s"],
        "replay_prescribed_grf_s": detail["replay_prescribed_grf"]["median_s"],
        "quasistatic_max_s": detail["quasistatic"]["max_median_s"],
        "env_steps_per_s": detail["env"]["median_steps_per_s"],
        "fmu_overhead_ratio": detail["fmu"]["median_ratio"],
        "deflection_error_percent": detail["accuracy"]["deflection_error_percent"],
        "grf_error_percent": detail["accuracy"]["grf_error_percent"],
    }
    return {"machine": machine_info(), "quick": quick, "solver_defaults": dict(FootModel.SOLVER_DEFAULTS),
            "results": results, "detail": detail}


SCALING_COUNTS = ((6, 4), (16, 9), (32, 18), (64, 36))   # about 10, 25, 50, 100 segments


def _beam_static_error(n: int, law: str) -> float:
    """Tip-deflection error [%] of the n-segment beam from the static solver (exact
    statics of the lumped chain, which pymunk reproduces within 0.05 % for n <= 20)."""
    import dataclasses
    from .design import load_design
    from .geometry import build_geometry
    from .statics import solve_static
    from .stiffness import second_moment_of_area
    d = load_design("beam")
    d = dataclasses.replace(d.with_changes(segments={d.laminas[0].name: n}), stiffness_law=law)
    g = build_geometry(d)
    tip = g.segment(f"sr{n}").b
    load = 1000.0
    sol = solve_static(g, [(f"sr{n}", tuple(tip), (0.0, -load))], load_steps=1)
    deflection = -(sol.point(g.segment(f"sr{n}").body, tip)[1] - tip[1])
    lam = d.laminas[0]
    theory = load / (3 * d.material.young_modulus_Pa * second_moment_of_area(lam.width_m[0], lam.thickness_m[0]))
    return float(100 * (deflection - theory) / theory)


def scaling_study(counts=SCALING_COUNTS, replay_window_s: float = 0.15, progress: bool = True) -> list[dict]:
    """Cost and accuracy against the number of segments, re-segmenting the same silhouette."""
    from .design import load_design, resegmented
    from .geometry import build_geometry
    from .protocols.quasistatic import run_quasistatic
    from .stance import load_stance
    from .statics import solve_static
    from .stability import stability_estimate

    base = load_design("variflex")
    window = truncated_stance(load_stance(), replay_window_s)
    rows = []
    iterator = counts
    if progress:
        from tqdm import tqdm
        iterator = tqdm(counts, desc="scaling", unit="N")
    for keel, heel in iterator:
        d = resegmented(base, {"keel": keel, "heel": heel})
        g = build_geometry(d)
        est = stability_estimate(g, damping_Nms_per_rad=d.material.damping_Nms_per_rad)
        r = replay("contact", window, design=d)
        # the bench test's drag must keep λ·dt small; coarse chains take long steps
        qs = run_quasistatic("toe20", method="contact", design=d,
                             drag_rate_per_s=min(600.0, 0.005 / est.default_step_s))
        toe = g.segment(f"sr{keel}")
        heel_end = g.segment(f"sr{keel + heel}")
        toe_sol = solve_static(g, [(toe.name, tuple(toe.b), (0.0, 300.0))])
        heel_sol = solve_static(g, [(heel_end.name, tuple(heel_end.b), (0.0, 150.0))])
        n = keel + heel
        rows.append({
            "segments": n, "keel_segments": keel, "heel_segments": heel,
            "physics_step_s": est.default_step_s,
            "replay_wall_per_simulated_s": r.wall_time_s / window.duration_s,
            "replay_stance_estimate_s": r.wall_time_s / window.duration_s * load_stance().duration_s,
            "quasistatic_toe20_s": qs.wall_time_s,
            "toe20_deflection_at_max_m": float(qs.deflection_m[-1]),
            "toe_300N_deflection_m": float(np.linalg.norm(toe_sol.point(toe.body, toe.b) - toe.b)),
            "heel_150N_deflection_m": float(np.linalg.norm(heel_sol.point(heel_end.body, heel_end.b)
                                                           - heel_end.b)),
            "beam_error_percent_analytic": _beam_static_error(n, "analytic"),
            "beam_error_percent_fey_miller": _beam_static_error(n, "fey-miller"),
        })
    return rows
