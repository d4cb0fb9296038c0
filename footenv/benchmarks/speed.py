"""Benchmarks: wall time of every face for each fidelity preset, and each
preset's accuracy against the thesis chain at the reference solver settings.

Timings are medians of repeated runs on one process (one core). Accuracy is
measured, not assumed (:mod:`footenv.benchmarks.accuracy`): every preset is compared with
``thesis`` at the slowest, most accurate configuration the model offers (a
quarter of the stability limit as step, 40 solver iterations, contacts read on
every substep), on the contact replay of two stances, the bench tests, the
clamped compliances, the natural frequencies and the environment's scripted
policy. :func:`preset_study` maps accuracy against cost over chain
resolutions and inertia scalings, the study the presets were chosen from.
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from dataclasses import dataclass

import numpy as np

from ..chain.fidelity import FIDELITY_NAMES
from ..protocols.quasistatic import DEFAULT_DRAG_RATE_PER_S
from ..common import validation as v
from ..protocols.replay import replay
from .accuracy import REFERENCE_FIDELITY


def machine_info() -> dict:
    """CPU, Python and pymunk versions of this machine."""
    from ..physics import engine_versions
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
            **engine_versions(),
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


def truncated_stance(stance, duration_s: float):
    """The first ``duration_s`` of a stance (for quick runs and scaling studies)."""
    from ..stance.stances import StanceData
    keep = stance.time_s <= v.positive("duration_s", duration_s) + 1e-12
    if keep.sum() < 10:
        raise ValueError(f"duration_s = {duration_s}: keeps fewer than 10 samples")
    return StanceData(*(getattr(stance, f)[keep] for f in
                        ("time_s", "pylon_angle_rad", "grf_vertical_bw", "grf_ap_bw", "cop_fraction")),
                      synthetic=stance.synthetic, source=f"{stance.source} (first {duration_s} s)")


def bench_quasistatic(repeats: int, fidelity: str | None = None) -> dict:
    """Wall time of each bench test with the contact method (median of ``repeats``);
    also returns the last run's curves."""
    return bench_quasistatic_interleaved([fidelity], repeats)[fidelity]


def bench_quasistatic_interleaved(presets, repeats: int) -> dict:
    """Wall time of each bench test with the contact method at every preset in ``presets``
    (median of ``repeats``), and each preset's last curves, interleaved: each repeat runs each
    bench test once at every preset in turn, so that the presets' times (and their ratio, as
    ``quasistatic_max_s`` compares them) see the same machine. On a shared two-core machine
    single runs minutes apart scattered by up to 1.5× (BENCHMARKS.md). ``{preset: result}``."""
    from ..protocols.quasistatic import BENCH_TESTS, run_quasistatic
    presets = list(presets)
    times = {p: {n: [] for n in BENCH_TESTS} for p in presets}
    curves = {p: {} for p in presets}
    for _ in range(v.positive_int("repeats", repeats)):
        for name in BENCH_TESTS:
            for p in presets:
                start = time.perf_counter()
                curves[p][name] = run_quasistatic(name, method="contact", fidelity=p)
                times[p][name].append(time.perf_counter() - start)
    out = {}
    for p in presets:
        per_test = {n: {"median_s": statistics.median(t), "min_s": min(t), "max_s": max(t), "repeats": len(t)}
                    for n, t in times[p].items()}
        slowest = max(per_test, key=lambda n: per_test[n]["median_s"])
        out[p] = {"per_test": per_test, "slowest": slowest, "max_median_s": per_test[slowest]["median_s"],
                  "curves": curves[p], "interleaved_with": presets}
    return out


def bench_env(steps: int, repeats: int, seed: int = 0, fidelity: str | None = None) -> dict:
    """Environment steps per second with random actions."""
    import gymnasium as gym
    kwargs = {} if fidelity is None else {"fidelity": fidelity}
    rates = []
    for r in range(v.positive_int("repeats", repeats)):
        env = gym.make("footenv/FootStance-v0", **kwargs)
        env.reset(seed=seed + r)
        env.action_space.seed(seed + r)
        n = 0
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


