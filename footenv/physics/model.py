"""The physics model: a foot design assembled in a pymunk space and stepped.

:class:`FootModel` is what every face of footenv (protocols, Gymnasium environment, FMU,
command line) drives, through the same few calls: set loads or the pylon angle,
:meth:`FootModel.step`, and :meth:`FootModel.sensors`. It steps and holds the loads; the
pieces it is made of each have a module:

* :mod:`~footenv.physics.settings`: the preset and the overrides, resolved once into frozen
  :class:`~footenv.physics.settings.ModelSettings` (the chain, joint damping, physics step and
  why, solver settings, limits);
* :mod:`~footenv.physics.assembly`: the pymunk space (bodies, pivots, joint springs, capsules,
  ground, sole pads, servo) and its readouts in plain numbers;
* :mod:`~footenv.physics.sensing`: contact impulses, the momentum-balance GRF, :class:`Sensors`;
* :mod:`~footenv.physics.substeps`: a step as substeps with contacts read on a few;
* :mod:`~footenv.physics.loads` and :mod:`~footenv.physics.plate`: held forces and the bench plate;
* :mod:`~footenv.physics.solver_state`: the solver's private state, for step changes and copies.

Modelling choices
-----------------
* One pymunk body per rigid piece of :mod:`footenv.chain.geometry`, pivots at the nodes and a
  ``DampedRotarySpring`` per joint; capsules on the lamina mid-lines, half the local thickness
  in radius, so the sole surface is where the lamina surface is (:mod:`~footenv.physics.assembly`).
  Collision slop and bias are set in metres and seconds, keel–heel friction is the design's
  ``lamina_friction`` (:mod:`footenv.design.contact`).
* The pylon (the design's base) is ``"clamped"`` (kinematic: pose prescribed,
  rotating about the ankle point by :meth:`FootModel.set_pylon_angle`), ``"servo"``
  (dynamic in translation; its angle is held to the prescribed one by a stiff,
  critically damped rotary spring to a kinematic reference body, whose torque
  is the pylon moment), or ``"free"``. A wall base is always clamped.
* ``sole_layer`` adds foam pads under the ground-facing segments, on damped
  springs (:mod:`footenv.chain.sole`); the laminas still meet the ground if it bottoms out.
* The physics step is fixed; :meth:`FootModel.step` takes equal substeps no longer than
  it. The default step is from :mod:`footenv.chain.stability`.
* ``inertia_scale`` s multiplies the segment masses and moments (the pylon
  keeps its own); gravity on the segments is divided by s, so weights and
  statics are unchanged while the stable step grows by √s. The segments'
  inertial forces grow by s, a cost in dynamic accuracy that the benchmark
  measures.

Sign conventions: x forward, y up, angles counter-clockwise positive. The pylon
angle is the rotation of the pylon from its design pose (vertical for the
shipped foot): positive tilts the pylon top backwards, i.e. the foot ahead of
the shank, as at heel strike.
"""

from __future__ import annotations

import functools
import math


from ..chain.configurations import CONFIGURED, DEFAULT_CONFIGURATION
from ..common import validation as v
from ..common.plausibility import BODY_WEIGHT_REFUSE_N
from ..design.designs import Design
from . import budget, sensing
from .assembly import GRAVITY_M_S2, SERVO_OMEGA_RAD_S, SERVO_STEP_NUMBER, Assembly
from .loads import AppliedLoad, ConstantForce
from .plate import Plate
from .sensing import BALANCE_FLOOR, ContactTotals, Sensors
from .settings import MAX_DRAG_RATE_PER_S, PRESET, PYLON_MODES, ModelSettings, check_drag_rate
from .settle import SettleResult, settle
from .substeps import run_substeps

__all__ = ["BALANCE_FLOOR", "GRAVITY_M_S2", "MAX_DRAG_RATE_PER_S", "MIN_SUBSTEP_FRACTION", "PYLON_MODES",
           "SERVO_OMEGA_RAD_S", "SERVO_STEP_NUMBER", "FootModel", "Sensors", "SettleResult",
           "SimulationDiverged"]

