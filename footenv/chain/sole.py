"""A compliant, damped sole layer: the foot shell and shoe under the laminas.

The bare foot meets the ground with rigid, inelastic capsules: each sole segment
takes its share of the load at once when it touches, which makes the GRF jagged
while the heel and the toe roll on (:mod:`footenv.analysis.grf`). A real foot
stands in a foam foot shell and a shoe. This module models that layer as pads
under the ground-facing segments of the design (``sole_segments``),
``pads_per_segment`` of them side by side under each:

* a rigid pad of the layer's thickness t, as wide as the segment (W) and as long
  as its share of it (L), of mass ρ·W·L·t, whose outer face, t below the lamina
  surface, meets the ground: a thin contact capsule (radius
  :data:`CONTACT_RADIUS_M`, 1 mm) along that face, so that the pads' faces form
  the layer's flat underside (a capsule of radius t/2, round ends reaching 7.5 mm
  past each pad, made the GRF rougher: 0.055 / 0.27 against 0.045 / 0.23 % BW on
  the shipped stance);
* four linear springs from the lamina surface to the pad: two normal ones at the
  pad's ends and two diagonal ones, sized so that the pad
  has the compression stiffness E·W·L/t and the shear stiffness G·W·L/t of a foam
  block (G = ``shear_ratio``·E);
* Kelvin–Voigt damping in every spring, c = τ·k with τ = η / (2π·f): the foam's
  loss factor η at the frequency f (``loss_factor`` at ``loss_frequency_Hz``).

A pad's rocking (its rotation on its springs) is a local mode far above the
gait band that an explicit step resolves poorly: against the rigid ground it
chatters, and the pads sink into the ground by millimetres (1.5 mm at the
default step under a standing load, as much as the foam's own compression). The
pads' moment of inertia is therefore scaled by :data:`PAD_ROTARY_INERTIA_SCALE`
(100), which lowers that mode tenfold and keeps the pads within 0.02 mm of the
ground surface; their mass, and so their weight and every static result, is real.
This is the same trade as the segments' rotary-inertia scaling (:mod:`footenv.chain.inertia`).

Pads collide with the ground and the bench plate, never with the laminas or
each other; the laminas still collide with the ground, so a layer compressed by
its whole thickness bottoms out on the carbon. The layer adds its mass and its
series compliance: under a stance load the ankle sits lower by the foam's
compression, while the laminas bend as before.

A pad engages its whole stiffness when it touches down, a kink in the load that
shows above 30 Hz; shorter pads make the kinks smaller and more frequent, which
is the discretisation of a continuous layer. The GRF residual of the shipped
stance (``footenv.analysis.grf``) with 1, 2, 3, 4 and 6 pads per segment:
0.094, 0.047, 0.045, 0.046 and 0.047 % BW RMS: from 2-3 pads on it has converged,
so the ``shoe`` uses 3 (pads about 6-7 mm long). On sharper loading the figure
scatters more with the pads' number (``BENCHMARKS.md``).

Named layers (:data:`SOLE_LAYERS`): ``"none"`` (the bare foot, the thesis' model and the
ideal configuration's), ``"mounts"`` (the realistic configuration's, the default,
:mod:`footenv.chain.configurations`; not pads: the heel's and toe's own capsules on compliant
mounts, :mod:`footenv.chain.mounts`, at about 1.2× (``standard``) to 1.4× (``fast``) the cost
per step of the foot without them, on the same physics step, and the foot shell's two dashpots),
``"mounts-only"`` (the same mounts without the dashpots: the realistic foot before them) and
``"shoe"``, a foot shell in a walking shoe: three pads per segment, 15 mm of foam
with E = 1 MPa (a soft EVA/PU midsole and shell; about 4.5 mm compression under
1.2 body weights on the heel), density 1000 kg/m³ (shell and outsole, about 0.2 kg
under the shipped foot), η = 0.3 at 20 Hz (EVA and PU foams: 0.1-0.5), G = 0.38·E
(Poisson's ratio 0.3). These are typical values from the footwear literature, not
measurements of a particular shell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .geometry import FootGeometry
from .mounts import MountLayer, _cross
from ..common import validation as v

PAD_ROTARY_INERTIA_SCALE = 100.0
CONTACT_RADIUS_M = 0.001     # radius of a pad's contact capsule along its outer face


@dataclass(frozen=True)
class SoleLayer:
    """Parameters of the sole layer (SI units)."""

    name: str = "custom"
    thickness_m: float = 0.015
    modulus_Pa: float = 1.0e6
    density_kg_m3: float = 1000.0
    loss_factor: float = 0.3
    loss_frequency_Hz: float = 20.0
    shear_ratio: float = 0.38
    pads_per_segment: int = 1

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.strip():
            raise ValueError(f"sole_layer.name = {self.name!r}: must be a non-empty string")
        checked = {
            "thickness_m": v.positive("sole_layer.thickness_m", self.thickness_m),
            "modulus_Pa": v.positive("sole_layer.modulus_Pa", self.modulus_Pa),
            "density_kg_m3": v.positive("sole_layer.density_kg_m3", self.density_kg_m3),
            "loss_factor": v.non_negative("sole_layer.loss_factor", self.loss_factor),
            "loss_frequency_Hz": v.positive("sole_layer.loss_frequency_Hz", self.loss_frequency_Hz),
            "shear_ratio": v.positive("sole_layer.shear_ratio", self.shear_ratio),
        }
        for key, value in checked.items():        # plain floats and ints: JSON-ready
            object.__setattr__(self, key, float(value))
        object.__setattr__(self, "pads_per_segment",
                           int(v.positive_int("sole_layer.pads_per_segment", self.pads_per_segment)))
        if self.pads_per_segment > 8:
            raise ValueError(f"sole_layer.pads_per_segment = {self.pads_per_segment}: must be <= 8")
        if self.thickness_m > 0.1:
            raise ValueError(f"sole_layer.thickness_m = {self.thickness_m}: must be <= 0.1 m")
        if self.loss_factor > 2.0:
            raise ValueError(f"sole_layer.loss_factor = {self.loss_factor}: must be <= 2")
        if self.shear_ratio > 1.0:
            raise ValueError(f"sole_layer.shear_ratio = {self.shear_ratio}: must be <= 1 (G <= E)")

    @property
    def retardation_time_s(self) -> float:
        """τ = η / (2π·f): the damping of each spring is τ times its stiffness."""
        return self.loss_factor / (2.0 * math.pi * self.loss_frequency_Hz)

    def to_dict(self) -> dict:
        return dict(self.__dict__)


SOLE_LAYERS: dict[str, SoleLayer | MountLayer | None] = {
    "none": None,
    "shoe": SoleLayer("shoe", pads_per_segment=3),
    "mounts": MountLayer("mounts"),      # the heel's and toe's capsules on compliant mounts, and the shell's dashpots (footenv.chain.mounts)
    # the mounts alone, without the shell's dashpots (the realistic foot before them)
    "mounts-only": MountLayer("mounts-only", shell_heel_damping_Ns_per_m=0.0, shell_toe_damping_Ns_per_m=0.0,
                              shell_mass_kg=0.0),
}
SOLE_LAYER_NAMES = tuple(SOLE_LAYERS)


def resolve(layer) -> SoleLayer | MountLayer | None:
    """A :class:`SoleLayer` or :class:`~footenv.chain.mounts.MountLayer` from a name of
    :data:`SOLE_LAYERS`, a layer, or None (no layer)."""
    if layer is None or isinstance(layer, (SoleLayer, MountLayer)):
        return layer
    if isinstance(layer, str):
        if layer not in SOLE_LAYERS:
            raise ValueError(f"sole_layer = {layer!r}: unknown; allowed: {', '.join(SOLE_LAYER_NAMES)}")
        return SOLE_LAYERS[layer]
    raise ValueError(f"sole_layer = {layer!r}: expected one of {', '.join(SOLE_LAYER_NAMES)}, "
                     "a footenv.chain.sole.SoleLayer, a footenv.chain.mounts.MountLayer or None")


@dataclass(frozen=True)
class PadSpring:
    """A spring from the lamina surface (on ``body``, the segment's body) to the pad."""

    anchor_body_m: tuple[float, float]   # world position at the reference configuration
    anchor_pad_m: tuple[float, float]
    stiffness_N_per_m: float
    damping_Ns_per_m: float

    @property
    def rest_length_m(self) -> float:
        return math.dist(self.anchor_body_m, self.anchor_pad_m)


@dataclass(frozen=True)
class Pad:
    """One pad of the layer, at the reference configuration (world coordinates)."""

    segment: str
    body: int                       # index of the segment's body in the geometry
    centre_m: tuple[float, float]
    capsule_m: tuple[tuple[float, float], tuple[float, float]]
    radius_m: float
    mass_kg: float
    moment_kg_m2: float             # scaled by PAD_ROTARY_INERTIA_SCALE
    springs: tuple[PadSpring, ...]
    normal_stiffness_N_per_m: float   # E·W·L/t
    shear_stiffness_N_per_m: float    # G·W·L/t


def pads(geometry: FootGeometry, layer: SoleLayer) -> list[Pad]:
    """The pads of ``layer`` under ``geometry``'s sole segments (see the module doc)."""
    t = layer.thickness_m
    tau = layer.retardation_time_s
    out = []
    for name in geometry.sole:
        seg = geometry.segment(name)
        a0, b0 = np.asarray(seg.a, float), np.asarray(seg.b, float)
        u = (b0 - a0) / float(np.linalg.norm(b0 - a0))
        n = np.array([-u[1], u[0]])
        if n[1] > 0.0:        # the side facing the ground
            n = -n
        h = seg.thickness_m / 2.0
        pieces = layer.pads_per_segment
        for i in range(pieces):
            a = a0 + (b0 - a0) * (i / pieces)
            b = a0 + (b0 - a0) * ((i + 1) / pieces)
            length = float(np.linalg.norm(b - a))
            area = seg.width_m * length
            k_normal = layer.modulus_Pa * area / t
            k_shear = layer.shear_ratio * k_normal
            sa, sb = a + n * h, b + n * h          # lamina surface at the pad's ends
            qa, qb = sa + n * t, sb + n * t        # the pad's outer face below them
            # two diagonals, from each end of the pad's face to the lamina a span d
            # along it (at least the thickness, so at least 45° from the normal), carry
            # the shear, k_d·sin²θ each; the normal springs make up the rest of the
            # compression stiffness
            span = max(length, t)
            theta = math.atan2(span, t)
            k_diag = k_shear / (2.0 * math.sin(theta) ** 2)
            k_norm = (k_normal - 2.0 * k_diag * math.cos(theta) ** 2) / 2.0
            if k_norm <= 0.0:
                raise ValueError(f"sole layer under {name}: shear_ratio {layer.shear_ratio} too high for a pad "
                                 f"{length * 1e3:.1f} mm long and {t * 1e3:.1f} mm thick")
            springs = tuple(PadSpring(tuple(s), tuple(q), k, tau * k)
                            for s, q, k in ((sa, qa, k_norm), (sb, qb, k_norm),
                                            (sa + u * span, qa, k_diag), (sb - u * span, qb, k_diag)))
            mass = layer.density_kg_m3 * area * t
            centre = 0.5 * (sa + sb) + n * (t / 2.0)
            radius = min(CONTACT_RADIUS_M, t / 2.0)
            face = n * (h + t - radius)            # the contact capsule's centre line
            label = name if pieces == 1 else f"{name}.{i + 1}"
            out.append(Pad(label, seg.body, tuple(centre), (tuple(a + face), tuple(b + face)), radius,
                           float(mass), float(PAD_ROTARY_INERTIA_SCALE * mass * (length**2 + t**2) / 12.0),
                           springs, float(k_normal), float(k_shear)))
    return out


def step_limits(geometry: FootGeometry, layer_pads: list[Pad], density_scale: float = 1.0) -> tuple[float, float]:
    """(stiffness limit 2/ω, damping limit) [s] of the pads' springs for pymunk.

    Each pad and its segment's body form a free pair joined by the four springs;
    ω is the highest natural frequency of that pair (the body's mass and moment as
    simulated, the pad's scaled by ``density_scale`` like the segments). pymunk
    applies a spring's damping per spring, removing the fraction 1 − exp(−c·dt·κ)
    of the relative velocity along it, κ the inverse effective mass of the pair
    along the spring; like the joint damping (:mod:`footenv.chain.stability`) it is kept
    below ``DAMPING_NUMBER``."""
    from scipy.linalg import eigh

    from .stability import DAMPING_NUMBER

    omega_max, damping_worst = 0.0, 0.0
    for pad in layer_pads:
        rb = geometry.bodies[pad.body]
        cb, cp = np.asarray(rb.centre_m), np.asarray(pad.centre_m)
        m_pad, i_pad = pad.mass_kg * density_scale, pad.moment_kg_m2 * density_scale
        masses = np.array([rb.mass_kg, rb.mass_kg, rb.moment_kg_m2, m_pad, m_pad, i_pad])
        stiffness = np.zeros((6, 6))
        for s in pad.springs:
            pa, pp = np.asarray(s.anchor_body_m), np.asarray(s.anchor_pad_m)
            n = (pp - pa) / np.linalg.norm(pp - pa)
            ra, rp = pa - cb, pp - cp
            # stretch rate = n·(v_pad + ω_pad × r_p − v_body − ω_body × r_a)
            row = np.array([-n[0], -n[1], -_cross(ra, n), n[0], n[1], _cross(rp, n)])
            stiffness += s.stiffness_N_per_m * np.outer(row, row)
            kappa = float(np.sum(row**2 / masses))
            damping_worst = max(damping_worst, s.damping_Ns_per_m * kappa)
        values = eigh(stiffness, np.diag(masses), eigvals_only=True)
        omega_max = max(omega_max, float(np.sqrt(max(values[-1], 0.0))))
    stiff = 2.0 / omega_max if omega_max > 0 else math.inf
    damp = DAMPING_NUMBER / damping_worst if damping_worst > 0 else math.inf
    return stiff, damp