def scripted_return(fidelity: str | None = None) -> dict:
    """Return of one episode of the scripted reference policy (``reference_action``)."""
    import gymnasium as gym
    kwargs = {} if fidelity is None else {"fidelity": fidelity}
    env = gym.make("footenv/FootStance-v0", **kwargs)
    env.reset(seed=0)
    total, steps, reason = 0.0, 0, None
    while True:
        _, reward, terminated, truncated, info = env.step(env.unwrapped.reference_action())
        total += reward
        steps += 1
        if terminated or truncated:
            reason = info.get("termination_reason") if terminated else None
            break
    env.close()
    return {"return": float(total), "steps": steps, "termination_reason": reason}


def bench_fmu(steps: int, repeats: int, fidelity: str | None = None) -> dict:
    """Cost of an FMU doStep at 10 ms against the same model step taken directly.

    The two are interleaved step by step on the same stance input so that
    machine load affects both alike. The FMU's ``fidelity`` parameter is set
    when ``fidelity`` is given (and the FMU has one).
    """
    import tempfile
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from footenv.fmu.build import build_fmu
    from ..physics.model import FootModel
    from ..protocols.stance_task import DEFAULT_BODY_WEIGHT_N, pylon_load_N
    from ..stance.stances import load_stance

    stance = load_stance()
    comm = 0.01
    with tempfile.TemporaryDirectory() as tmp:
        path = build_fmu(f"{tmp}/FootProsthesis.fmu")
        md = read_model_description(path)
        folder = extract(path, unzipdir=f"{tmp}/unzipped")
        vr = {var.name: var.valueReference for var in md.modelVariables}
        if fidelity is not None and "fidelity" not in vr:
            return {"fmu_do_step_ms": None, "note": "this FMU has no fidelity parameter"}
        ratios, fmu_ms, direct_ms = [], [], []
        for _ in range(v.positive_int("repeats", repeats)):
            fmu = FMU2Slave(guid=md.guid, unzipDirectory=folder,
                            modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
            fmu.instantiate()
            fmu.setupExperiment(startTime=0.0)
            if fidelity is not None:
                fmu.setString([vr["fidelity"]], [fidelity])
            fmu.setReal([vr["pylon_angle"]], [float(stance.pylon_angle_rad[0])])
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            model = FootModel("variflex", fidelity=fidelity, pylon="servo")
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
            "direct_step_ms": statistics.median(direct_ms), "steps": steps, "repeats": len(ratios),
            "real_time_factor": statistics.median(fmu_ms) / (comm * 1e3)}   # wall / simulated time


def _references(stances: dict, progress) -> dict:
    """The thesis chain at the reference solver settings: replays, bench tests, compliance, modes."""
    from .accuracy import REFERENCE_SOLVER, clamped_compliance_m_per_N
    from ..physics.model import FootModel
    from ..protocols.quasistatic import BENCH_TESTS, run_quasistatic
    limit = FootModel("variflex", fidelity=REFERENCE_FIDELITY).stability.stable_step_limit_s
    out = {"replay": {}, "quasistatic": {}}
    for name, stance in stances.items():
        progress(f"reference replay ({name})")
        out["replay"][name] = replay("contact", stance, fidelity=REFERENCE_FIDELITY, solver=REFERENCE_SOLVER)
    for test in BENCH_TESTS:
        progress(f"reference {test}")
        out["quasistatic"][test] = run_quasistatic(
            test, method="contact", fidelity=REFERENCE_FIDELITY, iterations=REFERENCE_SOLVER["iterations"],
            physics_step_s=REFERENCE_SOLVER["step_safety"] * limit)
    out["compliance"] = clamped_compliance_m_per_N(REFERENCE_FIDELITY)
    out["scripted"] = scripted_return(REFERENCE_FIDELITY)
    return out


