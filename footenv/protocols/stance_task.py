"""The stance task: what one stance phase asks of the foot, apart from the foot itself.

The split follows dm_control (``suite/base.py``): :class:`footenv.physics.model.FootModel`
is the physics, :class:`StanceTask` the task. The task holds the reference stance on a
grid of control steps, the body load it puts on the pylon at a time t, the foot frame
the COP is measured in, the reward terms with their weights and the episode end.
``replay(mode="contact")`` (:mod:`footenv.protocols.replay`) and ``footenv/FootStance-v0``
(:mod:`footenv.envs.foot_stance`) both drive a FootModel against a StanceTask, so they
load the foot alike by construction; the stance replay's reference controller and the
agent differ only in the pylon angle they ask for.

One control step k (0-based) runs from ``times_s[k]`` to ``times_s[k + 1]``:

1. :meth:`StanceTask.before_step` sets the pylon angle and the body load of the step's
   middle on the model;
2. the driver steps the model over the step (``model.step``), which returns the step's
   sensor means;
3. :meth:`StanceTask.termination` and :meth:`StanceTask.reward` score those sensors
   against the reference at the step's middle.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..common import validation as v
from ..common.plausibility import check_stance
from ..physics.model import FootModel, Sensors
from ..stance.stances import StanceData, load_stance, validate_body_weight

DEFAULT_BODY_WEIGHT_N = 80.0 * 9.81

REWARD_TERMS = ("reward_healthy", "reward_cop_tracking", "reward_grf_tracking", "reward_ctrl",
                "reward_grf_smoothness")
REWARD_ERRORS = ("cop_error_foot_length", "grf_vertical_error_bw", "grf_smoothness_error_bw",
                 "reference_cop_m", "reference_grf_vertical_N")
TERMINATION_REASONS = ("liftoff", "pylon_angle_out_of_range")
# Defaults of the reward weights (StanceTask's and footenv/FootStance-v0's): they keep a healthy
# step's reward positive (e_cop² is at most about 0.75 on the sole), so ending early never pays.
DEFAULT_REWARD_WEIGHTS = {"healthy_reward": 1.0, "cop_tracking_weight": 1.0, "grf_tracking_weight": 1.0,
                          "ctrl_cost_weight": 0.05, "grf_smoothness_weight": 10.0}


def stance_data(value) -> StanceData:
    """A checked :class:`StanceData` from a StanceData, a stance CSV path or None (the shipped reference)."""
    if isinstance(value, StanceData):
        check_stance(value, value.source or "stance")
        return value
    if value is None or isinstance(value, (str, Path)):
        return load_stance(value)
    raise ValueError(f"stance = {value!r}: expected a StanceData, a stance CSV path or None")


def _body_load(ref: dict, body_weight_N: float, include_ap: bool, ap_scale: float,
               vertical_scale: float) -> tuple[float, float]:
    """The body's force (x, y) [N] on the pylon: the opposite of the stance's GRF on the foot."""
    fx = -ref["grf_ap_bw"] * body_weight_N * ap_scale if include_ap else 0.0
    return fx, -ref["grf_vertical_bw"] * body_weight_N * vertical_scale


def pylon_load_N(stance: StanceData, t_s: float, body_weight_N: float,
                 include_ap: bool = True, load_scale: float = 1.0) -> tuple[float, float]:
    """Force [N] (x, y) the body applies to the pylon at time ``t_s`` of the stance.

    It is the opposite of the data's GRF on the foot: down by vGRF, and back by
    the AP GRF when ``include_ap``; ``load_scale`` multiplies both.
    """
    ref = stance.interpolate(t_s)
    bw = validate_body_weight(body_weight_N)
    scale = v.non_negative("load_scale", load_scale)
    return _body_load(ref, bw, include_ap, scale, scale)


def sole_ends_x_m(model: FootModel) -> tuple[float, float]:
    """Heel-end and toe-end x [m] of the undeformed sole, in the design frame."""
    xs = []
    for name in model.geometry.sole or [s.name for s in model.geometry.segments]:
        seg = model.geometry.segment(name)
        xs += [seg.a[0] - seg.thickness_m / 2, seg.b[0] - seg.thickness_m / 2,
               seg.a[0] + seg.thickness_m / 2, seg.b[0] + seg.thickness_m / 2]
    return float(min(xs)), float(max(xs))


def cop_in_foot_frame(model: FootModel, cop_x_m: float | None) -> float | None:
    """x [m] of a ground COP in the undeformed design frame of the pylon (the foot frame)."""
    if cop_x_m is None:
        return None
    return float(model.to_design("base", (cop_x_m, model.ground_height_m))[0])


MAX_CONTROL_STEP_S = 0.1    # 10 Hz: a 1 s stance in 10 steps; longer steps leave a stance of one or two samples


def check_control_step(control_step_s) -> float:
    """A control step [s] > 0 and at most 0.1 s."""
    step = v.positive("control_step_s", control_step_s)
    if step > MAX_CONTROL_STEP_S:
        raise ValueError(f"control_step_s = {control_step_s!r}: at most {MAX_CONTROL_STEP_S:g} s (10 Hz); a "
                         f"walking stance of 0.2-5 s would be {0.2 / step:.3g}-{5.0 / step:.3g} steps")
    return step


@dataclass(frozen=True)
class FootFrame:
    """The undeformed sole in the foot frame: its heel-end and toe-end x [m]."""
    heel_x_m: float
    toe_x_m: float

    @classmethod
    def of(cls, model: FootModel) -> "FootFrame":
        """The foot frame of ``model``'s undeformed sole."""
        return cls(*sole_ends_x_m(model))

    @property
    def length_m(self) -> float:
        """Length [m] of the sole, heel end to toe end."""
        return self.toe_x_m - self.heel_x_m

    def x_at(self, fraction: float) -> float:
        """x [m] at ``fraction`` of the sole's length from the heel end (a COP fraction)."""
        return self.heel_x_m + fraction * self.length_m