# A step shorter than this fraction of the physics step only advances the clock
# (see FootModel.step): its effect on the state is below the solver's tolerance,
# while a substep that short divides the solver's velocity corrections by it.
MIN_SUBSTEP_FRACTION = 1e-3


class SimulationDiverged(RuntimeError):
    """The simulation left its valid range (NaN, bodies flying apart, joints drifting)."""


def _setting(name: str, doc: str = ""):
    return property(lambda self: getattr(self.settings, name), doc=doc or f"``settings.{name}``")


def _reading(name: str):
    method = getattr(Assembly, name)

    @functools.wraps(method)
    def read(self, *args):
        return method(self.assembly, *args)
    return read


def _older_preset_spellings(options: dict) -> dict:
    """``options`` with the spellings of "the preset's value" from before PRESET replaced by it:
    None for ``step_safety`` and ``iterations``, ``"default"`` for ``contact_samples`` (whose
    None keeps its meaning, every substep)."""
    for name in ("step_safety", "iterations"):
        if options[name] is None:
            options[name] = PRESET
    if isinstance(options["contact_samples"], str) and options["contact_samples"] == "default":
        options["contact_samples"] = PRESET
    return options


def _part(name: str, doc: str = ""):
    return property(lambda self: getattr(self.assembly, name), doc=doc or f"``assembly.{name}`` (pymunk)")


# the foot placed at most a quarter turn from upright: beyond it the sole would face away from the ground
MAX_PLACE_ANGLE_RAD = 0.5 * math.pi