def bench_preset(fidelity: str, references: dict, stances: dict, quick: bool, progress, qs: dict | None = None) -> dict:
    """Speed and accuracy figures of one preset (BENCHMARKS.md, the presets table)."""
    from .accuracy import (clamped_compliance_m_per_N, frequency_accuracy, replay_accuracy,
                           static_accuracy)
    repeats = 1 if quick else 3
    progress(f"{fidelity}: replay")
    runs = []
    replay_time = timed(lambda: runs.append(replay("contact", stances["reference"], fidelity=fidelity)), repeats)
    prescribed_time = timed(lambda: replay("prescribed-grf", stances["reference"], fidelity=fidelity), repeats)
    progress(f"{fidelity}: bench tests")
    if qs is None:           # the bench tests' times, unless measured already (interleaved)
        qs = bench_quasistatic(repeats, fidelity)
    qs = dict(qs)
    progress(f"{fidelity}: environment")
    env = bench_env(100 if quick else 500, repeats, fidelity=fidelity)
    progress(f"{fidelity}: FMU")
    fmu = bench_fmu(20 if quick else 100, repeats, fidelity=fidelity)
    accuracy = {name: replay_accuracy(runs[-1] if name == "reference" else
                                      replay("contact", stance, fidelity=fidelity),
                                      references["replay"][name])
                for name, stance in stances.items()}
    statics = static_accuracy(qs.pop("curves"), references["quasistatic"],
                              clamped_compliance_m_per_N(fidelity), references["compliance"])
    modes = frequency_accuracy(fidelity)
    scripted = scripted_return(fidelity)
    main = accuracy["reference"]
    fmu_step = fmu.get("fmu_do_step_ms")
    return {
        "env_steps_per_s": env["median_steps_per_s"],
        "replay_contact_s": replay_time["median_s"],
        "replay_prescribed_grf_s": prescribed_time["median_s"],
        "quasistatic_max_s": qs["max_median_s"],
        "fmu_step_s": None if fmu_step is None else fmu_step / 1e3,
        "grf_rms_percent_bw": main["grf_rms_percent_bw"],
        "grf_ap_rms_percent_bw": main["grf_ap_rms_percent_bw"],
        "deflection_rms_percent": main["deflection_rms_percent"],
        "cop_rms_percent_foot": main["cop_rms_percent_foot"],
        "ros_radius_error_percent": main["ros_radius_error_percent"],
        "frequency_error_percent": modes["frequency_error_percent"],
        "static_error_percent": statics["static_error_percent"],
        "k90_k20_error_percent": statics["k90_k20_error_percent"],
        "scripted_return": scripted["return"],
        "scripted_return_reference": references["scripted"]["return"],
        "physics_step_s": runs[-1].physics_step_s,
        "detail": {"replay_accuracy": accuracy, "statics": statics, "modes": modes, "quasistatic": qs,
                   "env": env, "fmu": fmu, "replay_contact": replay_time,
                   "replay_prescribed_grf": prescribed_time, "scripted": scripted},
    }


SPEED_KEYS = ("env_steps_per_s", "replay_contact_s", "replay_prescribed_grf_s", "quasistatic_max_s", "fmu_step_s")


def _default_foot_iterations(preset: str) -> int:
    """The pymunk iterations of the default foot at ``preset`` (the realistic configuration's own
    at ``standard`` and ``fast``, :mod:`footenv.chain.configurations`)."""
    from ..physics.settings import ModelSettings
    return ModelSettings.resolve(fidelity=preset).iterations


def _default_foot_pivot_correction(preset: str) -> float | None:
    """The pivot correction time constant [s] of the default foot at ``preset`` (None: Chipmunk's)."""
    from ..physics.settings import ModelSettings
    return ModelSettings.resolve(fidelity=preset).pivot_correction_s


