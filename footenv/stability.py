"""Stability estimate for the physics step.

pymunk (Chipmunk2D) integrates with semi-implicit (symplectic) Euler and
applies a ``DampedRotarySpring``'s spring torque explicitly, once per step; its
damping is applied implicitly. Explicit springs are stable only while
ω_max·dt < 2, where ω_max is the highest natural frequency of the linearised
chain. We compute ω_max from the joint-space eigenproblem K·φ = ω²·M·φ at the
reference configuration with the base clamped (K = diag(k_joint), M from the
segment masses and inertias), and take the default step as

    dt = safety · 2 / ω_max,  safety = 0.5 by default,

so the stiffest mode is resolved with about 6 steps per period. A free pylon
(dynamic base) changes the lowest modes, not the highest ones, which are
local to the light distal segments.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import eigh

from .geometry import FootGeometry
from .kinematics import ChainKinematics
from .validation import positive


@dataclass(frozen=True)
class StabilityEstimate:
    omega_max_rad_s: float
    frequency_max_Hz: float
    omega_min_rad_s: float
    stable_step_limit_s: float   # 2 / ω_max
    default_step_s: float

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def natural_frequencies(geometry: FootGeometry) -> np.ndarray:
    """Natural angular frequencies [rad/s] of the clamped, undamped chain (ascending)."""
    kin = ChainKinematics(geometry)
    if kin.n == 0:
        return np.zeros(0)
    values = eigh(np.diag(kin.stiffness), kin.mass_matrix(), eigvals_only=True)
    return np.sqrt(np.clip(values, 0.0, None))


def stability_estimate(geometry: FootGeometry, safety: float = 0.5) -> StabilityEstimate:
    """Highest joint frequency and the default physics step derived from it."""
    positive("safety", safety)
    if safety >= 1.0:
        raise ValueError(f"safety = {safety}: must be < 1 (1 is the stability limit itself)")
    omega = natural_frequencies(geometry)
    if len(omega) == 0:
        raise ValueError("the geometry has no joints: nothing to estimate")
    limit = 2.0 / omega[-1]
    return StabilityEstimate(float(omega[-1]), float(omega[-1] / (2 * np.pi)), float(omega[0]),
                             float(limit), float(safety * limit))


def settling_damping(geometry: FootGeometry, damping_ratio: float = 0.7) -> float:
    """Joint damping b [N·m·s/rad] that gives the chain's lowest mode ``damping_ratio``.

    With the same b on every joint the damping matrix is b·I in joint
    coordinates, so a mass-normalised mode φ has damping ratio
    ζ = b·|φ|² / (2·ω). Used to settle static tests quickly: unlike a uniform
    velocity drag, joint damping does not bias pymunk's static equilibrium.
    """
    positive("damping_ratio", damping_ratio)
    kin = ChainKinematics(geometry)
    if kin.n == 0:
        raise ValueError("the geometry has no joints")
    values, vectors = eigh(np.diag(kin.stiffness), kin.mass_matrix())
    omega1 = float(np.sqrt(max(values[0], 0.0)))
    phi = vectors[:, 0]
    return float(2.0 * damping_ratio * omega1 / np.dot(phi, phi))
