"""The settings a foot model is built from: a fidelity preset with the user's overrides, resolved once.

:meth:`ModelSettings.resolve` takes the keyword arguments of :class:`footenv.model.FootModel`,
validates them, and returns frozen data: the chain the model simulates (geometry and what the
preset did to it), the joint damping, the physics step and what set it, the solver settings and
the limits. Nothing here imports pymunk's objects or builds a space; the model assembles one from
these settings (:mod:`footenv.physics.assembly`), and a protocol that needs the physics step of a
foot before building it (:mod:`footenv.protocols.quasistatic`) reads it here rather than deriving
its own.

One sentinel, :data:`PRESET`, means "the preset's value" for every setting a preset carries
(``step_safety``, ``iterations``, ``contact_samples``, ``reduced_joints``,
``rotary_inertia_shift``); None keeps its own meaning where it has one (``contact_samples=None``
reads every substep, ``reduced_joints=None`` keeps the full chain, ``rotary_inertia_shift=None``
switches the scaling off).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..chain import mounts as mount_layers
from ..chain import sole as sole_layers
from ..chain.configurations import CONFIGURED, DEFAULT_CONFIGURATION, check_pivot_correction, configured, matching
from ..chain.configurations import pivot_correction as configured_pivot_correction
from ..chain.configurations import configuration as configuration_named
from ..chain.damping import joint_damping
from ..chain.fidelity import PRESET, PRESETS, Fidelity, preset_geometry, resolve as resolve_fidelity
from ..chain.geometry import FootGeometry, build_geometry
from ..chain.mounts import MountLayer
from ..chain.sole import SoleLayer
from ..chain.stability import StabilityEstimate, stability_estimate
from ..common import validation as v
from ..common.plausibility import check_young_modulus
from ..design.designs import Design, load_design
from . import budget
from .hysteresis import check_hysteresis, friction_torques

PYLON_MODES = ("clamped", "servo", "free")
MAX_INERTIA_SCALE = 1000.0       # uniform mass scaling: 1000 makes the shipped 0.23 kg foot 230 kg
# Largest uniform velocity drag λ [1/s]: pymunk's per-substep factor e^(−λ) on its
# ``Space.damping`` scale, and far above the 600 /s the bench tests settle with
MAX_DRAG_RATE_PER_S = 700.0


def check_drag_rate(name: str, value) -> float:
    """``value`` as a drag rate λ [1/s]: a number in [0, MAX_DRAG_RATE_PER_S]."""
    rate = v.non_negative(name, value)
    if rate > MAX_DRAG_RATE_PER_S:
        raise ValueError(f"{name} = {value}: must be <= {MAX_DRAG_RATE_PER_S:g}")
    return rate


@dataclass(frozen=True, eq=False)
class ModelSettings:
    """Everything a :class:`~footenv.model.FootModel` is built from, resolved and validated (SI units)."""

    design: Design                   # with the lamina_contact override applied
    fidelity: Fidelity               # the preset, resolved (a custom Fidelity stays itself)
    young_modulus_Pa: float
    damping_Nms_per_rad: float       # uniform joint damping b (the design's unless given)
    structural_damping_ratio: float
    pylon_mode: str                  # one of PYLON_MODES
    gravity: bool
    ground: bool
    ground_height_m: float
    ground_friction: float
    inertia_scale: float
    geometry: FootGeometry           # the chain simulated (reduced, inertia-scaled as the preset says)
    chain_info: dict                 # what preset_geometry did: reduced_joints, rotary_inertia_shift, ...
    joint_damping_Nms_per_rad: np.ndarray   # per joint, geometry.joints order
    stability: StabilityEstimate
    sole_layer: SoleLayer | MountLayer | None
    pads: list                       # the sole layer's pads (footenv.chain.sole.Pad)
    sole_step_limit_s: float         # inf without a sole layer
    physics_step_s: float
    step_reason: str                 # what set the physics step, for messages
    iterations: int                  # pymunk solver iterations
    drag_rate_per_s: float           # the initial uniform drag λ
    divergence_tolerance_m: float
    contact_samples: int | None      # substeps per step whose contacts are read; None = all
    hysteresis: float = 0.0          # loss fraction of a slow load cycle (footenv.physics.hysteresis)
    joint_friction_Nm: np.ndarray | None = None   # friction torque T_j per joint; None when off
    mounts: tuple = ()               # a MountLayer's mounts (footenv.chain.mounts.Mount)
    dashpots: tuple = ()             # a MountLayer's foot-shell dashpots (footenv.chain.mounts.Dashpot)
    configuration: str = "custom"    # the named configuration these settings are (footenv.chain.configurations)
    pivot_correction_s: float | None = None   # the pivots' error-correction time constant; None: Chipmunk's

    @classmethod
    def resolve(cls, design: Design | str = "variflex", *, fidelity: str | Fidelity | None = None,
                young_modulus_Pa: float | None = None, damping_Nms_per_rad: float | None = None,
                pylon: str = "clamped", gravity: bool = True, ground: bool = True,
                ground_height_m: float = 0.0, ground_friction: float = 0.8,
                physics_step_s: float | None = None, step_safety=PRESET, iterations=PRESET,
                inertia_scale: float = 1.0, drag_rate_per_s: float = 0.0,
                divergence_tolerance_m: float | None = None,
                stiffness_scale: dict[str, float] | None = None, contact_samples=PRESET,
                lamina_contact: bool | None = None, reduced_joints=PRESET, rotary_inertia_shift=PRESET,
                structural_damping_ratio: float = 0.0, sole_layer=CONFIGURED,
                hysteresis=CONFIGURED, configuration: str = DEFAULT_CONFIGURATION,
                pivot_correction_s=CONFIGURED) -> "ModelSettings":
        """The settings for :class:`~footenv.model.FootModel`'s keyword arguments (see its doc);
        :data:`PRESET` takes the preset's value, :data:`~footenv.chain.configurations.CONFIGURED`
        the configuration's."""
        design = load_design(design) if not isinstance(design, Design) else design
        has_sole = bool(ground) and bool(design.sole_segments)
        hysteresis, sole_layer = configured(configuration, hysteresis, sole_layer, sole=has_sole)
        if lamina_contact is not None:
            if not isinstance(lamina_contact, bool):
                raise ValueError(f"lamina_contact = {lamina_contact!r}: expected True, False or None")
            design = dataclasses.replace(design, lamina_contact=lamina_contact)
        preset = resolve_fidelity(fidelity)
        # the configuration's solver iterations apply to the preset's own chain and step only
        preset_numerics = (iterations is PRESET and step_safety is PRESET and reduced_joints is PRESET
                           and rotary_inertia_shift is PRESET and physics_step_s is None
                           and pivot_correction_s is CONFIGURED
                           and inertia_scale == 1.0 and PRESETS.get(preset.name) == preset)
        step_safety = preset.step_safety if step_safety is PRESET else step_safety
        iterations = preset.iterations if iterations is PRESET else iterations
        contact_samples = preset.contact_samples if contact_samples is PRESET else contact_samples
        if young_modulus_Pa is not None:
            check_young_modulus(v.positive("young_modulus_Pa", young_modulus_Pa))
        if damping_Nms_per_rad is not None:
            v.non_negative("damping_Nms_per_rad", damping_Nms_per_rad)
        if rotary_inertia_shift is not PRESET and rotary_inertia_shift is not None:
            v.non_negative("rotary_inertia_shift", rotary_inertia_shift)
        pylon_mode = v.choice("pylon", pylon, PYLON_MODES)
        if design.base.kind == "wall" and pylon != "clamped":
            raise ValueError(f"pylon = {pylon!r}: design {design.name!r} has a wall base, "
                             "which is always 'clamped'")
        inertia_scale = v.positive("inertia_scale", inertia_scale)
        if inertia_scale > MAX_INERTIA_SCALE:
            raise ValueError(f"inertia_scale = {inertia_scale!r}: at most {MAX_INERTIA_SCALE:g} (uniform mass "
                             "scaling; beyond it the foot weighs more than its load and the gait-band modes are gone)")
        geometry, chain_info = preset_geometry(
            design, preset, young_modulus_Pa=young_modulus_Pa, stiffness_scale=stiffness_scale,
            density_scale=inertia_scale, reduced_joints=reduced_joints,
            rotary_inertia_shift=rotary_inertia_shift)
        modulus = design.material.young_modulus_Pa if young_modulus_Pa is None else float(young_modulus_Pa)
        damping = (design.material.damping_Nms_per_rad if damping_Nms_per_rad is None
                   else float(damping_Nms_per_rad))
        ratio = v.non_negative("structural_damping_ratio", structural_damping_ratio)
        physical = (build_geometry(design, young_modulus_Pa=young_modulus_Pa, stiffness_scale=stiffness_scale)
                    if ratio > 0.0 else None)    # β from the full, unscaled chain
        joints_b = joint_damping(geometry, ratio, damping, reference=physical)
        stability = stability_estimate(geometry, safety=step_safety, damping_Nms_per_rad=joints_b)
        layer = sole_layers.resolve(sole_layer)
        pads = sole_layers.pads(geometry, layer) if isinstance(layer, SoleLayer) else []
        mounts = tuple(mount_layers.mounts(geometry, layer)) if isinstance(layer, MountLayer) else ()
        sole_limit = math.inf
        if pads:
            stiff, damp = sole_layers.step_limits(geometry, pads, inertia_scale)
            sole_limit = min(step_safety * stiff, damp)
        dashpots = ()
        if mounts:
            stiff, damp = mount_layers.step_limits(geometry, list(mounts), inertia_scale)
            sole_limit = min(step_safety * stiff, damp)
        if isinstance(layer, MountLayer):
            ankle = design.base.ankle_m if design.base.kind == "pylon" else geometry.segments[0].a
            dashpots = tuple(mount_layers.shell_dashpots(geometry, layer, ankle))
            base = geometry.bodies[0]
            shell_limit = mount_layers.dashpot_step_limit(geometry, list(dashpots),
                                                          0.0 if _kinematic_base(pylon_mode, design) else base.mass_kg,
                                                          base.moment_kg_m2, base.centre_m, inertia_scale)
            sole_limit = min(sole_limit, shell_limit)
        step = (min(stability.default_step_s, sole_limit) if physics_step_s is None
                else v.positive("physics_step_s", physics_step_s))
        reason = step_reason(stability, sole_limit, damping, len(geometry.segments), physics_step_s is not None)
        budget.check_physics_step(step, len(geometry.bodies) + len(pads) + len(mounts), reason)
        hysteresis = check_hysteresis(hysteresis)
        config_name = matching(hysteresis, layer, sole=has_sole)
        if preset_numerics and config_name != "custom":
            # a named configuration on a named preset's chain and step: its iterations, where it has them
            iterations = configuration_named(config_name).preset_iterations(preset.name) or iterations
        iterations = v.positive_int("iterations", iterations)
        pivot_correction_s = (configured_pivot_correction(config_name) if pivot_correction_s is CONFIGURED
                              else check_pivot_correction(pivot_correction_s))
        drag = check_drag_rate("drag_rate_per_s", drag_rate_per_s)
        ground_friction = v.non_negative("ground_friction", ground_friction)
        shortest = min(s.length_m for s in geometry.segments)
        tolerance = (max(0.05 * shortest, 5e-4) if divergence_tolerance_m is None
                     else v.positive("divergence_tolerance_m", divergence_tolerance_m))
        samples = None if contact_samples is None else v.positive_int("contact_samples", contact_samples)
        friction = friction_torques(geometry, hysteresis)
        return cls(design=design, fidelity=preset, young_modulus_Pa=modulus, damping_Nms_per_rad=damping,
                   structural_damping_ratio=ratio, pylon_mode=pylon_mode, gravity=bool(gravity),
                   ground=bool(ground), ground_height_m=v.finite("ground_height_m", ground_height_m),
                   ground_friction=ground_friction, inertia_scale=inertia_scale, geometry=geometry,
                   chain_info=chain_info, joint_damping_Nms_per_rad=joints_b, stability=stability,
                   sole_layer=layer, pads=pads, sole_step_limit_s=sole_limit, physics_step_s=step,
                   step_reason=reason, iterations=iterations, drag_rate_per_s=drag,
                   divergence_tolerance_m=tolerance, contact_samples=samples, mounts=mounts, dashpots=dashpots,
                   hysteresis=float(hysteresis), joint_friction_Nm=friction if friction.any() else None,
                   configuration=config_name, pivot_correction_s=pivot_correction_s)

    @property
    def clamped_base(self) -> bool:
        """Whether the base body is kinematic: a clamped pylon or a wall."""
        return _kinematic_base(self.pylon_mode, self.design)


def _kinematic_base(pylon_mode: str, design: Design) -> bool:
    """Whether the base body is kinematic: a clamped pylon or a wall."""
    return pylon_mode == "clamped" or design.base.kind == "wall"


def step_reason(stability: StabilityEstimate, sole_step_limit_s: float, damping_Nms_per_rad: float,
                n_segments: int, given: bool) -> str:
    """What set the physics step, for messages."""
    if given:
        return "given as physics_step_s"
    if sole_step_limit_s < stability.default_step_s:
        return (f"limited by the sole layer's springs or dashpots (step limit {sole_step_limit_s:.3g} s); the "
                f"stability limit of the {n_segments} segments is {stability.stable_step_limit_s:.3g} s")
    if stability.damping_step_limit_s <= stability.default_step_s:
        return (f"limited by the joint damping {damping_Nms_per_rad:g} N·m·s/rad; the stability limit "
                f"of the {n_segments} segments is {stability.stable_step_limit_s:.3g} s")
    return f"stability limit of {n_segments} segments"
