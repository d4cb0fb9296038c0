"""Stance replay: drive the foot through one stance phase of stance data.

Two modes:

``contact`` (default)
    The pylon angle is prescribed (servo), the body-weight load of the stance
    data is applied at the pylon load point (vertical, and optionally the AP
    component), and the foot meets the ground through contact. GRF and COP are
    outputs of the simulation. The load, its times and the foot frame come from
    :class:`footenv.protocols.stance_task.StanceTask`, the task the Gymnasium
    environment drives too; replay is its reference controller (the pylon
    angle of the data at the end of each step).
``prescribed-grf`` (the thesis' method, chapter 5)
    The ankle is fixed and the pylon angle prescribed; the GRF of the data is
    applied to the sole segments chosen by the data's COP, with the thesis'
    second strategy: each segment's share of the load ramps down over the last
    30 % of its dwell time while the next segment's ramps up, total unchanged.
    The loads are held over pieces of at most ``LOAD_STEP_S`` (2 ms), each
    control step split evenly, with the GRF and the shares taken at each piece's
    middle. Held over whole 10 ms control steps instead, the loads jump at 100 Hz,
    next to the foot's first mode (86.5 Hz at 55 GPa, 101 Hz at 75 GPa), and pump
    the nearly undamped foot: at 75 GPa its kinetic energy reached 4.0 J in late
    stance (4.9 J with ``--fidelity thesis``) and the toe still swung by 25 mm at the end of stance under 22 N. With
    2 ms pieces (500 Hz) it stays below 0.11 J at 55 GPa and 0.04 J at 75 GPa
    (``tests/test_replay.py``); 1 ms pieces give no less (0.15 / 0.07 J).

Both record, every control step: GRF, COP, the three marker deflections, joint
angles and the pylon moment (the servo's torque in ``contact`` mode; 0 in
``prescribed-grf`` mode, whose kinematic pylon has no servo); the roll-over
shape is fitted afterwards, and the joints' energy return over the stance
(:mod:`footenv.analysis.energy`) is computed from the recorded joint angles.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..analysis.energy import energy_return
from ..analysis.grf import grf_highpass
from ..analysis.rollover import (hansen_transform, refit_on_times, rollover_by_window, rollover_window, shared_window,
                                 window_sensitivity)
from ..chain.fidelity import DEFAULT_FIDELITY, Fidelity
from ..physics.budget import warn_long_run
from ..physics.model import FootModel, Sensors
from ..common.plausibility import check_body_weight
from ..chain.configurations import CONFIGURED, DEFAULT_CONFIGURATION
from ..chain.sole import resolve as resolve_sole_layer
from ..stance.stances import StanceData, validate_body_weight
from ..common import validation as v
from .stance_task import StanceTask, sole_ends_x_m, stance_data
# The stance task's pieces, documented from here too: replay(body_weight_N=DEFAULT_BODY_WEIGHT_N) and the tests.
from .stance_task import DEFAULT_BODY_WEIGHT_N, cop_in_foot_frame, pylon_load_N  # noqa: F401

MODES = ("contact", "prescribed-grf")
RAMP_FRACTION = 0.7  # §5: a segment's load starts to hand over at 70 % of its dwell time
LOAD_STEP_S = 0.002  # prescribed-grf: longest time a load is held constant (see the module doc)
SOLVER_OPTIONS = {"step_safety", "iterations", "contact_samples", "pivot_correction_s"}


@dataclass
class ReplayResult:
    mode: str
    design: str
    young_modulus_Pa: float
    damping_Nms_per_rad: float
    body_weight_N: float
    synthetic_data: bool
    data_source: str
    control_step_s: float
    physics_step_s: float
    fidelity: str = DEFAULT_FIDELITY
    structural_damping_ratio: float = 0.0
    sole_layer: dict | None = None      # the sole layer's parameters (footenv.chain.sole), None without one
    body_weight_source: str = "default"  # "given", the stance file's header, or "default" (80 kg)
    hysteresis: float = 0.0             # the laminate's loss fraction (footenv.physics.hysteresis)
    configuration: str = "custom"       # the named configuration the foot's settings are (footenv.chain.configurations)
    time_s: list = field(default_factory=list)
    pylon_angle_rad: list = field(default_factory=list)
    applied_vertical_N: list = field(default_factory=list)
    applied_horizontal_N: list = field(default_factory=list)
    grf_vertical_N: list = field(default_factory=list)
    grf_horizontal_N: list = field(default_factory=list)
    cop_m: list = field(default_factory=list)          # x of the COP [m], None without contact
    cop_reference_m: list = field(default_factory=list)   # reference COP, foot frame
    cop_foot_m: list = field(default_factory=list)        # simulated COP, foot frame
    ankle_m: list = field(default_factory=list)
    deflection_m: dict = field(default_factory=lambda: {"back": [], "mid": [], "front": []})
    joint_angles_rad: list = field(default_factory=list)
    pylon_moment_Nm: list = field(default_factory=list)
    lamina_contact: list = field(default_factory=list)
    ros: dict = field(default_factory=dict)
    energy: dict = field(default_factory=dict)        # energy return of the joints, see analysis.energy
    poses_m: list = field(default_factory=list)       # segment endpoints per step (record_poses)
    metrics: dict = field(default_factory=dict)
    wall_time_s: float = 0.0

    def to_dict(self) -> dict:
        out = dict(self.__dict__)
        out["joint_angles_rad"] = [list(map(float, q)) for q in self.joint_angles_rad]
        return out


def _record(result: ReplayResult, s: Sensors, applied: tuple[float, float], cop_ref: float,
            cop_foot: float | None) -> None:
    result.time_s.append(s.time_s)
    result.pylon_angle_rad.append(s.pylon_angle_rad)
    result.applied_horizontal_N.append(applied[0])
    result.applied_vertical_N.append(applied[1])
    result.grf_vertical_N.append(s.grf_vertical_N)
    result.grf_horizontal_N.append(s.grf_horizontal_N)
    result.cop_m.append(s.cop_x_m)
    result.cop_reference_m.append(cop_ref)
    result.cop_foot_m.append(cop_foot)
    result.ankle_m.append(list(s.ankle_m))
    for key in ("back", "mid", "front"):
        result.deflection_m[key].append(s.deflection_m[key])
    result.joint_angles_rad.append(s.joint_angles_rad)
    result.pylon_moment_Nm.append(s.pylon_moment_Nm)
    result.lamina_contact.append(bool(s.lamina_contact))


def sole_schedule(model: FootModel, stance: StanceData, times_s: np.ndarray) -> np.ndarray:
    """Weights (n_times x n_sole) of each sole segment in carrying the GRF (rows sum to 1).

    Strategy 2 of §5: the segment under the reference COP carries the load; over
    the last 30 % of its dwell its share ramps linearly to the next segment.
    """
    sole = model.geometry.sole
    if not sole:
        raise ValueError(f"design {model.design.name!r} has no sole_segments: prescribed-grf needs them")
    heel_x, toe_x = sole_ends_x_m(model)
    mids = np.array([model.geometry.segment(n).midpoint[0] for n in sole])
    order = np.argsort(mids)
    edges = np.concatenate([[heel_x], 0.5 * (mids[order][1:] + mids[order][:-1]), [toe_x]])
    cop_x = heel_x + stance.cop_fraction * (toe_x - heel_x)
    seg_at_sample = np.clip(np.searchsorted(edges, cop_x, side="right") - 1, 0, len(sole) - 1)
    # dwell runs over the data samples
    runs = []  # (segment rank, t_start, t_end)
    start = 0
    for i in range(1, len(seg_at_sample) + 1):
        if i == len(seg_at_sample) or seg_at_sample[i] != seg_at_sample[start]:
            t_end = stance.time_s[i] if i < len(seg_at_sample) else stance.time_s[-1]
            runs.append((int(seg_at_sample[start]), float(stance.time_s[start]), float(t_end)))
            start = i
    weights = np.zeros((len(times_s), len(sole)))
    for k, t in enumerate(times_s):
        for r, (rank, t0, t1) in enumerate(runs):
            if t0 <= t <= t1 or (r == len(runs) - 1 and t >= t0):
                ramp_start = t0 + RAMP_FRACTION * (t1 - t0)
                if r + 1 < len(runs) and t > ramp_start and t1 > ramp_start:
                    share = (t - ramp_start) / (t1 - ramp_start)
                    weights[k, order[rank]] += 1.0 - share
                    weights[k, order[runs[r + 1][0]]] += share
                else:
                    weights[k, order[rank]] += 1.0
                break
    return weights


def stance_body_weight(data: StanceData, body_weight_N: float | None = None) -> tuple[float, str]:
    """The body weight [N] a stance is replayed at, and where it came from.

    Given: that value; else the stance's own (``StanceData.body_weight_N``, from its
    file's header); else :data:`DEFAULT_BODY_WEIGHT_N`.
    """
    if body_weight_N is not None:
        return check_body_weight(validate_body_weight(body_weight_N)), "given"
    if data.body_weight_N is not None:
        return check_body_weight(data.body_weight_N), (
            f"the stance's own ({data.body_weight_source})" if data.body_weight_source else "the stance's own")
    return DEFAULT_BODY_WEIGHT_N, "default: 80 kg"


def replay(mode: str = "contact", stance: StanceData | str | None = None, *, design="variflex",
           fidelity: str | Fidelity | None = None, young_modulus_Pa: float | None = None, damping_Nms_per_rad: float | None = None,
           body_weight_N: float | None = None, include_ap: bool = True,
           control_step_s: float = 0.01, physics_step_s: float | None = None,
           inertia_scale: float = 1.0, record_poses: bool = False,
           solver: dict | None = None, stiffness_scale: dict[str, float] | None = None,
           lamina_contact: bool | None = None, structural_damping_ratio: float = 0.0,
           sole_layer=CONFIGURED, hysteresis=CONFIGURED, configuration: str = DEFAULT_CONFIGURATION,
           progress: bool = False) -> ReplayResult:
    """Replay one stance phase; see the module doc for the two modes.

    ``stiffness_scale`` multiplies joint stiffnesses by group (see :class:`FootModel`).
    ``lamina_contact`` switches keel-heel contact on or off (default: the design's,
    off for the shipped foot). ``structural_damping_ratio``: the laminate's damping
    ratio at the first mode (stiffness-proportional joint damping, :mod:`footenv.chain.damping`).
    ``configuration``: ``"realistic"`` (the default) or ``"ideal"`` (the thesis' lossless bare
    foot), :mod:`footenv.chain.configurations`; it sets the two below unless they are given.
    ``sole_layer``: a compliant, damped layer under the sole (a name of
    :data:`footenv.chain.sole.SOLE_LAYERS`, e.g. ``"mounts"`` or ``"shoe"``, a layer, or
    ``"none"``/None for the bare foot); mode ``prescribed-grf`` has no ground, so there the
    configuration's is none. ``hysteresis``: the laminate's rate-independent loss, friction
    in every joint (:mod:`footenv.physics.hysteresis`; 0 is off); its dissipation
    is in ``energy`` (``friction_loss_J``, ``dissipated_J``).

    ``body_weight_N``: the subject's weight the stance's GRF (in body weights) is scaled by;
    default the stance file's own (its ``# body_weight_N:`` header line, as ``footenv stance
    import`` writes it), else :data:`DEFAULT_BODY_WEIGHT_N` (80 kg). The result says which
    (``body_weight_source``).

    ``solver`` passes numerical settings to the model: any of ``step_safety``,
    ``iterations``, ``contact_samples``, ``pivot_correction_s`` (see :class:`footenv.model.FootModel`).
    """
    if solver is not None and not isinstance(solver, dict):
        raise ValueError(f"solver = {solver!r}: expected a dict of numerical settings "
                         f"(any of {', '.join(sorted(SOLVER_OPTIONS))}) or None")
    solver = dict(solver or {})
    unknown = set(solver) - SOLVER_OPTIONS
    if unknown:
        raise ValueError(f"solver: unknown option(s) {sorted(unknown)}; allowed: {sorted(SOLVER_OPTIONS)}")
    v.choice("mode", mode, MODES)
    if mode == "prescribed-grf" and sole_layer is not CONFIGURED and resolve_sole_layer(sole_layer) is not None:
        raise ValueError(f"sole_layer = {sole_layer!r}: a sole layer acts through ground contact, which "
                         "mode 'prescribed-grf' has none of (it applies the GRF to the laminas); use mode "
                         "'contact' or sole_layer 'none'")
    data = stance_data(stance)
    bw, bw_source = stance_body_weight(data, body_weight_N)
    task = StanceTask(data, bw, include_ap_load=include_ap, control_step_s=control_step_s)
    start = time.perf_counter()
    model = FootModel(design, fidelity=fidelity, young_modulus_Pa=young_modulus_Pa,
                      damping_Nms_per_rad=damping_Nms_per_rad,
                      pylon="servo" if mode == "contact" else "clamped", ground=(mode == "contact"),
                      physics_step_s=physics_step_s, inertia_scale=inertia_scale,
                      stiffness_scale=stiffness_scale, lamina_contact=lamina_contact,
                      structural_damping_ratio=structural_damping_ratio, sole_layer=sole_layer,
                      hysteresis=hysteresis, configuration=configuration, **solver)
    task.initialize_episode(model)
    warn_long_run("replay", data.duration_s, model.physics_step_s, len(model.bodies))   # before the run
    n_steps, times = task.n_steps, task.times_s
    heel_x, toe_x = task.foot_frame.heel_x_m, task.foot_frame.toe_x_m
    result = ReplayResult(mode, model.design.name, model.young_modulus_Pa, model.damping, bw,
                          data.synthetic, data.source, float(times[1] - times[0]), model.physics_step_s,
                          model.fidelity.name, model.structural_damping_ratio,
                          model.sole_layer.to_dict() if model.sole_layer is not None else None, bw_source,
                          model.hysteresis, model.configuration)
    step = float(times[1] - times[0])      # the control step as run (the stance in whole steps)
    pieces = max(1, int(math.ceil(step / LOAD_STEP_S - 1e-9))) if mode == "prescribed-grf" else 1
    fine = np.linspace(0.0, data.duration_s, n_steps * pieces + 1)
    weights = sole_schedule(model, data, fine) if mode == "prescribed-grf" else None
    sole = model.geometry.sole
    iterator = range(n_steps)
    if progress:
        from tqdm import tqdm
        iterator = tqdm(iterator, desc=f"replay ({mode})", unit="step")
    for k in iterator:
        t0, t1 = task.step_interval_s(k)
        if mode == "contact":
            applied = task.before_step(model, k, task.reference_pylon_angle_rad(t1))
            grf_applied = (-applied[0], -applied[1])
            s = model.step(t1 - t0)
        else:
            touched = False
            for i in range(k * pieces, (k + 1) * pieces):     # loads held over pieces of at most LOAD_STEP_S
                grf_piece = _stance_grf(task, 0.5 * (fine[i] + fine[i + 1]))
                _apply_sole_loads(model, sole, 0.5 * (weights[i] + weights[i + 1]), grf_piece)
                model.set_pylon_angle(task.reference_pylon_angle_rad(fine[i + 1]))
                s = model.step(fine[i + 1] - fine[i])
                touched = touched or s.lamina_contact
            w = 0.5 * (weights[k * pieces] + weights[(k + 1) * pieces])     # the step's, for the record
            grf_applied = _stance_grf(task, 0.5 * (t0 + t1))
            s = _with_applied_grf(model, s, sole, w, grf_applied)
            s.lamina_contact = touched                          # over the whole control step
        if mode == "prescribed-grf":
            cop_foot = float(np.dot(w, [model.geometry.segment(n).midpoint[0] for n in sole]) / np.sum(w))
        else:
            cop_foot = cop_in_foot_frame(model, s.cop_x_m)
        cop_ref = task.reference(t1)[0]
        _record(result, s, (-grf_applied[0], -grf_applied[1]), cop_ref, cop_foot)
        if record_poses:
            result.poses_m.append(model.segment_endpoints().tolist())
    result.wall_time_s = time.perf_counter() - start
    _finish(result, model, data, heel_x, toe_x)
    return result


def _stance_grf(task: StanceTask, t: float) -> tuple[float, float]:
    """The stance's GRF (x, y) [N] on the foot at time ``t``: the opposite of the body load."""
    fx, fy = task.body_load_N(t)
    return (-fx, -fy)


