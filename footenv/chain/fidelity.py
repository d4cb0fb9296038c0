"""Fidelity presets: one name for how finely and how fast the foot is simulated.

A preset is data: the chain resolution, the rotary-inertia scaling and the
solver settings. It is resolved here, once, and passed down; every face
(``FootModel(fidelity=...)``, the Gymnasium environment, the FMU parameter
``fidelity`` and ``--fidelity`` on every command) takes the same names.

``thesis``
    The design's own chain (the Vari-Flex: 16 + 9 segments, 21 joints), no
    inertia scaling: the thesis' model, kept as the reference.
``standard`` (default)
    The same chain with selective rotary-inertia scaling
    (:mod:`footenv.chain.inertia`) that moves the lowest three natural frequencies by
    at most 2 %; statics and masses are those of ``thesis``.
``fast``
    A reduced chain (:mod:`footenv.chain.reduction`) keeping about half of each
    lamina's joints (the Vari-Flex: 7 keel + 4 heel joints of 13 + 8), with
    condensed stiffness, the full curved sole for contact, and the same
    rotary scaling on top. Chosen by the accuracy/cost study in BENCHMARKS.md.

Accuracy against ``thesis`` run with the reference solver settings is
measured by ``footenv bench`` (BENCHMARKS.md); explicit keyword arguments of
:class:`footenv.physics.model.FootModel` override any setting of a preset.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from functools import lru_cache

import numpy as np

from ..design.designs import Design
from ..design.stiffness import check_linear_in_e
from .geometry import FootGeometry, _check_stiffness_scale, build_geometry
from .inertia import rotary_inertia_factors, with_scaled_moments
from .reduction import flexible_joint_counts, reduced_geometry


@dataclass(frozen=True)
class Fidelity:
    name: str
    joints: float | tuple | None     # joints kept per lamina: a fraction (ceil of fraction × count),
                                     # ((lamina, count), ...), or None = all
    rotary_inertia_shift: float | None  # allowed shift of the lowest three frequencies; None = no scaling
    step_safety: float               # physics step as a fraction of the stability limit 2/ω_max
    iterations: int                  # pymunk solver iterations
    contact_samples: int | None      # substeps per step whose contact impulses are read; None = all

    def reduced_joints(self, counts: dict[str, int]) -> dict[str, int] | None:
        """Joints to keep per lamina, given each lamina's full count; None keeps all."""
        if self.joints is None:
            return None
        if isinstance(self.joints, tuple):
            return dict(self.joints)
        return {lam: max(1, math.ceil(self.joints * n - 1e-9)) for lam, n in counts.items() if n}

    def to_dict(self) -> dict:
        return asdict(self)


PRESETS: dict[str, Fidelity] = {
    "thesis": Fidelity("thesis", None, None, 0.5, 10, 20),
    "standard": Fidelity("standard", None, 0.02, 0.5, 10, 10),
    "fast": Fidelity("fast", 0.5, 0.02, 0.5, 10, 5),
}
DEFAULT_FIDELITY = "standard"
FIDELITY_NAMES = tuple(PRESETS)
# one line per preset for help texts (the module docstring has the long form)
PRESET_SUMMARIES: dict[str, str] = {
    "thesis": "the thesis' chain, the reference",
    "standard": "the same chain with rotary-inertia scaling",
    "fast": "a reduced chain",
}


def resolve(fidelity: "str | Fidelity | None" = None) -> Fidelity:
    """The preset called ``fidelity`` (None: the default, ``standard``)."""
    if fidelity is None:
        return PRESETS[DEFAULT_FIDELITY]
    if isinstance(fidelity, Fidelity):
        return fidelity
    if not isinstance(fidelity, str) or fidelity not in PRESETS:
        raise ValueError(f"fidelity = {fidelity!r}: unknown; allowed: {', '.join(PRESETS)}")
    return PRESETS[fidelity]


PRESET = object()    # "take the preset's value": the one sentinel of footenv (footenv.physics.settings)


def preset_geometry(design: Design, fidelity: Fidelity, *, young_modulus_Pa: float | None = None,
                    stiffness_scale: dict[str, float] | None = None, density_scale: float = 1.0,
                    reduced_joints=PRESET, rotary_inertia_shift=PRESET) -> tuple[FootGeometry, dict]:
    """The chain a preset simulates, and what was done to it.

    ``reduced_joints`` ({lamina: joints kept}, or None for the full chain) and
    ``rotary_inertia_shift`` (None for no scaling) override the preset.
    Returns the geometry and a dict with ``reduced_joints`` (the counts used,
    or None), ``rotary_inertia_shift`` and ``moment_factors`` (one per body).
    """
    if stiffness_scale is not None:
        stiffness_scale = _check_stiffness_scale(design, stiffness_scale)
    joints_key = None if reduced_joints is PRESET else (
        None if reduced_joints is None else tuple(sorted(dict(reduced_joints).items())))
    shift = fidelity.rotary_inertia_shift if rotary_inertia_shift is PRESET else rotary_inertia_shift
    scale_key = None if not stiffness_scale else tuple(sorted(stiffness_scale.items()))
    key = (design, fidelity, float(density_scale), reduced_joints is PRESET, joints_key)
    geometry, joints = _cached_chain(*key, scale_key)
    factors = _cached_factors(*key, shift)
    if shift is not None and shift > 0.0:
        geometry = with_scaled_moments(geometry, factors)
    if young_modulus_Pa is not None and young_modulus_Pa != design.material.young_modulus_Pa:
        # the design's stiffness law is linear in E (checked: footenv.design.stiffness), so every
        # joint stiffness is, the condensed ones (series compliances) and the junction's (sums)
        # too; the rotary scaling is computed on the design's own chain: scale the cached chain
        check_linear_in_e(design.stiffness_law)
        ratio = float(young_modulus_Pa) / design.material.young_modulus_Pa
        geometry = replace(geometry, joints=[replace(j, stiffness_Nm_per_rad=j.stiffness_Nm_per_rad * ratio)
                                             for j in geometry.joints])
    return geometry, {"reduced_joints": joints, "rotary_inertia_shift": shift, "moment_factors": factors}


@lru_cache(maxsize=64)
def _cached_chain(design, fidelity, density_scale, joints_from_preset, joints_key, scale_key):
    """The (possibly reduced) chain at the design's modulus, before rotary scaling."""
    stiffness_scale = None if scale_key is None else dict(scale_key)
    full = build_geometry(design, stiffness_scale=stiffness_scale, density_scale=density_scale)
    counts = flexible_joint_counts(full)
    joints = fidelity.reduced_joints(counts) if joints_from_preset else (
        None if joints_key is None else dict(joints_key))
    if joints is not None and joints != counts:
        return reduced_geometry(design, joints, stiffness_scale=stiffness_scale,
                                density_scale=density_scale), joints
    return full, joints


@lru_cache(maxsize=64)
def _cached_factors(design, fidelity, density_scale, joints_from_preset, joints_key, shift):
    """Rotary-inertia factors of the design's own chain (no stiffness factors): the same
    bodies whatever the fitting factors or E, so a fit sees one inertia model."""
    geometry, _ = _cached_chain(design, fidelity, density_scale, joints_from_preset, joints_key, None)
    if shift is None or shift <= 0.0:
        factors = np.ones(len(geometry.bodies))
    else:
        factors = rotary_inertia_factors(geometry, shift, safety=fidelity.step_safety,
                                         damping_Nms_per_rad=design.material.damping_Nms_per_rad)
    factors.setflags(write=False)
    return factors
