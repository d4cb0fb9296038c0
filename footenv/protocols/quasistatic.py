"""Quasi-static bench tests (§3.1, §3.2): the foot pressed by a tilted plate.

The four tests of the thesis, after the Instron 8801 set-up (§3.1.1): the
pylon is screwed to a crescent support, i.e. clamped, and the foot is tilted
by the test angle relative to the horizontal loading plate, which moves up
along the machine's vertical (the load axis).

======== ========== ================= =====================================
test     tilt [deg] maximum force [N] first contact
======== ========== ================= =====================================
heel20   20         400               heel end (toe up, as at heel strike)
heel10   10         800               heel end
toe10    10         800               toe end (heel up, as at push-off)
toe20    20         400               toe end
======== ========== ================= =====================================

Maximum forces: §3.2.1 (800 N at 10°, 400 N at 20°); ``max_force_N`` or
``forces_N`` override them.

Frame. The foot is posed with :meth:`FootModel.place`: rotated about the ankle
by the pylon angle (+tilt for heel tests, −tilt for toe tests) and lowered
until its lowest point touches y = 0. The plate is the horizontal line
y = offset under it; x is horizontal (forward), y the load axis (up). Gravity is
off by default: the machine's load cell is tared with the foot mounted, so the
curve is the force above the foot's own weight (``gravity=True`` lets the foot
sag under its weight first and takes first contact there).

Methods
-------
``contact`` (default)
    A rigid, kinematic plate (:meth:`FootModel.add_plate`) presses the foot
    through pymunk contact: where the foot touches, and so the lever arm of the
    load, follow from the deformation. Frictionless by default (``friction``):
    the plate then pushes only along the load axis, as the fixed-point load
    does, so the two methods differ only by where the load acts.
``fixed-point`` (the thesis' method, §3.2.1)
    No plate: a dead load along the load axis at the lowest point of the
    undeformed, tilted foot, fixed to that material point (``set_load``).

Both run in pymunk with the design's keel–heel contact setting (``lamina_contact``,
off for the shipped foot as in the thesis' Single model; ``lamina_contact=True``
switches it on). :func:`static_fixed_point_deflection` evaluates the fixed-point
method with the static reference solver instead: the same physics when lamina
contact is off (the pymunk curve matches it to about 1e-5), and it refuses a
foot with lamina contact on, which it cannot model.

Loading
-------
``force`` (default): load control, as an Instron in load mode. The targets are
``points`` equal force steps up to the maximum (or ``forces_N``). The fixed-point
load is applied directly. For the contact method the plate position is the
control input: at each target the plate moves to the position predicted from the
last tangent stiffness, the foot comes to rest, the plate force is read, and the
position is corrected by secant steps until the force is within
``force_tolerance`` of the target. The first prediction uses the fixed-point stiffness
of the static solver. With the hysteresis the plate moves one way only, down through the
loading points and up through the unloading ones, each press aimed at 80 % of the remaining
force gap (``MONOTONE_AIM``): a press back and forth lands anywhere in the joints' friction
band, so that secant corrections across the target wandered (heel20 unloading to 40 N at
``fast`` stopped 1.0 N off after 12 corrections) and a point's deflection depended on the
presses that reached it. A press that passes its target is taken if it is within
``force_tolerance`` of the test's largest force; farther, the test stops.
``displacement`` (contact only): the plate travels in ``points`` equal steps to
``max_travel_m`` (required); the force is whatever the foot returns.

Settling. Every recorded point is a state of rest under a uniform velocity
drag λ (``drag_rate_per_s``, default 600 /s: a damping ratio of about 0.55 for
the lowest mode of the shipped foot), found with :meth:`FootModel.settle` at
that constant drag. pymunk applies the drag after the joint-spring impulses, so
at rest every spring acts as if its stiffness were multiplied by e^(−λ·dt) (the
bias :meth:`FootModel.settle` describes). The bench model is therefore built
with every joint stiffness multiplied by e^(λ·dt) (λ·dt ≈ 4e-3), which makes its
rest state under drag the equilibrium of the intended foot: the fixed-point curve
matches the static solver to about 1e-5 (tests/test_quasistatic.py). Tapering
the drag off instead, as :meth:`FootModel.settle` does by default, costs 0.3–1 s
of simulated time per point for this almost undamped chain. Joint damping plays
no part at rest.

Unloading (``unload``, on by default when ``hysteresis`` is): after the last point the load
goes back down through the same targets (forces, or travels) in reverse, each a state of rest as
on the way up, and then off: the plate is withdrawn (or the fixed-point load removed) and the
foot's residual deflection at rest is the last point (force 0; for the plate, the travel at
which it would touch the foot again). With the laminate's hysteresis (friction in the joints,
:mod:`footenv.physics.hysteresis`) the unloading branch lies under the loading one;
``hysteresis_percent`` is the loop's area over the loading work, 100·(W_load − W_unload)/W_load
(trapezoids over the recorded points), 0 without unloading.

Outputs: the force–deflection curve (deflection = plate travel along the load
axis since first contact; for the fixed-point method, the load point's travel
along it), the secant stiffness F_max/δ_max, tangent stiffnesses at 20 % and
90 % of the maximum force (chords over ±10 % of it, :func:`tangent_stiffness`)
and their ratio (1 for a linear curve, > 1 stiffening, < 1 softening), and the
contact position: x of the plate's centre of pressure (or of the load point)
relative to the ankle, i.e. the horizontal lever arm of the load about the ankle.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..design.designs import Design, load_design
from ..chain.configurations import CONFIGURED, DEFAULT_CONFIGURATION, configured
from ..chain.fidelity import DEFAULT_FIDELITY, preset_geometry, resolve as resolve_fidelity
from ..chain.geometry import FootGeometry, build_geometry
from ..physics.model import FootModel
from ..physics.settings import MAX_DRAG_RATE_PER_S, PRESET, ModelSettings
from ..chain.statics import StaticSolverError, solve_static
from ..common import validation as v
from ..common.cost import describe_wall_time
from ..physics.budget import warn_long_run
from ..physics.hysteresis import check_hysteresis


@dataclass(frozen=True)
class BenchTest:
    name: str
    tilt_deg: float          # tilt between foot and plate (magnitude)
    touch: str               # "heel" or "toe": the end that meets the plate first
    max_force_N: float       # §3.2.1

    @property
    def pylon_angle_rad(self) -> float:
        """Signed pylon angle of :meth:`FootModel.place`: + heel down, − toe down."""
        sign = 1.0 if self.touch == "heel" else -1.0
        return sign * math.radians(self.tilt_deg)


BENCH_TESTS = {
    "heel20": BenchTest("heel20", 20.0, "heel", 400.0),   # §3.2.1: 400 N at 20°
    "heel10": BenchTest("heel10", 10.0, "heel", 800.0),   # §3.2.1: 800 N at 10°
    "toe10": BenchTest("toe10", 10.0, "toe", 800.0),
    "toe20": BenchTest("toe20", 20.0, "toe", 400.0),
}
METHODS = ("contact", "fixed-point")
LOADINGS = ("force", "displacement")
TANGENT_FRACTIONS = (0.2, 0.9)   # tangent stiffness ratio k(90 %) / k(20 %)
TANGENT_HALF_WIDTH = 0.1         # chord over ±10 % of the maximum force
DEFAULT_DRAG_RATE_PER_S = 600.0  # a damping ratio of about 0.55 for the first mode
MAX_DRAG_BIAS = 0.01             # largest λ·dt
# Bounds on a bench run, checked before any work. The thesis' protocol loads the foot to at most
# 2000 N (0° flat, §3.1); far above it the laminas fold onto each other and the run ends in a
# divergence or no rest after minutes. A curve of the thesis has about ten points; each point
# takes at least move_time_s of simulated time (about 10 ms of wall time for the shipped foot).
MAX_BENCH_FORCE_N = 5000.0
MAX_POINTS = 1000
MAX_SETTLE_TIME_S = 60.0    # per point: 3e6 substeps at the default preset's step, minutes of wall time
PLATE_WITHDRAWAL_M = 0.005   # unloaded: the plate this far below first contact, clear of the foot
MOVE_TIME_S = 0.005              # the plate's (or load's) move to the next point, without hysteresis
MONOTONE_AIM = 0.8               # with hysteresis, the share of the remaining force gap each press aims at
HYSTERESIS_MOVE_TIME_S = 0.05    # ... with it: about four periods of the first mode, eased (see _Bench.ease)
EASED_STEPS = 20


class QuasiStaticError(RuntimeError):
    """A bench test could not reach a recorded equilibrium (no rest, no force convergence)."""


@dataclass
class QuasiStaticResult:
    """One force–deflection curve; SI units, JSON via :meth:`to_dict`."""

    name: str
    tilt_deg: float
    pylon_angle_deg: float
    touch: str
    method: str
    loading: str
    max_force_N: float
    force_N: list = field(default_factory=list)
    target_force_N: list = field(default_factory=list)     # None for displacement loading
    deflection_m: list = field(default_factory=list)
    contact_x_m: list = field(default_factory=list)        # lever arm about the ankle, +forward
    secant_stiffness_N_per_m: float = 0.0
    tangent_stiffness_N_per_m: dict = field(default_factory=dict)   # at_20_percent, at_90_percent
    tangent_stiffness_ratio: float = 0.0
    corrections: list = field(default_factory=list)        # plate position corrections per point
    deflection_at_target_m: list = field(default_factory=list)  # at exactly target_force_N (exact_targets)
    rest_speed_reached_m_s: list = field(default_factory=list)  # largest body speed when recorded, per point
    unsettled_points: list = field(default_factory=list)  # points recorded above rest_speed_m_s (settle_time_s out)
    settle_time_s: float = 0.0
    rest_speed_m_s: float = 0.0
    hysteresis: float = 0.0                                # the laminate's loss fraction (FootModel)
    configuration: str = "custom"                          # footenv.chain.configurations
    unloading_force_N: list = field(default_factory=list)      # from the maximum down to 0 (unload)
    unloading_deflection_m: list = field(default_factory=list)  # the same points; the last is the residual
    hysteresis_percent: float = 0.0                        # loop area / loading work [%], 0 without unloading
    friction: float = 0.0
    gravity: bool = False
    design: str = ""
    young_modulus_Pa: float = 0.0
    damping_Nms_per_rad: float = 0.0
    fidelity: str = DEFAULT_FIDELITY
    stiffness_scale: dict = field(default_factory=dict)
    lamina_contact: bool = False
    physics_step_s: float = 0.0
    drag_rate_per_s: float = 0.0
    simulated_time_s: float = 0.0
    wall_time_s: float = 0.0

    def to_dict(self) -> dict:
        return {k: (dict(val) if isinstance(val, dict) else list(val) if isinstance(val, list) else val)
                for k, val in self.__dict__.items()}


def bench_test(name: str) -> BenchTest:
    """The bench test called ``name`` (heel20, heel10, toe10, toe20)."""
    return BENCH_TESTS[v.choice("test", name, BENCH_TESTS)]


def tangent_stiffness(force_N, deflection_m, at_force_N: float, half_width_N: float) -> float:
    """Tangent stiffness dF/dδ [N/m] of a curve at force ``at_force_N``.

    The chord of the piecewise-linear curve δ(F) between the forces
    ``at_force_N ± half_width_N`` (clipped to the curve's range). A chord rather
    than a spline derivative: contact curves have kinks where a new part of the
    sole touches, and a chord does not overshoot at them.
    """
    f = np.asarray(force_N, dtype=float)
    d = np.asarray(deflection_m, dtype=float)
    if f.ndim != 1 or f.shape != d.shape or f.size < 2:
        raise ValueError(f"force_N ({f.size}) and deflection_m ({d.size}) must be 1-D of the same "
                         "length >= 2")
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(d))):
        raise ValueError("force_N, deflection_m: NaN or inf values are not allowed")
    if np.any(np.diff(f) <= 0):
        raise ValueError("force_N: must be strictly increasing for a tangent stiffness")
    target = v.finite("at_force_N", at_force_N)
    half = v.positive("half_width_N", half_width_N)
    if not f[0] <= target <= f[-1]:
        raise ValueError(f"at_force_N = {target}: outside the curve's range [{f[0]:.6g}, {f[-1]:.6g}] N")
    lo, hi = max(f[0], target - half), min(f[-1], target + half)
    span = float(np.interp(hi, f, d) - np.interp(lo, f, d))
    if span <= 0.0:
        raise ValueError(f"deflection_m: does not increase between {lo:.6g} N and {hi:.6g} N")
    return float((hi - lo) / span)


def with_lamina_contact(design: Design | str, lamina_contact: bool | None) -> Design:
    """The design (loaded if a name or path), with its keel-heel contact switched
    on or off if ``lamina_contact`` is not None."""
    design = load_design(design)
    if lamina_contact is None:
        return design
    if not isinstance(lamina_contact, bool):
        raise ValueError(f"lamina_contact = {lamina_contact!r}: expected True, False or None")
    return dataclasses.replace(design, lamina_contact=lamina_contact)


# ------------------------------------------------------------- geometry only
def _rotation(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def load_axis_design(angle_rad: float) -> np.ndarray:
    """The machine's vertical (the load axis) in the design frame of a foot placed at ``angle_rad``."""
    return np.array([math.sin(angle_rad), math.cos(angle_rad)])


def fixed_point(geometry: FootGeometry, test: str | BenchTest) -> tuple[str, np.ndarray]:
    """Segment and design-frame point of the thesis' load: the lowest surface point
    of the undeformed foot placed in the test orientation (§3.2.1, Fig. 3.2.1)."""
    spec = _spec(test)
    if geometry.design.base.kind != "pylon":
        raise ValueError(f"design {geometry.design.name!r}: the bench tests need a pylon base")
    angle = spec.pylon_angle_rad
    rot = _rotation(angle)
    best = (None, None, math.inf)
    for seg in geometry.segments:
        for node in (seg.a, seg.b):
            height = (rot @ node)[1] - seg.thickness_m / 2
            if height < best[2] - 1e-12:
                best = (seg.name, node, height)
    name, node, _ = best
    radius = geometry.segment(name).thickness_m / 2
    # the capsule's lowest point: its end centre minus the radius along the load axis
    return name, node - radius * load_axis_design(angle)


def static_fixed_point_deflection(geometry: FootGeometry, test: str | BenchTest, forces_N) -> np.ndarray:
    """Fixed-point deflections [m] along the load axis at ``forces_N``, from the static
    reference solver (:func:`footenv.chain.statics.solve_static`): no pymunk, no contact."""
    spec = _spec(test)
    forces = np.asarray([v.non_negative(f"forces_N[{i}]", f.item() if isinstance(f, np.generic) else f)
                         for i, f in enumerate(forces_N)], dtype=float)
    segment, point = fixed_point(geometry, spec)
    axis = load_axis_design(spec.pylon_angle_rad)
    body = geometry.segment(segment).body
    out = np.zeros(len(forces))
    for i, force in enumerate(forces):
        if force == 0.0:
            continue
        loads = [(segment, tuple(point), tuple(force * axis))]
        try:      # one Newton load step is enough for these curves; load-step if it is not
            sol = solve_static(geometry, loads, load_steps=1)
        except StaticSolverError:
            sol = solve_static(geometry, loads, load_steps=20)
        out[i] = float((sol.point(body, point) - point) @ axis)
    return out


# --------------------------------------------------------------- the tests
def run_quasistatic(test: str | BenchTest, *, method: str = "contact", loading: str = "force",
                    max_force_N: float | None = None, points: int = 10, forces_N=None,
                    design: Design | str = "variflex", fidelity: str | None = None,
                    young_modulus_Pa: float | None = None,
                    stiffness_scale: dict[str, float] | None = None,
                    damping_Nms_per_rad: float | None = None, friction: float = 0.0,
                    gravity: bool = False, force_tolerance: float = 0.005,
                    max_travel_m: float | None = None, move_time_s: float | None = None,
                    drag_rate_per_s: float | None = None, settle_time_s: float = 3.0,
                    rest_speed_m_s: float = 1e-4, rest_speed_limit_m_s: float = 1e-2,
                    max_corrections: int = 12,
                    physics_step_s: float | None = None, lamina_contact: bool | None = None,
                    iterations: int | None = None, pivot_correction_s=CONFIGURED, exact_targets: bool = False,
                    hysteresis=CONFIGURED, configuration: str = DEFAULT_CONFIGURATION,
                    unload: bool | None = None, progress: bool = False) -> QuasiStaticResult:
    """Run one bench test and return its force–deflection curve.

    Parameters
    ----------
    test: "heel20", "heel10", "toe10", "toe20" (or a :class:`BenchTest`).
    method: "contact" (plate through contact) or "fixed-point" (thesis: load at a fixed point).
    loading: "force" (load control) or "displacement" (plate travel; contact only).
    max_force_N: maximum force [N]; default the test's (§3.2.1).
    points: recorded equilibria after the unloaded one (equal force or travel steps).
    forces_N: explicit increasing target forces [N] instead of ``points`` equal steps.
    design, fidelity, young_modulus_Pa, stiffness_scale: the foot (see :class:`FootModel`;
        ``fidelity`` is a preset name of :mod:`footenv.chain.fidelity`, default ``standard``).
    damping_Nms_per_rad: joint damping; default the design's (0.01 for the shipped foot).
        It does not change the equilibria, but the rest criterion assumes no slow creep:
        at b = 0.1 a toe20 point was already 0.4 % off and took 10x longer, at b = 1 the
        foot did not come to rest (pymunk's damped springs on these light segments).
    friction: plate-foot friction coefficient (contact method); default 0. With friction
        the plate also pushes along itself; ``force_N`` stays the load-axis component.
    gravity: include the foot's weight (default off: a tared load cell).
    force_tolerance: accepted |F − F_target| / F_target of a recorded point (contact, force loading);
        with ``hysteresis`` a press past the target, |F − F_target| / F_max, F_max the test's
        largest force (module doc).
    max_travel_m: plate travel at the last point [m] (displacement loading, required).
    move_time_s: simulated time over which the plate (or load) moves to the next point; default
        ``MOVE_TIME_S`` (5 ms), or with ``hysteresis`` ``HYSTERESIS_MOVE_TIME_S`` (50 ms) along
        an eased ramp: a faster move overshoots and the joints' friction stops them anywhere in
        their band, hiding the loop (:mod:`footenv.physics.hysteresis`).
    drag_rate_per_s: uniform drag λ [1/s] while moving and settling (its bias is compensated);
        default min(600, 0.0099/dt) for the physics step dt, so that λ·dt stays below 0.01.
    settle_time_s: longest simulated time allowed for the foot to come to rest at a point
        (``quasistatic --settle-time-s``; default 3 s: a foot that comes to rest sooner stops
        there, so a longer bound changes no curve that settled; some toe10 presses at
        ``fast`` with the plate corrections of ``footenv fit`` took 1-3 s).
    rest_speed_m_s: the foot is at rest when no body is faster (1e-4 m/s: with the lowest
        mode near 550 rad/s, a residual vibration of about 0.2 µm).
    rest_speed_limit_m_s: a point that is not at rest after ``settle_time_s`` is still
        recorded if no body is faster than this (default 1e-2 m/s: a residual vibration of
        at most about 20 µm at 550 rad/s, 0.2 % of a 10 mm deflection), and the speed it
        reached is kept in ``QuasiStaticResult.rest_speed_reached_m_s`` (``unsettled_points``
        lists it); faster than this the test stops with :class:`QuasiStaticError`. Some
        points hold a small steady vibration of the plate contact that no settling time
        removes (toe10 at ``fast`` with 4 points: 7e-4 m/s after 1, 2 and 5 s).
    max_corrections: plate position corrections allowed per point before giving up.
    physics_step_s: override the stability-derived physics step.
    lamina_contact: keel-heel contact on or off; default the design's (off for the shipped foot).
    iterations: pymunk solver iterations; default the fidelity preset's.
    pivot_correction_s: the pivots' error-correction time constant [s] (see :class:`FootModel`);
        default the configuration's, None for Chipmunk's default.
    exact_targets: also give the deflection at exactly each target force
        (``deflection_at_target_m``; contact method, force loading): linear through
        the point's two presses nearest the target in force (one more press is made where
        the first is already within ``force_tolerance``). Its error is second order in
        the presses' force errors, so it is a smooth function of the model parameters,
        unlike the recorded curve interpolated at the target (used by ``footenv fit``).
        The fixed-point method applies the target itself: its deflections are given.
    hysteresis: the laminate's loss fraction, friction in every joint (:class:`FootModel`); default
        the configuration's.
    configuration: ``"realistic"`` (the default, hysteresis 0.1) or ``"ideal"`` (the thesis'
        lossless foot, hysteresis 0), :mod:`footenv.chain.configurations`. The plate presses the
        bare laminas as in the thesis' Instron tests, so no configuration adds a sole layer here.
    unload: go back down after the last point and off (see the module doc); default: when
        ``hysteresis`` is on.
    progress: show a tqdm progress bar (it appears once the run has taken 1 s).
    """
    spec = _spec(test)
    design = with_lamina_contact(design, lamina_contact)
    hysteresis = check_hysteresis(configured(configuration, hysteresis, "none", sole=False)[0])
    v.choice("method", method, METHODS)
    v.choice("loading", loading, LOADINGS)
    if loading == "displacement" and method != "contact":
        raise ValueError("loading = 'displacement': needs method = 'contact' (the fixed-point "
                         "method applies a force; it has no plate to move)")
    targets = _targets(spec, loading, max_force_N, points, forces_N)
    friction = v.non_negative("friction", friction)
    if method == "fixed-point" and friction != 0.0:
        raise ValueError(f"friction = {friction}: only the contact method has a plate")
    if not isinstance(exact_targets, bool):
        raise ValueError(f"exact_targets = {exact_targets!r}: expected True or False")
    if exact_targets and loading != "force":
        raise ValueError("exact_targets: only with loading = 'force' (displacement loading has no targets)")
    tol = v.positive("force_tolerance", force_tolerance)
    if unload is not None and not isinstance(unload, bool):
        raise ValueError(f"unload = {unload!r}: expected True, False or None")
    if tol >= 0.1:
        raise ValueError(f"force_tolerance = {force_tolerance}: must be < 0.1 (a fraction of the target)")
    if loading == "displacement":
        if max_travel_m is None:
            raise ValueError("max_travel_m: required for loading = 'displacement' (the plate travel "
                             "at the last point, m)")
        v.positive("max_travel_m", max_travel_m)
    elif max_travel_m is not None:
        raise ValueError("max_travel_m: only with loading = 'displacement'")
    drag = None if drag_rate_per_s is None else v.positive("drag_rate_per_s", drag_rate_per_s)
    if drag is not None and drag > MAX_DRAG_RATE_PER_S:
        raise ValueError(f"drag_rate_per_s = {drag_rate_per_s}: must be <= {MAX_DRAG_RATE_PER_S:g}")
    rest_speed = v.positive("rest_speed_m_s", rest_speed_m_s)
    limit = v.positive("rest_speed_limit_m_s", rest_speed_limit_m_s)
    if limit < rest_speed:
        raise ValueError(f"rest_speed_limit_m_s = {rest_speed_limit_m_s}: must be >= rest_speed_m_s "
                         f"({rest_speed_m_s})")
    if move_time_s is None:
        move_time_s = HYSTERESIS_MOVE_TIME_S if hysteresis else MOVE_TIME_S
    if v.positive("settle_time_s", settle_time_s) > MAX_SETTLE_TIME_S:
        raise ValueError(f"settle_time_s = {settle_time_s!r}: at most {MAX_SETTLE_TIME_S:g} s of simulated time per "
                         "point (minutes of wall time each)")
    bench = _Bench(spec, v.positive("move_time_s", move_time_s), v.positive("settle_time_s", settle_time_s),
                   rest_speed, tol, v.positive_int("max_corrections", max_corrections), limit)
    start = time.perf_counter()
    bench.build(design, young_modulus_Pa, damping_Nms_per_rad, stiffness_scale, bool(gravity),
                physics_step_s, drag, resolve_fidelity(fidelity), iterations, hysteresis, pivot_correction_s)
    model = bench.model
    unload = model.hysteresis > 0.0 if unload is None else unload
    warn_long_run(f"{spec.name} ({method})", len(targets) * bench.move_time_s, model.physics_step_s,
                  len(model.bodies), at_least=True)
    fmax = float(targets[-1]) if loading == "force" else 0.0   # displacement: the largest force reached
    result = QuasiStaticResult(spec.name, spec.tilt_deg, math.degrees(spec.pylon_angle_rad), spec.touch,
                               method, loading, fmax, friction=friction, gravity=bool(gravity),
                               design=model.design.name, young_modulus_Pa=model.young_modulus_Pa,
                               damping_Nms_per_rad=model.damping,
                               stiffness_scale={g: float((stiffness_scale or {}).get(g, 1.0))
                                                for g in bench.intended.stiffness_groups},
                               physics_step_s=model.physics_step_s, drag_rate_per_s=bench.drag,
                               lamina_contact=model.design.lamina_contact, fidelity=model.fidelity.name,
                               settle_time_s=bench.settle_time_s, rest_speed_m_s=bench.rest_speed_m_s,
                               hysteresis=model.hysteresis, configuration=model.configuration)
    steps = range(len(targets))
    if progress:
        from tqdm import tqdm
        steps = tqdm(steps, desc=f"{spec.name} ({method})", unit="point", delay=1.0)  # shown after 1 s
    if method == "fixed-point":
        bench.run_fixed_point(result, targets, steps)
        if exact_targets:
            result.deflection_at_target_m = list(result.deflection_m)
        if unload:
            bench.unload_fixed_point(result, targets)
    elif loading == "force":
        bench.run_force_control(result, targets, steps, friction, exact_targets)
        if unload:
            bench.unload_force_control(result, targets)
    else:
        bench.run_displacement(result, float(max_travel_m) * targets, steps, friction)
        result.max_force_N = float(max(result.force_N))
        if unload:
            bench.unload_displacement(result, float(max_travel_m) * targets)
    _summarise(result)
    result.simulated_time_s = model.time_s
    result.wall_time_s = time.perf_counter() - start
    return result


def run_all(tests=tuple(BENCH_TESTS), methods=("contact",), progress: bool = False,
            **options) -> list[QuasiStaticResult]:
    """Every test in ``tests`` with every method in ``methods``; options as :func:`run_quasistatic`."""
    tests, methods = list(tests), list(methods)
    if not tests:
        raise ValueError("tests: give at least one test")
    if not methods:
        raise ValueError("methods: give at least one method")
    for name in tests:
        bench_test(name)
    for m in methods:
        v.choice("method", m, METHODS)
    return [run_quasistatic(name, method=m, progress=progress, **options) for name in tests for m in methods]


# ------------------------------------------------------------------ internals
def _spec(test) -> BenchTest:
    if isinstance(test, BenchTest):
        return test
    if not isinstance(test, str):
        raise ValueError(f"test = {test!r}: unknown; allowed: {', '.join(BENCH_TESTS)}")
    return bench_test(test)


def _targets(spec: BenchTest, loading: str, max_force_N, points, forces_N) -> np.ndarray:
    """Target forces [N] (force loading) or travel fractions (displacement loading)."""
    if forces_N is not None:
        if loading != "force":
            raise ValueError("forces_N: only with loading = 'force'")
        if max_force_N is not None:
            raise ValueError("forces_N and max_force_N: give one of them")
        forces = np.array([v.positive(f"forces_N[{i}]", f.item() if isinstance(f, np.generic) else f)
                           for i, f in enumerate(forces_N)], dtype=float)
        if forces.size == 0:
            raise ValueError("forces_N: give at least one force")
        if np.any(np.diff(forces) <= 0):
            raise ValueError(f"forces_N = {forces.tolist()}: must be strictly increasing")
        _bounded_points("len(forces_N)", forces.size)
        _bounded_force("forces_N[-1]", float(forces[-1]))
        return forces
    n = _bounded_points("points", v.positive_int("points", points, minimum=2))
    steps = np.arange(1, n + 1) / n
    if loading == "displacement":
        if max_force_N is not None:
            raise ValueError("max_force_N: not used with loading = 'displacement' (give max_travel_m)")
        return steps
    fmax = spec.max_force_N if max_force_N is None else _bounded_force("max_force_N",
                                                                       v.positive("max_force_N", max_force_N))
    return fmax * steps


def _bounded_force(name: str, force_N: float) -> float:
    if force_N > MAX_BENCH_FORCE_N:
        raise ValueError(f"{name} = {force_N:g} N: above {MAX_BENCH_FORCE_N:g} N, 2.5 times the largest "
                         "load of the thesis' bench protocol (2000 N flat, §3.1); the foot would fold "
                         "and the run diverge or not come to rest. Give the force in newtons")
    return force_N


def _bounded_points(name: str, n: int) -> int:
    if n > MAX_POINTS:
        wall = describe_wall_time(n * 0.01)
        raise ValueError(f"{name} = {n}: at most {MAX_POINTS} points per curve (each point takes at "
                         f"least move_time_s of simulated time, about 10 ms of wall time for the shipped "
                         f"foot: {n} points would take about {wall})")
    return n


class _Bench:
    """One bench set-up: the drag-compensated model, the fixed point, the recording."""

    def __init__(self, spec, move_time_s, settle_time_s, rest_speed_m_s, tolerance, max_corrections,
                 rest_speed_limit_m_s=math.inf):
        self.spec = spec
        self.rest_speed_limit_m_s = rest_speed_limit_m_s
        self.last_rest = (0.0, True)     # (largest body speed [m/s], at rest) after the last settling
        self.move_time_s = move_time_s
        self.settle_time_s = settle_time_s
        self.rest_speed_m_s = rest_speed_m_s
        self.tolerance = tolerance
        self.max_corrections = max_corrections
        self.eased = False       # moves along an eased ramp (with hysteresis; see ease)
        self.force_scale_N = None  # with hysteresis, the test's largest force (see _reach_monotone)

    def build(self, design, young_modulus_Pa, damping, stiffness_scale, gravity, physics_step_s, drag,
              fidelity, iterations=None, hysteresis=0.0, pivot_correction_s=CONFIGURED):
        """The model whose rest state under the drag is the intended foot's equilibrium.

        The physics step is the intended foot's (or ``physics_step_s``); every joint
        stiffness is multiplied by e^(λ·dt) on top of ``stiffness_scale``.
        """
        design = design if isinstance(design, Design) else load_design(design)
        if design.base.kind != "pylon":
            raise ValueError(f"design {design.name!r}: the bench tests need a pylon base")
        foot = dict(fidelity=fidelity, young_modulus_Pa=young_modulus_Pa, damping_Nms_per_rad=damping,
                    pylon="clamped", gravity=gravity, ground=False,
                    iterations=PRESET if iterations is None else iterations)
        # with hysteresis, its friction torques follow from the moments under the reference load,
        # which a uniform stiffness factor does not change; pymunk's drag weakens them by the same
        # e^(-λ·dt) as the springs, a 0.4 % that is left uncompensated
        foot["hysteresis"] = hysteresis
        foot["pivot_correction_s"] = pivot_correction_s
        self.eased = bool(hysteresis)
        # the intended foot's settings give the physics step (or check ``physics_step_s``)
        intended = ModelSettings.resolve(design, stiffness_scale=stiffness_scale, physics_step_s=physics_step_s,
                                         **foot)
        dt = intended.physics_step_s
        if drag is None:
            drag = min(DEFAULT_DRAG_RATE_PER_S, 0.0099 / dt)
        self.drag = drag
        bias = drag * dt
        if bias > MAX_DRAG_BIAS:
            raise ValueError(f"drag_rate_per_s = {drag}: λ·dt = {bias:.3g} with the physics step {dt:.3g} s; "
                             f"must be <= {MAX_DRAG_BIAS:g}")
        factor = math.exp(bias)
        scale = {g: (stiffness_scale or {}).get(g, 1.0) * factor for g in intended.geometry.stiffness_groups}
        # the intended foot's solver iterations too (a configuration's own, where it names them)
        foot["iterations"] = intended.iterations
        model = FootModel.from_settings(ModelSettings.resolve(
            design, stiffness_scale=scale, physics_step_s=dt, drag_rate_per_s=drag, **foot))
        model.place(self.spec.pylon_angle_rad, 0.0)
        self.model, self.intended = model, intended.geometry
        self.young_modulus_Pa, self.stiffness_scale = young_modulus_Pa, stiffness_scale
        self.fidelity = fidelity
        if gravity:
            self.rest("settling under the foot's weight")
        self.ankle_x = model.sensors().ankle_m[0]
        self.segment, self.point = fixed_point(self.intended, self.spec)

    def static_deflection(self, force_N: float) -> float:
        """Fixed-point deflection by the static solver (a first guess: without lamina contact)."""
        plain = self.intended
        if plain.design.lamina_contact:
            plain, _ = preset_geometry(dataclasses.replace(plain.design, lamina_contact=False), self.fidelity,
                                       young_modulus_Pa=self.young_modulus_Pa,
                                       stiffness_scale=self.stiffness_scale)
        return float(static_fixed_point_deflection(plain, self.spec, [force_N])[0])

    def rest(self, where: str):
        """Step at the constant (compensated) drag until the foot is at rest."""
        model = self.model
        check = max(1, round(0.002 / model.physics_step_s)) * model.physics_step_s  # whole physics steps
        bias = model.drag_rate_per_s * model.physics_step_s
        rest = model.settle(max_time_s=self.settle_time_s, speed_tolerance_m_s=self.rest_speed_m_s,
                            drag_rate_per_s=model.drag_rate_per_s, bias_tolerance=1.01 * bias,
                            check_every_s=check)
        if not rest.settled and not rest.max_speed_m_s <= self.rest_speed_limit_m_s:
            raise QuasiStaticError(f"{where}: the foot did not come to rest within {self.settle_time_s} s of "
                                   f"simulated time (largest speed {rest.max_speed_m_s:.3g} m/s, above "
                                   f"rest_speed_limit_m_s = {self.rest_speed_limit_m_s:g}); raise "
                                   "settle_time_s (--settle-time-s)")
        self.last_rest = (float(rest.max_speed_m_s), bool(rest.settled))
        return rest.sensors

    def _lowest_surface(self) -> tuple[float, float]:
        """x and height [m] of the lowest point of the foot's contact shapes, now."""
        best = (0.0, math.inf)
        outline = self.model.outline()
        for ends, radius in zip(outline.capsules_m.tolist(), outline.radii_m.tolist()):
            for x, y in ends:
                if y - radius < best[1]:
                    best = (x, y - radius)
        return best

    def _record(self, result, force, target, deflection, contact_x, corrections):
        result.force_N.append(float(force))
        result.target_force_N.append(None if target is None else float(target))
        result.deflection_m.append(float(deflection))
        result.contact_x_m.append(float(contact_x))
        result.corrections.append(int(corrections))
        speed, settled = self.last_rest
        result.rest_speed_reached_m_s.append(speed)
        if not settled:
            result.unsettled_points.append(len(result.force_N) - 1)

    def ease(self, apply, start: float, end: float) -> None:
        """Step through ``move_time_s`` calling ``apply`` with a value going from ``start`` to
        ``end`` along a smoothstep (3u² − 2u³, no jump in rate at either end): what it excites
        of the foot's modes falls as 1/(ω·T)² rather than 1/(ω·T) for a linear ramp."""
        for r in range(1, EASED_STEPS + 1):
            u = r / EASED_STEPS
            apply(start + (end - start) * u * u * (3.0 - 2.0 * u))
            self.model.step(self.move_time_s / EASED_STEPS)

    def _move_plate(self, offset_m: float) -> None:
        if self.eased:
            self.ease(self.model.move_plate, self.plate_offset, offset_m)
        else:
            self.model.move_plate(offset_m)
            self.model.step(self.move_time_s)
        self.plate_offset = offset_m

    def _start_plate(self, result, friction):
        x, y0 = self._lowest_surface()
        self.model.add_plate((0.0, 1.0), y0, friction=friction)
        self.plate_offset = y0
        self._record(result, 0.0, 0.0 if result.loading == "force" else None, 0.0, x - self.ankle_x, 0)
        return y0

    def _press(self, offset_m: float, where: str) -> tuple[float, float]:
        """Move the plate to ``offset_m``, rest, and read the plate force and contact x."""
        self._move_plate(offset_m)
        sensors = self.rest(where)
        if sensors.plate_cop_m is None or sensors.plate_force_N <= 0.0:
            raise QuasiStaticError(f"{where}: the plate does not touch the foot at rest")
        return sensors.plate_force_N, sensors.plate_cop_m[0] - self.ankle_x

    def _reach(self, y0, target, travel, force, k, where, below, above):
        """Plate travel at which the foot pushes ``target`` [N] within the tolerance, from the
        point (``travel``, ``force``) with the tangent ``k``; ``below`` / ``above``: the
        bracket [travel, force] known under / over the target (or None). Returns the travel,
        force, contact x, corrections and every press (travel, force)."""
        if self.eased:
            return self._reach_monotone(y0, target, travel, force, k, where, below, above)
        return self._reach_secant(y0, target, travel, force, k, where, below, above)

    def _reach_secant(self, y0, target, travel, force, k, where, below, above):
        """:meth:`_reach` by secant steps, false position once the target is bracketed."""
        d = travel + (target - force) / k
        tried = []
        last_side = 0
        for corrections in range(self.max_corrections + 1):
            f, x = self._press(y0 + d, where)
            tried.append((d, f))
            if abs(f - target) <= self.tolerance * target:
                break
            side = -1 if f < target else 1
            if side < 0 and (below is None or d > below[0]):
                below = [d, f]
            elif side > 0 and (above is None or d < above[0]):
                above = [d, f]
            (da, fa), (db, fb) = (tried[-2] if len(tried) > 1 else (travel, force)), tried[-1]
            slope = (fb - fa) / (db - da) if db != da else 0.0
            if not slope > 0.0:
                slope = k      # a contact change between the two tries: use the last tangent
            d = db + (target - fb) / slope
            if above is not None and below is not None:
                # bracketed (a new part of the sole may meet the plate in between): false
                # position on the bracket, Illinois-weighted so that an end kept twice in a
                # row does not stall it
                if side == last_side:
                    kept = above if side < 0 else below
                    kept[1] = target + 0.5 * (kept[1] - target)
                (d0, f0), (d1, f1) = below, above
                d = d0 + (d1 - d0) * (target - f0) / (f1 - f0)
            last_side = side
        else:
            # with the hysteresis (after a press past the target, _reach_monotone) a press in the
            # friction band can jump past a light target's own tolerance every time: the last
            # press stands if it is within the tolerance of the test's largest force
            if not (self.force_scale_N and abs(f - target) <= self.tolerance * self.force_scale_N):
                raise QuasiStaticError(f"{where}: the plate force {f:.6g} N is not within "
                                       f"{self.tolerance:.3%} of the target after {self.max_corrections} "
                                       "corrections")
        return d, f, x, corrections, tried

    def _reach_monotone(self, y0, target, travel, force, k, where, below, above):
        """:meth:`_reach` for the hysteretic foot: the plate only ever moves on (down while
        loading, up while unloading), each press aimed at ``MONOTONE_AIM`` of the remaining gap
        by the latest secant, so that the foot stays on one branch of its loop and a point's
        deflection does not depend on how it was reached (with friction a press back and forth
        lands anywhere in the band). A press that passes the target (a new part of the sole meets
        the plate and the foot stiffens) is taken if it is within the tolerance of the test's
        largest force; farther, the secant steps of :meth:`_reach_secant` take over from it."""
        direction = 1.0 if above is None else -1.0       # loading: the force rises with the travel
        tol_N = self.tolerance * target
        tried = []
        d_last, f_last, slope = travel, force, k
        for corrections in range(self.max_corrections + 1):
            gap = target - f_last
            aim = gap if abs(gap) <= 2.0 * tol_N else MONOTONE_AIM * gap
            d = d_last + aim / slope
            if (d - d_last) * direction <= 0.0:          # never back: a flat or wrong-signed slope
                d = d_last + direction * abs(aim) / max(k, slope)
            f, x = self._press(y0 + d, where)
            tried.append((d, f))
            if abs(f - target) <= tol_N:
                break
            if (target - f) * direction < 0.0:           # passed the target
                if self.force_scale_N and abs(f - target) <= self.tolerance * self.force_scale_N:
                    break
                secant = (f - f_last) / (d - d_last)
                bracket = {"below": [d_last, f_last], "above": [d, f]} if direction > 0 else \
                    {"below": [d, f], "above": [d_last, f_last]}
                d, f, x, more, rest = self._reach_secant(y0, target, d, f, secant if secant > 0.0 else slope,
                                                         where, **bracket)
                return d, f, x, corrections + 1 + more, tried + rest
            secant = (f - f_last) / (d - d_last)
            if secant > 0.0:
                slope = secant
            d_last, f_last = d, f
        else:
            raise QuasiStaticError(f"{where}: the plate force {f:.6g} N is not within "
                                   f"{self.tolerance:.3%} of the target after {self.max_corrections} "
                                   "corrections")
        if len(tried) == 1 or (tried[-1][1] - target) * direction > 0.0:
            # for exact targets (footenv fit): the last point before, on the same branch
            tried.insert(0, (d_last, f_last) if len(tried) > 1 else (travel, force))
        return d, f, x, corrections, tried

    def run_force_control(self, result, targets, steps, friction, exact_targets=False):
        # with the hysteresis, the force a press past its target is measured against (_reach_monotone)
        self.force_scale_N = float(targets[-1]) if self.eased else None
        y0 = self._start_plate(result, friction)
        if exact_targets:
            result.deflection_at_target_m.append(0.0)
        travel, force = 0.0, 0.0
        k = targets[-1] / self.static_deflection(targets[-1])   # first guess: the fixed-point stiffness
        for i in steps:
            target = float(targets[i])
            where = f"{result.name}: point {i + 1} (target {target:.6g} N)"
            d, f, x, corrections, tried = self._reach(y0, target, travel, force, k, where,
                                                      below=[travel, force], above=None)
            if exact_targets:
                if len(tried) == 1 and not self.eased:   # a second press, aimed by the chord from the last point
                    chord = (f - force) / (d - travel)
                    d = d + (target - f) / (chord if chord > 0.0 else k)
                    f, x = self._press(y0 + d, where)
                    tried.append((d, f))
                result.deflection_at_target_m.append(_at_target(tried, target))
            k = (f - force) / (d - travel)
            travel, force = d, f
            self._record(result, f, target, d, x, corrections)
        self.y0, self.tangent = y0, k

    def _record_unloading(self, result, force, deflection):
        result.unloading_force_N.append(float(force))
        result.unloading_deflection_m.append(float(deflection))

    def _withdraw(self, result, travel, force, k):
        """The plate eased to where the last unloading point's tangent ``k`` puts zero force, then
        withdrawn, the foot at rest: its residual deflection is the last unloading point."""
        for offset in (self.y0 + max(travel - force / k, 0.0), self.y0 - PLATE_WITHDRAWAL_M):
            self._move_plate(offset)
            self.rest(f"{result.name}: unloading to 0 N")
        self._record_unloading(result, 0.0, self._lowest_surface()[1] - self.y0)

    def unload_force_control(self, result, targets):
        """Back down through the targets below the maximum, each within the tolerance, then off."""
        travel, force = result.deflection_m[-1], result.force_N[-1]
        self._record_unloading(result, force, travel)
        k = self.tangent
        for i in range(len(targets) - 2, -1, -1):
            target = float(targets[i])
            d, f, _, _, _ = self._reach(self.y0, target, travel, force, k, f"{result.name}: unloading "
                                        f"to {target:.6g} N", below=None, above=[travel, force])
            k = (force - f) / (travel - d) if travel != d else k
            travel, force = d, f
            self._record_unloading(result, f, d)
        self._withdraw(result, travel, force, k)

    def unload_displacement(self, result, travels):
        self._record_unloading(result, result.force_N[-1], result.deflection_m[-1])
        for i in range(len(travels) - 2, -1, -1):
            d = float(travels[i])
            f, _ = self._press(self.y0 + d, f"{result.name}: unloading (travel {d * 1e3:.4g} mm)")
            self._record_unloading(result, f, d)
        travel, force = result.unloading_deflection_m[-1], result.unloading_force_N[-1]
        self._withdraw(result, travel, force, force / travel if travel > 0.0 else math.inf)

    def run_displacement(self, result, travels, steps, friction):
        y0 = self._start_plate(result, friction)
        self.y0 = y0
        for i in steps:
            d = float(travels[i])
            f, x = self._press(y0 + d, f"{result.name}: point {i + 1} (travel {d * 1e3:.4g} mm)")
            self._record(result, f, None, d, x, 0)

    def _move_load(self, previous: float, target: float, ramp: int) -> None:
        """The fixed-point load from ``previous`` to ``target`` [N] over ``move_time_s``."""
        model, segment, point = self.model, self.segment, tuple(self.point)
        if self.eased:
            self.ease(lambda force: model.set_load("bench", segment, point, (0.0, force)), previous, target)
            return
        for r in range(1, ramp + 1):   # the load rises linearly over move_time_s
            force = previous + (target - previous) * r / ramp
            model.set_load("bench", segment, point, (0.0, force))
            model.step(self.move_time_s / ramp)

    def run_fixed_point(self, result, targets, steps):
        model, segment, point = self.model, self.segment, tuple(self.point)
        x0, y0 = model.to_world(segment, point)
        self._record(result, 0.0, 0.0, 0.0, x0 - self.ankle_x, 0)
        ramp = 10
        previous = 0.0
        for i in steps:
            target = float(targets[i])
            self._move_load(previous, target, ramp)
            self.rest(f"{result.name}: point {i + 1} (load {target:.6g} N)")
            x, y = model.to_world(segment, point)
            self._record(result, target, target, y - y0, x - self.ankle_x, 0)
            previous = target
        self.load_start_y = y0

    def unload_fixed_point(self, result, targets):
        """The load ramped back down through the targets below the maximum, then to 0."""
        model, segment, point = self.model, self.segment, tuple(self.point)
        self._record_unloading(result, result.force_N[-1], result.deflection_m[-1])
        ramp, previous = 10, float(targets[-1])
        for target in [float(t) for t in targets[-2::-1]] + [0.0]:
            self._move_load(previous, target, ramp)
            self.rest(f"{result.name}: unloading (load {target:.6g} N)")
            self._record_unloading(result, target, model.to_world(segment, point)[1] - self.load_start_y)
            previous = target


def _at_target(tried, target: float) -> float:
    """Plate travel at exactly ``target`` force: linear through the two presses
    ``(travel, force)`` nearest the target in force (interpolated or extrapolated; a
    bracketing press far away would carry the curve's curvature, and kinks, into it)."""
    near, *others = sorted(tried, key=lambda p: abs(p[1] - target))
    other = next((p for p in others if p[1] != near[1]), None)
    if other is None or near[1] == target:
        return float(near[0])
    return float(near[0] + (target - near[1]) * (other[0] - near[0]) / (other[1] - near[1]))


def loop_percent(force_N, deflection_m, unloading_force_N, unloading_deflection_m) -> float:
    """The hysteresis loop's area over the loading work [%]: 100·(W_load − W_unload)/W_load,
    both works by trapezoids over the recorded points (the unloading branch from the
    maximum down to its last point, the residual deflection)."""
    load = float(np.trapezoid(force_N, deflection_m))
    back = -float(np.trapezoid(unloading_force_N, unloading_deflection_m))
    if not load > 0.0:
        raise ValueError(f"loading work = {load:.6g} J: the loading branch does no work")
    return 100.0 * (load - back) / load


def _summarise(result: QuasiStaticResult) -> None:
    if result.unloading_force_N:
        result.hysteresis_percent = loop_percent(result.force_N, result.deflection_m,
                                                 result.unloading_force_N, result.unloading_deflection_m)
    f = np.array(result.force_N)
    d = np.array(result.deflection_m)
    fmax = float(f.max())
    result.secant_stiffness_N_per_m = float(fmax / d[np.argmax(f)])
    lo, hi = (tangent_stiffness(f, d, frac * fmax, TANGENT_HALF_WIDTH * fmax) for frac in TANGENT_FRACTIONS)
    result.tangent_stiffness_N_per_m = {"at_20_percent": lo, "at_90_percent": hi}
    result.tangent_stiffness_ratio = float(hi / lo)