def _apply_sole_loads(model: FootModel, sole, weights, grf) -> None:
    """The GRF shared over the sole segments by ``weights``, at their midpoints."""
    fx, fy = grf
    for name, share in zip(sole, weights):
        if share > 0.0:      # at most two segments share the load at a time
            seg = model.geometry.segment(name)
            model.set_load(name, name, tuple(seg.midpoint), (fx * share, fy * share))
        else:
            model.remove_load(name)


def _with_applied_grf(model: FootModel, s: Sensors, sole, weights, grf) -> Sensors:
    """In prescribed-grf mode the GRF is an input: report it, and its COP on the moving sole."""
    xs = []
    for name in sole:
        xs.append(model.to_world(name, model.geometry.segment(name).midpoint)[0])
    s.grf_vertical_N, s.grf_horizontal_N = grf[1], grf[0]
    s.cop_x_m = float(np.dot(weights, xs) / np.sum(weights)) if np.sum(weights) > 0 else None
    s.in_contact = True
    return s


REFERENCE_WINDOW_RULE = ("the roll-over window rule applied to the stance's reference COP and load instead "
                         "of the simulated ones: the same part of stance for every foot replayed on that "
                         "stance and body weight")


def _on_reference_window(result: ReplayResult, model: FootModel, ankle, angle, applied, foot_length_m) -> dict:
    """The roll-over fit on the reference window (``REFERENCE_WINDOW_RULE``): a window that does
    not depend on the foot, so that runs made apart (a sweep's cases) compare on one window."""
    window = rollover_window(result.time_s, result.cop_reference_m, applied / result.body_weight_N,
                             foot_length_m=foot_length_m)
    cop = np.array([np.nan if c is None else c for c in result.cop_m], dtype=float)
    sl = slice(window.start, window.end + 1)
    ok = np.isfinite(cop[sl])          # samples of the window where the simulated foot has a COP
    t = np.asarray(result.time_s, dtype=float)[sl][ok]
    if t.size >= 3:
        x, y = hansen_transform(cop[sl][ok], model.ground_height_m, ankle[sl, 0][ok], ankle[sl, 1][ok],
                                np.asarray(angle)[sl][ok])
        points = np.column_stack([x, y])
    if t.size < 3:
        raise ValueError(f"the reference window ({window.start_time_s:.3f}-{window.end_time_s:.3f} s) holds "
                         f"{t.size} samples with a simulated COP: a roll-over fit needs at least 3")
    return {"reference_window": {"start_time_s": window.start_time_s, "end_time_s": window.end_time_s,
                                 "points": int(t.size), "rule": REFERENCE_WINDOW_RULE},
            "reference_window_fit": refit_on_times(points, t, window.start_time_s, window.end_time_s)}