def run_bench(quick: bool = False, progress: bool = True, presets=FIDELITY_NAMES) -> dict:
    """Every preset's speed and accuracy in one run (see BENCHMARKS.md).

    ``results`` keeps the earlier keys for the default preset: the wall times,
    the FMU/direct ratio and, as information, the largest-sample GRF and
    deflection differences against the reference (``*_error_percent``).
    With ``quick`` one repeat each and only the shipped stance; otherwise also
    the second (brisk) stance.
    """
    from ..chain.fidelity import DEFAULT_FIDELITY, PRESETS, resolve
    from ..physics.model import FootModel
    from ..stance.stances import load_stance, synthetic_brisk_stance
    presets = [resolve(p).name for p in presets]
    if REFERENCE_FIDELITY not in presets:
        presets.insert(0, REFERENCE_FIDELITY)     # the speed ratios need it
    stances = {"reference": load_stance()}
    if not quick:
        stances["brisk"] = synthetic_brisk_stance()
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=5 + len(stances) + 5 * len(presets), desc="bench", unit="task")

    def tick(label: str) -> None:
        if bar is not None:
            bar.set_postfix_str(label)
            bar.update(1)

    references = _references(stances, tick)
    tick("bench tests, presets interleaved")
    quasistatic = bench_quasistatic_interleaved(presets, 1 if quick else 3)
    out_presets = {}
    for name in presets:
        out_presets[name] = bench_preset(name, references, stances, quick, tick, quasistatic[name])
        out_presets[name]["settings"] = PRESETS[name].to_dict()
        # the solver iterations the default foot ran (its configuration's, where it names them)
        out_presets[name]["settings"]["iterations_run"] = _default_foot_iterations(name)
        out_presets[name]["settings"]["pivot_correction_s_run"] = _default_foot_pivot_correction(name)
        out_presets[name]["second_stance"] = ({k: out_presets[name]["detail"]["replay_accuracy"]["brisk"][k]
                                               for k in ("grf_rms_percent_bw", "deflection_rms_percent",
                                                         "cop_rms_percent_foot", "ros_radius_error_percent")}
                                              if "brisk" in stances else None)
    if bar is not None:
        bar.close()
    thesis = out_presets[REFERENCE_FIDELITY]
    for name, p in out_presets.items():
        p["speedup_vs_thesis"] = {}
        for key in SPEED_KEYS:
            a, b = p.get(key), thesis.get(key)
            if a is None or b is None:
                p["speedup_vs_thesis"][key] = None
            elif key == "env_steps_per_s":
                p["speedup_vs_thesis"][key] = a / b
            else:
                p["speedup_vs_thesis"][key] = b / a
    default = out_presets.get(DEFAULT_FIDELITY, out_presets[presets[-1]])
    results = {
        "replay_contact_s": default["replay_contact_s"],
        "replay_prescribed_grf_s": default["replay_prescribed_grf_s"],
        "quasistatic_max_s": default["quasistatic_max_s"],
        "env_steps_per_s": default["env_steps_per_s"],
        "fmu_overhead_ratio": default["detail"]["fmu"].get("median_ratio"),
        "deflection_error_percent": default["detail"]["replay_accuracy"]["reference"]["max_abs"]["deflection_percent_peak"],
        "grf_error_percent": default["detail"]["replay_accuracy"]["reference"]["max_abs"]["grf_percent_peak"],
    }
    from .accuracy import REFERENCE_SOLVER
    return {"machine": machine_info(), "quick": quick, "default_fidelity": DEFAULT_FIDELITY,
            "reference": {"fidelity": REFERENCE_FIDELITY, "solver": REFERENCE_SOLVER,
                          "stances": {k: s.source for k, s in stances.items()},
                          "replay_wall_time_s": {k: r.wall_time_s for k, r in references["replay"].items()}},
            "results": results, "presets": out_presets}


SCALING_COUNTS = ((6, 4), (16, 9), (32, 18), (64, 36))   # about 10, 25, 50, 100 segments


def _beam_static_error(n: int, law: str) -> float:
    """Tip-deflection error [%] of the n-segment beam from the static solver (exact
    statics of the lumped chain, which pymunk reproduces within 0.05 % for n <= 20)."""
    import dataclasses
    from ..design.designs import load_design
    from ..chain.geometry import build_geometry
    from ..chain.statics import solve_static
    from ..design.stiffness import second_moment_of_area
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