class FootModel:
    """A foot (or beam) design simulated in pymunk.

    Parameters
    ----------
    design: name of a shipped design, path of a design file, or a :class:`Design`.
    young_modulus_Pa, damping_Nms_per_rad: override the design's material.
    pylon: ``"clamped"``, ``"servo"`` or ``"free"`` (see module doc).
    gravity: include gravity (9.81 m/s², -y).
    ground: add the flat ground (y = ``ground_height_m``) with ``ground_friction``.
    physics_step_s: fixed physics step; default from the stability estimate.
    step_safety: fraction of the stability limit 2/ω_max for the default step.

    fidelity: a preset of :mod:`footenv.chain.fidelity` (``"thesis"``, ``"standard"``, the
        default, or ``"fast"``): the chain resolution, rotary-inertia scaling and
        solver settings. The keyword arguments below override its settings.
    ``step_safety``, ``iterations``, ``contact_samples``, ``reduced_joints`` and
        ``rotary_inertia_shift`` default to the preset's (:data:`~footenv.physics.settings.PRESET`;
        ``step_safety`` and ``iterations`` also take None and ``contact_samples`` ``"default"``
        for it). The shipped presets all use step safety 0.5 and 10 iterations, and read 20
        (thesis), 10 (standard) or 5 (fast) contact samples, chosen with ``footenv bench``;
        the realistic foot (the default configuration) runs ``standard`` with 7 iterations and
        ``fast`` with 5 where the preset's numerics are left as they are
        (:mod:`footenv.chain.configurations`).
    reduced_joints: joints kept per lamina, e.g. ``{"keel": 7, "heel": 4}``
        (:mod:`footenv.chain.reduction`); None keeps the design's full chain.
    rotary_inertia_shift: allowed relative shift of the lowest three natural
        frequencies for the rotary-inertia scaling (:mod:`footenv.chain.inertia`); None or 0
        switches it off.
    iterations: pymunk solver iterations per step.
    pivot_correction_s: the time constant [s] with which the solver closes a gap opened at a
        pivot joint (Chipmunk's error bias e^(−1/τ)); default the configuration's: 1.5 ms for
        every foot but the ideal one, which keeps Chipmunk's default (about 0.16 s) as the
        thesis' chain did; None for Chipmunk's default; at least 1.4 ms
        (:mod:`footenv.chain.configurations`).
    inertia_scale: multiplies segment masses and moments, keeping their weight (>= 1 speeds up).
    drag_rate_per_s: uniform velocity drag λ [1/s] (v ← v·e^(−λ·dt)), for quasi-static
        tests only; 0 (default) for dynamics, at most ``MAX_DRAG_RATE_PER_S`` (700). It biases
        static deflections by the factor e^(λ·dt) (see :meth:`settle`), so keep λ·dt ≪ 0.01.
    divergence_tolerance_m: largest allowed joint separation.
    contact_samples: how many substeps of each :meth:`step`, evenly spread and
        ending with the last, have their contact impulses read for the sensors
        (GRF, COP, plate force); None reads every substep. Reading a contact costs
        a Python callback, which dominates the cost of a substep; the benchmark
        measures the accuracy of the default against reading every substep.
    structural_damping_ratio: ζ of the laminate's stiffness-proportional damping at the foot's
        first mode, b_i = β·k_i added to the uniform damping (:mod:`footenv.chain.damping`); default 0.
    lamina_contact: keel-heel contact on or off; default the design's ``lamina_contact``
        (off for the shipped foot, as the thesis' Single model; :mod:`footenv.design.contact`).
    configuration: ``"realistic"`` (the default: ``hysteresis`` 0.1 and ``sole_layer``
        ``"mounts"``) or ``"ideal"`` (the thesis' lossless bare foot: 0 and none); see
        :mod:`footenv.chain.configurations`. ``hysteresis`` and ``sole_layer`` given override it;
        :attr:`configuration` names the configuration the model's values match, or ``"custom"``.
    sole_layer: a compliant, damped layer under the sole (:mod:`footenv.chain.sole`): a name
        (``"none"``, ``"shoe"``, ``"mounts"``), a :class:`~footenv.chain.sole.SoleLayer` or
        :class:`~footenv.chain.mounts.MountLayer`, or None (the bare foot); default the
        configuration's, which is none for a design without sole segments or without ground.
        Its springs can shorten the default physics step.
    hysteresis: the laminate's rate-independent loss, the share of a slow body-weight load cycle's
        work lost, as Coulomb friction in every joint solved by Chipmunk
        (:mod:`~footenv.physics.hysteresis`); 0 switches it off, at most 0.5; default the
        configuration's.
    stiffness_scale: joint stiffness factors by group, e.g. ``{"keel": 1.0, "heel": 1.0,
        "junction": 1.0}`` (see :func:`footenv.chain.geometry.build_geometry`); default none.

    :meth:`from_settings` builds a model from resolved :class:`~footenv.physics.settings.ModelSettings`.
    """

    def __init__(self, design: Design | str = "variflex", *, fidelity=None, young_modulus_Pa=None,
                 damping_Nms_per_rad=None, pylon: str = "clamped", gravity: bool = True,
                 ground: bool = True, ground_height_m: float = 0.0, ground_friction: float = 0.8,
                 physics_step_s=None, step_safety=PRESET, iterations=PRESET, inertia_scale: float = 1.0,
                 drag_rate_per_s: float = 0.0, divergence_tolerance_m=None, stiffness_scale=None,
                 contact_samples=PRESET, lamina_contact=None, reduced_joints=PRESET,
                 rotary_inertia_shift=PRESET, structural_damping_ratio: float = 0.0, sole_layer=CONFIGURED,
                 hysteresis=CONFIGURED, configuration: str = DEFAULT_CONFIGURATION,
                 pivot_correction_s=CONFIGURED):
        options = {name: value for name, value in locals().items() if name not in ("self", "design")}
        self._start(ModelSettings.resolve(design, **_older_preset_spellings(options)))

    @classmethod
    def from_settings(cls, settings: ModelSettings) -> "FootModel":
        """A model built from resolved settings (:meth:`ModelSettings.resolve`)."""
        model = cls.__new__(cls)
        model._start(settings)
        return model

    def _start(self, settings: ModelSettings) -> None:
        self.settings = settings
        self.drag_rate_per_s = settings.drag_rate_per_s      # changed by set_drag_rate and settle
        self.assembly = Assembly(settings, self.drag_rate_per_s)
        self.time_s = 0.0
        self._loads: dict[str, AppliedLoad] = {}
        self._plate: Plate | None = None
        self._pylon_force = (0.0, 0.0)
        self._target_angle = 0.0
        self._last_rate = None
        self._unloaded_distance = self.assembly.marker_distances()
        self.substep_s = self.physics_step_s     # the substep length of the last step [s]
        self._diverged = False

    # the settings, read-only (ModelSettings documents them)
    design, fidelity, geometry, chain_info = map(_setting, ("design", "fidelity", "geometry", "chain_info"))
    young_modulus_Pa, damping = _setting("young_modulus_Pa"), _setting("damping_Nms_per_rad")
    structural_damping_ratio = _setting("structural_damping_ratio")
    hysteresis, configuration = _setting("hysteresis"), _setting("configuration")
    joint_friction_Nm = _setting("joint_friction_Nm", "Friction torque T_j [N·m] per joint, None when off.")
    joint_damping_Nms_per_rad = _setting("joint_damping_Nms_per_rad")
    stability, physics_step_s = _setting("stability"), _setting("physics_step_s")
    sole_layer, pads, sole_step_limit_s = map(_setting, ("sole_layer", "pads", "sole_step_limit_s"))
    iterations, contact_samples = _setting("iterations"), _setting("contact_samples")
    pivot_correction_s = _setting("pivot_correction_s",
                                  "The pivots' error-correction time constant [s]; None: Chipmunk's default.")
    pylon_mode, inertia_scale, gravity = map(_setting, ("pylon_mode", "inertia_scale", "gravity"))
    ground_friction, ground_height_m = _setting("ground_friction"), _setting("ground_height_m")
    divergence_tolerance_m = _setting("divergence_tolerance_m")
    # the pymunk objects, for tests and users; faces read the model through its methods
    space, bodies, base = _part("space"), _part("bodies"), _part("base", "The base (pylon) body.")
    shapes, pad_bodies, ground_shape = _part("shapes"), _part("pad_bodies"), _part("ground_shape")
    pivots, springs, servo, servo_body = _part("pivots"), _part("springs"), _part("servo"), _part("servo_body")
    servo_stiffness_Nm_per_rad = _part("servo_stiffness_Nm_per_rad")

    # ------------------------------------------------------------ copies
    def __getstate__(self) -> dict:
        """State for :mod:`copy` and :mod:`pickle`: a copy continues bit-identically.

        pymunk pickles the space (bodies, constraints, the handlers bound to the contact reader,
        cached contact impulses); the solver state pymunk keeps private is added here
        (:mod:`footenv.physics.solver_state`). Taking a copy re-inserts the original's shapes
        into its collision index in a copy's order (``canonical_collision_order``): from then on
        the original solves its contacts in that order, so its later steps can differ, by the
        solver's tolerance, from a run never copied. Pickles are for the same footenv and
        pymunk versions (pymunk checks its own); a saved FMU state is such a pickle.
        """
        self.assembly.solver_state.canonical_collision_order()
        state = self.__dict__.copy()
        state["_private_solver_state"] = self.assembly.solver_state.private_state()
        return state

    def __setstate__(self, state: dict) -> None:
        private = state.pop("_private_solver_state")
        self.__dict__.update(state)
        self.assembly.solver_state.restore(private)

    def _rebuild(self) -> None:
        """A new pymunk space for a model that diverged (its bodies, contacts and
        the solver's warm start are garbage); loads and the plate are kept."""
        loads = {name: (self.bodies.index(h.body), h.local, h.force_N) for name, h in self._loads.items()}
        self.assembly = Assembly(self.settings, self.drag_rate_per_s)
        self._loads = {}
        for name, (i, local, force) in loads.items():
            body = self.bodies[i]
            self._loads[name] = AppliedLoad(body, local, force, ConstantForce(self.space, body, local, force))
        self.assembly.pylon_load.set(self._pylon_force)
        if self._plate is not None:
            self._plate = self._plate.rebuilt(self.space)
            self.assembly.contacts.plate_normal = self._plate.normal
        self._diverged = False

    # ------------------------------------------------------------- pose
    def place(self, pylon_angle_rad: float = 0.0, clearance_m: float = 0.0) -> None:
        """Put the undeformed foot, at rest, rotated by ``pylon_angle_rad`` about the
        ankle and lowered so that its lowest sole point is ``clearance_m`` above
        the ground. Resets time, loads' history and the prescribed angle."""
        self._require_pylon("place")
        angle = v.finite("pylon_angle_rad", pylon_angle_rad)
        if abs(angle) > MAX_PLACE_ANGLE_RAD:
            raise ValueError(f"pylon_angle_rad = {pylon_angle_rad!r}: expected an angle within ±{MAX_PLACE_ANGLE_RAD:.4g} rad "
                             "(±90°, the foot on the ground below its ankle); is it in degrees?")
        clearance = v.non_negative("clearance_m", clearance_m)
        if self._diverged:
            self._rebuild()
        self.assembly.pose(angle, clearance)
        self._target_angle = angle
        self.time_s = 0.0
        self.assembly.contacts.restart()    # no reading from before the placing
        self._last_rate = None
        for force in self._active_forces():
            force.refresh()

    # ------------------------------------------------------------- loads
    def set_pylon_force(self, force_N) -> None:
        """Force [N] (x, y, world frame) applied at the design's load point on the pylon."""
        self._require_pylon("set_pylon_force")
        fx, fy = v.vector("force_N", force_N, 2)
        if self.pylon_mode == "clamped" and (fx or fy):
            raise ValueError("set_pylon_force: the pylon is 'clamped'; use pylon='servo' or 'free'")
        self._pylon_force = (fx, fy)
        self.assembly.pylon_load.set((fx, fy))

    def set_load(self, name: str, on: str, point_m, force_N) -> None:
        """A dead load: ``force_N`` (world x, y) at the point of body ``on`` that is at
        ``point_m`` in the undeformed design. ``on`` is a segment name or "base".
        Replaces a load of the same ``name``."""
        body = self.bodies[self.geometry.body_of(on)]
        px, py = v.point("point_m", point_m)
        fx, fy = v.point("force_N", force_N)
        local = self.assembly.local(on, (px, py))
        old = self._loads.get(name)
        if old is not None and (old.body is not body or old.local != local):
            old.constant.remove()
            old = None
        force = old.constant if old is not None else ConstantForce(self.space, body, local)
        force.set((fx, fy))
        self._loads[name] = AppliedLoad(body, local, (fx, fy), force)

    def remove_load(self, name: str) -> None:
        """Remove the load called ``name`` (nothing happens if there is none)."""
        old = self._loads.pop(name, None)
        if old is not None:
            old.constant.remove()

    def clear_loads(self) -> None:
        """Remove every applied load (segment loads and the pylon force)."""
        for name in list(self._loads):
            self.remove_load(name)
        if self.design.base.kind == "pylon":
            self._pylon_force = (0.0, 0.0)
            self.assembly.pylon_load.set((0.0, 0.0))

    def set_pylon_angle(self, angle_rad: float) -> None:
        """Prescribed pylon angle [rad] reached at the end of the next :meth:`step`
        (linear in time over it). For "clamped" the pylon rotates about the ankle
        point; for "servo" the angle servo follows it; "free" refuses."""
        self._require_pylon("set_pylon_angle")
        if self.pylon_mode == "free":
            raise ValueError("set_pylon_angle: the pylon is 'free'; use pylon='clamped' or 'servo'")
        self._target_angle = v.finite("angle_rad", angle_rad)

    def _require_pylon(self, what: str) -> None:
        if self.design.base.kind != "pylon":
            raise ValueError(f"{what}: design {self.design.name!r} has no pylon (base is a wall)")

    def _active_forces(self):
        yield self.assembly.pylon_load
        yield from self.assembly.forces.values()
        for load in self._loads.values():
            yield load.constant

    # --------------------------------------------------------------- plate
    def add_plate(self, normal, offset_m: float, friction: float = 0.3, half_length_m: float = 0.3) -> None:
        """A rigid, kinematic plate (:class:`~footenv.physics.plate.Plate`): the line
        {x : n·x = offset} with the foot on the side the unit ``normal`` points to. Move it with
        :meth:`move_plate`. ``friction`` is the plate-foot friction coefficient; the plate spans
        ``half_length_m`` either side of the point of the line nearest the origin."""
        if self._plate is not None:
            raise ValueError("add_plate: the model already has a plate; move it with move_plate")
        self._plate = Plate(self.space, normal, offset_m, friction, half_length_m, self.ground_friction)
        self.assembly.contacts.plate_normal = self._plate.normal

    def move_plate(self, offset_m: float) -> None:
        """Move the plate along its normal to ``offset_m`` over the next :meth:`step`."""
        if self._plate is None:
            raise ValueError("move_plate: no plate; call add_plate first")
        self._plate.move(offset_m)

    # --------------------------------------------------------------- step
    def step(self, duration_s: float) -> Sensors:
        """Advance by ``duration_s`` in equal substeps no longer than the physics
        step; returns the sensors at the end. Raises :class:`SimulationDiverged`.

        Any duration gives the forces that act: when the substep length changes,
        the solver's warm start is rescaled (:mod:`footenv.physics.solver_state`), so a
        step of 1 µs after steps of 10 ms reports the same standing GRF. A
        duration below ``MIN_SUBSTEP_FRACTION`` (1e-3) physics steps only
        advances the clock: the state and the readings of the last step stay
        (loads, pylon angle and plate targets apply over the next step).
        """
        duration = v.positive("duration_s", duration_s)
        asm = self.assembly
        n_sub = budget.check_step(duration, self.physics_step_s, len(asm.bodies) + len(asm.pad_bodies))
        dt = duration / n_sub
        if dt < MIN_SUBSTEP_FRACTION * self.physics_step_s:
            self.time_s += duration
            return self.sensors()
        asm.solver_state.prepare(dt)   # substeps of a new length: keep the solver's warm start consistent
        asm.contacts.totals = acc = ContactTotals()
        clamped_pylon = self.pylon_mode == "clamped" and self.design.base.kind == "pylon"
        angle0 = asm.base.angle if asm.servo is None else asm.servo_body.angle
        rate = (self._target_angle - angle0) / duration if self.design.base.kind == "pylon" else 0.0
        if self.pylon_mode == "free":
            rate = 0.0
        plate_rate = self._plate.start_step(duration) if self._plate is not None else 0.0
        if asm.servo is not None:
            asm.servo_body.angular_velocity = rate
        gain = math.exp(self.drag_rate_per_s * dt)   # the drag scales the load springs' impulses too
        for force in self._active_forces():
            force.refresh(gain)
        balance = self._ground_by_momentum()
        if balance:
            momentum0 = sensing.momentum(asm.dynamic)
        if clamped_pylon and rate != 0.0:
            # velocities for the whole step at its mid angle; the pose is set exactly at the end
            asm.drive_clamped(angle0 + 0.5 * rate * duration, rate, pose=False)
        servo_impulse, sampled = run_substeps(asm.space, asm.contacts, asm.servo, n_sub, dt, self.contact_samples)
        if clamped_pylon and rate != 0.0:
            asm.drive_clamped(self._target_angle, 0.0)
        self._last_rate = rate if clamped_pylon else None
        if self._plate is not None:
            self._plate.end_step(plate_rate)
        asm.contacts.read(True)
        if balance:
            external = sensing.external_force(asm.space.gravity, asm.dynamic_mass_kg, self._active_forces())
            acc.ground_step_impulse = sensing.momentum(asm.dynamic) - momentum0 - duration * external
            acc.ground_floor_N = sensing.balance_floor(external, self._active_forces())
        acc.servo, acc.dt, acc.contact_dt = servo_impulse, duration, sampled * dt
        self.time_s += duration
        asm.contacts.last = acc
        self.substep_s = dt
        self._check_divergence()
        return self.sensors()

    def _ground_by_momentum(self) -> bool:
        """Whether the ground's impulse over a step follows from the momentum balance: the
        foot and pylon hang on no kinematic body through a force (servo or free pylon; the
        servo acts by a torque only), no plate, no drag, and a ground to push on."""
        return (self.ground_shape is not None and self._plate is None and self.drag_rate_per_s == 0.0
                and self.pylon_mode in ("servo", "free") and self.design.base.kind == "pylon")

    def sensors(self) -> Sensors:
        """Sensor readings averaged over the last step (SI units; see :class:`Sensors`)."""
        asm = self.assembly
        forces = sensing.contact_forces(asm.contacts.last, self._plate)
        now = asm.marker_distances()
        rate = asm.base.angular_velocity if self._last_rate is None else self._last_rate
        return Sensors(time_s=self.time_s, pylon_angle_rad=float(asm.base.angle),
                       pylon_angular_rate_rad_s=float(rate), ankle_m=asm.ankle(),
                       markers_m={name: asm.marker(name) for name in asm.markers_local},
                       deflection_m={k: now[k] - self._unloaded_distance[k] for k in now},
                       joint_angles_rad=asm.joint_angles(), spring_energy_J=asm.spring_energy(), **vars(forces))

    def _check_divergence(self) -> None:
        message = self.assembly.divergence()
        if message is not None:
            self._diverged = True     # place() rebuilds the space before the model is used again
            raise SimulationDiverged(f"t = {self.time_s:.6f} s: {message}{self._divergence_hint()}")

    def _divergence_hint(self) -> str:
        """The likely cause, when the loads are far above what a foot carries."""
        largest = max(math.hypot(*f) for f in [self._pylon_force] + [h.force_N for h in self._loads.values()])
        if largest > BODY_WEIGHT_REFUSE_N:     # what the plausibility checks refuse as a body weight
            return f"; likely cause: an applied load of {largest:.3g} N, far above what a foot carries"
        return ""

    # readouts of the assembly in plain numbers (Assembly documents them)
    marker, outline, to_world, to_design = map(_reading, ("marker", "outline", "to_world", "to_design"))
    segment_endpoints, joint_angles, spring_energy = map(_reading, ("segment_endpoints", "joint_angles",
                                                                    "spring_energy"))
    kinetic_energy, joint_separation_max_m = _reading("kinetic_energy"), _reading("joint_separation_max_m")
    total_mass_kg = property(_reading("total_mass_kg"))

    @property
    def gravity_m_s2(self) -> float:
        return GRAVITY_M_S2 if self.gravity else 0.0

    # ------------------------------------------------------------ settling
    def set_drag_rate(self, drag_rate_per_s: float) -> None:
        """Change the uniform velocity drag λ [1/s] (see the class doc)."""
        self.drag_rate_per_s = check_drag_rate("drag_rate_per_s", drag_rate_per_s)
        self.space.damping = math.exp(-self.drag_rate_per_s)

    def settle(self, max_time_s: float = 2.0, speed_tolerance_m_s: float = 1e-5,
               drag_rate_per_s: float = 300.0, bias_tolerance: float = 1e-5,
               check_every_s: float = 0.005) -> SettleResult:
        """Step with the loads held until the foot is at rest; returns a :class:`SettleResult`.

        Settling uses a uniform velocity drag. pymunk applies it after the spring
        impulses of a step, which biases the static equilibrium: spring deflections
        come out too large by the factor e^(λ·dt). So the drag starts at
        ``drag_rate_per_s`` and is cut tenfold each time the foot is at rest,
        until λ·dt < ``bias_tolerance``; then the drag is restored to its value
        before the call. ``settled`` says whether rest was reached within
        ``max_time_s`` of simulated time (:mod:`footenv.physics.settle`).
        """
        return settle(self, max_time_s, speed_tolerance_m_s, drag_rate_per_s, bias_tolerance, check_every_s)