def _finish(result: ReplayResult, model: FootModel, data: StanceData, heel_x: float, toe_x: float) -> None:
    grf = np.array(result.grf_vertical_N)
    applied = -np.array(result.applied_vertical_N)
    has_cop = np.array([c is not None for c in result.cop_m])
    loaded = has_cop & (applied > 0.2 * result.body_weight_N)
    metrics = {}
    if loaded.sum() >= 3:
        angle = np.array(result.pylon_angle_rad)
        ankle = np.array(result.ankle_m)
        try:
            window = rollover_window(result.time_s, result.cop_m, applied / result.body_weight_N,
                                     foot_length_m=toe_x - heel_x)
            shape = rollover_by_window(window, result.cop_m, model.ground_height_m, ankle[:, 0],
                                       ankle[:, 1], angle)
            result.ros = shape.to_dict()
            result.ros["time_s"] = [float(t) for t in result.time_s[window.start:window.end + 1]]
            result.ros.update(_on_reference_window(result, model, ankle, angle, applied, toe_x - heel_x))
        except ValueError as exc:        # too few progressing samples: no shape, and why
            result.ros = {}
            metrics["ros_note"] = str(exc)
        cop_foot = np.array([c if c is not None else np.nan for c in result.cop_foot_m])
        err = cop_foot[loaded] - np.array(result.cop_reference_m)[loaded]
        metrics["cop_rmse_percent_foot"] = float(100 * np.sqrt(np.mean(err**2)) / (toe_x - heel_x))
    if result.mode == "contact":
        mask = applied > 0.2 * result.body_weight_N
        metrics["grf_vertical_rms_error_N"] = float(np.sqrt(np.mean((grf[mask] - applied[mask]) ** 2)))
        metrics["grf_vertical_rms_error_percent_bw"] = 100 * metrics["grf_vertical_rms_error_N"] / result.body_weight_N
        metrics["grf_vertical_mean_ratio"] = float(np.mean(grf[mask]) / np.mean(applied[mask]))
        # at quasi-static equilibrium the ground carries the load plus the foot's weight
        weight = model.total_mass_kg * model.gravity_m_s2
        metrics["foot_weight_N"] = weight
        metrics["grf_vertical_mean_ratio_with_weight"] = float(np.mean(grf[mask]) / np.mean(applied[mask] + weight))
        try:   # smoothness: the GRF's content above 30 Hz during loaded stance (footenv.analysis.grf)
            hp = grf_highpass(result.time_s, grf, applied, result.body_weight_N)
            metrics["grf_highpass_rms_percent_bw"] = hp.rms_percent_bw
            metrics["grf_highpass_peak_percent_bw"] = hp.peak_percent_bw
        except ValueError as exc:     # e.g. a control step too long for a 30 Hz high-pass
            metrics["grf_highpass_note"] = str(exc)
    metrics["rocker_effect"] = _rocker(result, data)
    metrics["lamina_contact_fraction"] = float(np.mean(result.lamina_contact))
    metrics["foot_heel_x_m"], metrics["foot_toe_x_m"] = heel_x, toe_x
    result.metrics = metrics
    # the placed foot is undeformed at t = 0
    times = [0.0, *result.time_s]
    angles = np.vstack([np.zeros(len(model.geometry.joints)), np.array(result.joint_angles_rad)])
    k = [j.stiffness_Nm_per_rad for j in model.geometry.joints]
    result.energy = energy_return(times, angles, k, model.joint_damping_Nms_per_rad,
                                  model.joint_friction_Nm).to_dict()