STUDY_JOINTS = ((13, 8), (10, 6), (9, 5), (7, 4), (6, 3), (5, 3), (5, 2), (4, 2), (3, 2))
STUDY_SHIFTS = (None, 0.02, 0.05)


def preset_study(joints=STUDY_JOINTS, shifts=STUDY_SHIFTS, progress: bool = True) -> dict:
    """Accuracy against cost over chain resolutions (keel, heel joints kept) and
    rotary-inertia scalings, on the contact replay of the shipped stance against
    the reference (thesis chain, reference solver). Each row: the physics step,
    the replay wall time, the gait-band errors, the frequency error and the
    clamped-compliance error."""
    from .accuracy import REFERENCE_SOLVER, clamped_compliance_m_per_N, replay_accuracy
    from ..design.designs import load_design
    from ..chain.fidelity import PRESETS, Fidelity, preset_geometry
    from ..chain.stability import natural_frequencies
    from ..stance.stances import load_stance
    stance = load_stance()
    reference = replay("contact", stance, fidelity=REFERENCE_FIDELITY, solver=REFERENCE_SOLVER)
    design = load_design("variflex")
    base = PRESETS[REFERENCE_FIDELITY]
    f0 = natural_frequencies(preset_geometry(design, base)[0])[:3]
    c0 = clamped_compliance_m_per_N(REFERENCE_FIDELITY)
    cases = [(j, sh) for j in joints for sh in shifts]
    iterator = cases
    if progress:
        from tqdm import tqdm
        iterator = tqdm(cases, desc="preset study", unit="case")
    rows = []
    for (keel, heel), shift in iterator:
        name = f"k{keel}h{heel}" + ("" if shift is None else f"-s{shift:g}")
        preset = Fidelity(name, (("keel", keel), ("heel", heel)), shift, base.step_safety, base.iterations,
                          base.contact_samples)
        geometry, _ = preset_geometry(design, preset)
        f = natural_frequencies(geometry)[:3]
        result = replay("contact", stance, fidelity=preset)
        acc = replay_accuracy(result, reference)
        comp = clamped_compliance_m_per_N(preset)
        rows.append({"name": name, "keel_joints": keel, "heel_joints": heel, "rotary_inertia_shift": shift,
                     "physics_step_s": result.physics_step_s, "replay_contact_s": result.wall_time_s,
                     "grf_rms_percent_bw": acc["grf_rms_percent_bw"],
                     "deflection_rms_percent": acc["deflection_rms_percent"],
                     "cop_rms_percent_foot": acc["cop_rms_percent_foot"],
                     "ros_radius_error_percent": acc["ros_radius_error_percent"],
                     "frequency_error_percent": float(np.max(np.abs(f / f0 - 1.0)) * 100),
                     "compliance_error_percent": max(100 * abs(comp[k] / c0[k] - 1) for k in c0)})
    return {"reference_replay_s": reference.wall_time_s, "rows": rows,
            "presets": {n: PRESETS[n].to_dict() for n in PRESETS}}


def scaling_study(counts=SCALING_COUNTS, replay_window_s: float = 0.25, progress: bool = True) -> list[dict]:
    """Cost and accuracy against the number of segments, re-segmenting the same silhouette
    (the thesis chain of each resolution, no inertia scaling)."""
    from ..design.designs import load_design, resegmented
    from ..chain.geometry import build_geometry
    from ..protocols.quasistatic import run_quasistatic
    from ..stance.stances import load_stance
    from ..chain.statics import solve_static
    from ..chain.stability import stability_estimate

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
        r = replay("contact", window, design=d, fidelity=REFERENCE_FIDELITY)
        # the bench test's drag must keep λ·dt small; coarse chains take long steps
        qs = run_quasistatic("toe20", method="contact", design=d, fidelity=REFERENCE_FIDELITY,
                             drag_rate_per_s=min(DEFAULT_DRAG_RATE_PER_S, 0.005 / est.default_step_s))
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