@dataclass(eq=False)
class StanceTask:
    """One stance phase as a task on a :class:`FootModel` (the module doc gives a step's order).

    stance: the reference stance (a :class:`StanceData`, a stance CSV path, or None for
        the shipped synthetic reference).
    body_weight_N: body weight [N] scaling the stance's GRF into the body load.
    include_ap_load: apply the antero-posterior body load as well as the vertical one.
    control_step_s: the stance is split into ``n_steps = round(T / control_step_s)``
        (at least 1) equal control steps; ``times_s`` are their n_steps + 1 bounds [s].

    The reward of a step, with e_cop = (COP − COP_ref) / L (1 without ground contact),
    e_grf = (F_y − F_y,ref) / BW and e_smooth = ((F_y − F_y,prev) − (F_y,ref − F_y,ref,prev)) / BW
    (0 on the first step), the references taken at the step's middle::

        reward = healthy_reward            (0 on a terminating step)
                 − cop_tracking_weight    · e_cop²
                 − grf_tracking_weight    · e_grf²
                 − ctrl_cost_weight       · Σ a_i²
                 − grf_smoothness_weight  · e_smooth²

    The episode ends early (:meth:`termination`) when the pylon angle leaves
    ``pylon_angle_range_rad`` [rad] or when the foot has no ground contact during a
    whole step under a body load above ``liftoff_load_threshold_bw`` · BW; None
    (the default) sets no such limit.
    """

    stance: StanceData | str | Path | None = None
    body_weight_N: float = DEFAULT_BODY_WEIGHT_N
    include_ap_load: bool = True
    control_step_s: float = 0.01
    healthy_reward: float = DEFAULT_REWARD_WEIGHTS["healthy_reward"]
    cop_tracking_weight: float = DEFAULT_REWARD_WEIGHTS["cop_tracking_weight"]
    grf_tracking_weight: float = DEFAULT_REWARD_WEIGHTS["grf_tracking_weight"]
    ctrl_cost_weight: float = DEFAULT_REWARD_WEIGHTS["ctrl_cost_weight"]
    grf_smoothness_weight: float = DEFAULT_REWARD_WEIGHTS["grf_smoothness_weight"]
    pylon_angle_range_rad: tuple[float, float] | None = None
    liftoff_load_threshold_bw: float | None = None
    # set per episode
    n_steps: int = field(init=False)
    times_s: np.ndarray = field(init=False, repr=False)
    foot_frame: FootFrame | None = field(init=False, default=None)
    _fy_prev: float | None = field(init=False, default=None, repr=False)
    _fy_ref_prev: float | None = field(init=False, default=None, repr=False)

    def __post_init__(self):
        self.stance = stance_data(self.stance)
        self.body_weight_N = validate_body_weight(self.body_weight_N)
        self.include_ap_load = bool(self.include_ap_load)
        self.control_step_s = check_control_step(self.control_step_s)
        self.healthy_reward = v.finite("healthy_reward", self.healthy_reward)
        for name in ("cop_tracking_weight", "grf_tracking_weight", "ctrl_cost_weight", "grf_smoothness_weight"):
            setattr(self, name, v.non_negative(name, getattr(self, name)))
        if self.pylon_angle_range_rad is not None:
            lo, hi = (v.finite(f"pylon_angle_range_rad[{i}]", x) for i, x in enumerate(self.pylon_angle_range_rad))
            if lo > hi:
                raise ValueError(f"pylon_angle_range_rad = {self.pylon_angle_range_rad!r}: low must be <= high")
            self.pylon_angle_range_rad = (lo, hi)
        if self.liftoff_load_threshold_bw is not None:
            self.liftoff_load_threshold_bw = v.non_negative("liftoff_load_threshold_bw",
                                                            self.liftoff_load_threshold_bw)
        self.n_steps = max(1, int(round(self.stance.duration_s / self.control_step_s)))
        self.times_s = np.linspace(0.0, self.stance.duration_s, self.n_steps + 1)

    # ------------------------------------------------------------ the reference
    def step_interval_s(self, k: int) -> tuple[float, float]:
        """Start and end [s] of control step ``k``."""
        return float(self.times_s[k]), float(self.times_s[k + 1])

    def step_middle_s(self, k: int) -> float:
        """Middle [s] of control step ``k``: where its load and its references are taken."""
        t0, t1 = self.step_interval_s(k)
        return 0.5 * (t0 + t1)

    def reference_pylon_angle_rad(self, t_s: float) -> float:
        """The stance's pylon angle [rad] at ``t_s``."""
        return self.stance.interpolate(t_s)["pylon_angle_rad"]

    def reference(self, t_s: float) -> tuple[float, float]:
        """Reference COP x [m, foot frame] and vertical GRF [N] at ``t_s`` (held outside the stance)."""
        if self.foot_frame is None:
            raise RuntimeError("StanceTask.reference: the foot frame is the model's; call initialize_episode(model) first")
        ref = self.stance.interpolate(min(max(t_s, 0.0), self.stance.duration_s))
        return self.foot_frame.x_at(ref["cop_fraction"]), ref["grf_vertical_bw"] * self.body_weight_N

    def body_load_N(self, t_s: float, vertical_scale: float = 1.0) -> tuple[float, float]:
        """The body's force (x, y) [N] on the pylon at ``t_s``; ``vertical_scale`` multiplies its y only."""
        return _body_load(self.stance.interpolate(t_s), self.body_weight_N, self.include_ap_load, 1.0,
                          vertical_scale)

    # ------------------------------------------------------------ the episode
    def initialize_episode(self, model: FootModel) -> None:
        """Measure the foot frame on ``model`` and place it at the stance's first pylon angle."""
        angle0 = float(self.stance.pylon_angle_rad[0])
        if self.pylon_angle_range_rad is not None:
            lo, hi = self.pylon_angle_range_rad
            if not lo <= angle0 <= hi:
                raise ValueError(f"stance starts at pylon angle {angle0!r} rad, outside "
                                 f"pylon_angle_range_rad = {self.pylon_angle_range_rad}")
        model.place(angle0)
        self.foot_frame = FootFrame.of(model)
        self._fy_prev = None
        self._fy_ref_prev = None

    def before_step(self, model: FootModel, k: int, pylon_angle_rad: float,
                    vertical_scale: float = 1.0) -> tuple[float, float]:
        """Command the pylon angle [rad] for step ``k`` and apply its body load; returns that load [N]."""
        load = self.body_load_N(self.step_middle_s(k), vertical_scale)
        model.set_pylon_angle(pylon_angle_rad)
        model.set_pylon_force(load)
        return load

    def termination(self, s: Sensors, body_load_N: tuple[float, float]) -> tuple[str | None, str | None]:
        """Why the episode ends after a step with sensors ``s`` under ``body_load_N``, and a message; else None."""
        if self.pylon_angle_range_rad is not None:
            lo, hi = self.pylon_angle_range_rad
            if not lo <= s.pylon_angle_rad <= hi:
                return ("pylon_angle_out_of_range",
                        f"pylon angle {s.pylon_angle_rad:.4f} rad left pylon_angle_range_rad = [{lo}, {hi}]")
        if self.liftoff_load_threshold_bw is not None:
            threshold = self.liftoff_load_threshold_bw * self.body_weight_N
            fy = body_load_N[1]
            if not s.in_contact and -fy > threshold:
                return ("liftoff", f"no ground contact at t = {s.time_s:.3f} s under a body load of "
                                   f"{-fy:.1f} N (threshold {threshold:.1f} N)")
        return None, None

    def reward(self, model: FootModel, s: Sensors, action: np.ndarray, k: int,
               healthy: bool) -> tuple[float, dict]:
        """Reward of step ``k`` (sensors ``s``, the action as applied) and its terms and errors.

        The terms (:data:`REWARD_TERMS`) are the signed amounts added to the reward and sum
        to it; the errors (:data:`REWARD_ERRORS`) are e_cop, e_grf, e_smooth and the references.
        """
        bw = self.body_weight_N
        cop_ref, fy_ref = self.reference(self.step_middle_s(k))
        cop = cop_in_foot_frame(model, s.cop_x_m)
        e_cop = (cop - cop_ref) / self.foot_frame.length_m if cop is not None else 1.0
        e_grf = (s.grf_vertical_N - fy_ref) / bw
        e_smooth = 0.0
        if self._fy_prev is not None:
            e_smooth = ((s.grf_vertical_N - self._fy_prev) - (fy_ref - self._fy_ref_prev)) / bw
        self._fy_prev, self._fy_ref_prev = s.grf_vertical_N, fy_ref
        terms = dict(zip(REWARD_TERMS, (
            self.healthy_reward if healthy else 0.0,
            -self.cop_tracking_weight * e_cop**2,
            -self.grf_tracking_weight * e_grf**2,
            -self.ctrl_cost_weight * float(np.sum(action**2)),
            -self.grf_smoothness_weight * e_smooth**2)))
        errors = dict(zip(REWARD_ERRORS, (float(e_cop), float(e_grf), float(e_smooth), cop_ref, fy_ref)))
        return float(sum(terms.values())), {**terms, **errors}