def _rocker(result: ReplayResult, data: StanceData) -> dict:
    """Signs of the marker deflections under heel load and under forefoot load.

    The real foot's rocker effect (§5.2): under heel load FootBack approaches the
    pylon (negative deflection) while FootFront moves away (positive); under
    forefoot load the reverse.
    """
    t = np.array(result.time_s)
    cop_fraction = np.interp(t, data.time_s, data.cop_fraction)
    back, front = np.array(result.deflection_m["back"]), np.array(result.deflection_m["front"])
    heel = cop_fraction < 0.35
    fore = cop_fraction > 0.7
    out = {"heel_back_mean_m": float(back[heel].mean()) if heel.any() else None,
           "heel_front_mean_m": float(front[heel].mean()) if heel.any() else None,
           "fore_back_mean_m": float(back[fore].mean()) if fore.any() else None,
           "fore_front_mean_m": float(front[fore].mean()) if fore.any() else None}
    out["shown"] = bool(heel.any() and fore.any() and out["heel_back_mean_m"] < 0 < out["heel_front_mean_m"]
                        and out["fore_front_mean_m"] < 0 < out["fore_back_mean_m"])
    return out


@dataclass
class RosPoint:
    young_modulus_Pa: float
    radius_m: float
    center_m: list
    rms_residual_m: float
    points_m: list
    wall_time_s: float
    arc_length_m: float = 0.0
    window: dict = field(default_factory=dict)          # this run's own window (radius_m is fitted on it)
    time_s: list = field(default_factory=list)          # the sample time of each of points_m
    shared_window: dict = field(default_factory=dict)   # the window every run of the comparison shares
    shared_window_fit: dict = field(default_factory=dict)   # this run's circle on the shared window
    window_sensitivity: dict = field(default_factory=dict)  # radius with the shared window's ends moved

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def ros_vs_modulus(young_moduli_Pa=(55e9, 65e9, 75e9), mode: str = "contact", stance=None,
                   progress: bool = False, **replay_kwargs) -> list[RosPoint]:
    """Roll-over shape radius for each Young's modulus (one replay each), on each run's own
    window (``radius_m``, ``window``) and on the window they all share (``shared_window``,
    ``shared_window_fit``: :func:`compare_on_shared_window`).

    Compare runs on the shared window: each run's own window ends where its COP comes to
    rest, a sample or so apart between runs, and the radius hangs on those end samples
    (on a measured stance the fast preset with the shoe read 10.2 % above the thesis with
    its own window, 0.4 % on the same window; 55 -> 75 GPa read +47 % on own windows, +20 %
    on one window)."""
    if not young_moduli_Pa:
        raise ValueError("young_moduli_Pa: give at least one value")
    moduli = [v.positive("young_modulus_Pa", e) for e in young_moduli_Pa]
    iterator = moduli
    if progress:
        from tqdm import tqdm
        iterator = tqdm(moduli, desc="roll-over vs E", unit="replay")
    out = []
    for e in iterator:
        r = replay(mode, stance, young_modulus_Pa=e, **replay_kwargs)
        if not r.ros:
            raise ValueError(f"E = {e:g} Pa: no roll-over shape ({r.metrics.get('ros_note', 'too few loaded samples')})")
        out.append(RosPoint(e, r.ros["radius_m"], r.ros["center_m"], r.ros["rms_residual_m"],
                            r.ros["points_m"], r.wall_time_s, r.ros["arc_length_m"], r.ros["window"],
                            list(r.ros["time_s"])))
    return compare_on_shared_window(out, r.time_s)


def compare_on_shared_window(points: list[RosPoint], time_s) -> list[RosPoint]:
    """Refit every run's roll-over shape on the window all share (the intersection of their
    own windows, :func:`footenv.analysis.rollover.shared_window`, on the stance's sample
    times ``time_s``), with the radius's sensitivity to that window's end samples."""
    common = shared_window([p.window for p in points], time_s)
    for p in points:
        p.shared_window = common.to_dict()
        p.shared_window_fit = refit_on_times(p.points_m, p.time_s, common.start_time_s, common.end_time_s)
        p.window_sensitivity = window_sensitivity(p.points_m, p.time_s, common.start_time_s, common.end_time_s)
    return points


def radius_trend(points: list[RosPoint]) -> dict:
    """The radius change from the first run to the last [%], on own windows and on the shared one."""
    first, last = points[0], points[-1]
    return {"own_windows_percent": 100.0 * (last.radius_m / first.radius_m - 1.0),
            "shared_window_percent": 100.0 * (last.shared_window_fit["radius_m"]
                                              / first.shared_window_fit["radius_m"] - 1.0)}
