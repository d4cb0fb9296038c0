"""Compliant mounts: the heel's and the toe's sole capsules on stiff, damped springs, and the
foot shell's two dashpots.

The bare foot meets the ground with rigid, inelastic capsules. On a measured walking stance
(OpenSim's gait2354 trial, right foot) the vertical GRF minus the applied load carries
0.95 % BW RMS above 30 Hz at ``standard``, 68 % of its mean square at heel strike (COP in
the rear 30 % of the foot) and 23 % at toe-off (front 30 %): impacts of rigid sole segments
as the heel rolls on and the toe rolls off. The full sole layer (:mod:`footenv.chain.sole`, ``shoe``)
removes most of it (0.15 % BW) but costs 5-6× per step: 39 pads on four springs each.

The chatter is made where the foot strikes and leaves the ground, so the compliance is put
there only: the sole segments whose midpoints lie in the rear ``heel_fraction`` or the front
``toe_fraction`` of the sole (three heel and two toe segments of the shipped foot) get their
contact capsule on a light body of its own (a *mount*), which

* slides along the segment's ground normal only: a groove joint along the normal and a gear
  joint (ratio 1) that keeps it at the segment's angle, so it neither shears nor rocks (a
  rocking pad is the local mode the sole layer had to slow down, PAD_ROTARY_INERTIA_SCALE);
* is held by one damped spring along that normal, k = E·W·L/t and c = τ·k with
  τ = η / (2π·f) (Kelvin–Voigt, as the sole layer's): the compression stiffness of a block
  of foam t thick under the segment's W × L, the foot shell and shoe it stands for;
* has the mass ``mass_fraction``·ρ·W·L·t, the whole of that foam block by default (the foam
  moves with the ground contact). The mass is added to the foot's, not taken from the
  segment: the mounts weigh 9.5-16.5 g, the bodies of the mounted segments 3.1-8.1 g at
  ``standard``.

The step limit of a mount is set by its damping: pymunk keeps c·dt·(1/m + 1/M) below
``DAMPING_NUMBER`` (1.5, as for the joints; m the mount's mass, M its segment's body's), which
binds at the rearmost heel segment (``sr25``, M = 3.1 g, 18 × 35 mm), long before the spring's
own limit 2/ω. With half the block's mass and η = 0.3 it shortened ``fast``'s step from 42.0 to
27.8 µs (1.5× the steps). The whole block's mass (1/m halves) and η = 0.24 put the
limit at 43.2 µs, above the bare chain's 42.0 µs at ``fast`` and 18.2 µs at ``standard``, so
the mounts shorten no preset's step (the spring's limit, ``step_safety``·2/ω, is 235 µs).
Taking the mount's mass from its segment (mass conserved) cannot do this: at ``sr25`` it leaves
m + M = 3.1 g, and even m = M gives 14 µs at η = 0.24.

A mount's moment of inertia is scaled by ``rotary_inertia_scale`` (100, as the pads'): with
its own, a few grams over 18-22 mm, the gear joint between it and its segment is too stiff a
pair for the solver's ten iterations, and a mount the foot stood on sank 1.8 mm into the
ground under 785 N (heel down, +0.3 rad); scaled, every capsule stays within 1 µm of the
surface. Its rotation follows the segment's, so the scaling changes no static result.

At rest the mount's capsule is where the segment's was: the sole's geometry, the standing
pose and every segment without a mount are the bare foot's; under load the heel and toe
capsules give by the spring's compression (1.4-2.4 mm under 100 N on one segment of the
shipped foot), while the rest of the sole stays rigid. The spring is in series with the
lamina; the static deflections of the laminas are unchanged.

Named (``footenv.chain.sole.SOLE_LAYERS``): ``"mounts"``, E = 1 MPa over t = 15 mm, η = 0.24
at 20 Hz, ρ = 1000 kg/m³, mass fraction 1 (typical foam values, not sourced: EVA and PU
midsole foams are quoted at about 1-10 MPa in compression and 0.1-0.5 in loss factor; not
measurements of a particular shell or shoe); 64 g of mounts in all under the shipped foot.
Chosen on the measured stance and checked on the synthetic one with hysteresis 0.1 (the joints'
friction, :mod:`footenv.physics.hysteresis`), among E = 0.5-5 MPa, η = 0.04-0.3, mass
fractions 0.5-1, heel zones 12-30 % and toe zones 0-15 %, most at the largest loss factor that
keeps ``fast``'s step. GRF residual above 30 Hz, % BW RMS / peak, hysteresis 0.1 (bare foot;
these mounts; the former ones, half the block's mass and η = 0.3, at ``fast`` on a 27.8 µs step):

    measured stance,  standard:  0.81 / 3.62   0.35 / 1.43   0.34 / 1.48
    measured stance,  fast:      0.86 / 3.87   0.38 / 1.56   0.37 / 1.76
    synthetic stance, standard:  0.26 / 1.16   0.15 / 0.97   0.17 / 1.01
    synthetic stance, fast:      0.35 / 1.56   0.21 / 1.12   0.19 / 1.05

Without hysteresis the measured stance gives 0.94 / 3.61 (bare), 0.49 / 2.25 and 0.37 / 1.79
(former) at ``standard``, 1.18 / 5.57, 0.53 / 2.24 and 0.57 / 2.47 at ``fast``: the heavier
mount is rougher there at ``standard``. Stiffer, less damped mounts (E = 3 MPa, η = 0.06) are
smoother on the measured stance (0.28-0.29 % BW at both presets) but rougher than the bare foot
on the synthetic one (0.40 at ``standard``); mounts under the rear 12 % only (not ``sr23``)
are smoother on the synthetic stance (0.12) and twice as rough on the measured one (0.72), which
rolls onto the rigid middle of the heel. A lower loss factor at half the block's mass keeps the
step too but is rougher (η = 0.19: 0.42 / 2.14 at ``fast``). The walking target of 0.15 % BW is
not reached; the ``shoe`` reaches it at 5-6× the cost.

Cost per simulated second of a measured-stance replay, relative to the bare foot without
hysteresis (CPU time, median of nine paired, interleaved runs): hysteresis alone 1.13× at
``fast`` and 1.21× at ``standard``; with the mounts 1.61× at ``fast`` (2.30× before, at the
shorter step) and 1.45-1.51× at ``standard`` (as before), all at 10 solver iterations (the
realistic foot runs ``standard`` at 7: :mod:`footenv.chain.configurations`). The mounts' five bodies and fifteen
constraints cost 1.42× per step over the chain with hysteresis at ``fast`` (12 bodies and 31
constraints) and 1.22× at ``standard`` (22 and 61); at 10 iterations the target of 1.3× the bare
foot is not met (at the realistic foot's 7 at ``standard``, 1.13× by instruction count).

**The foot shell's dashpots.** With the mounts, what is left of the measured stance's chatter
is the pylon (0.44 kg) bouncing at 40-50 Hz on the heel lamina after each rigid middle
segment lands: a mode of the lamina, which its hysteresis (stuck at these amplitudes) does not
damp and mounts under the capsules, in series with it, damp little (mounts under every sole
segment: 0.43 % BW, worse; the ground itself on a critically damped spring: 0.32-0.36). A foot
in its shell is damped there by the shell's foam, which fills the gap between the pylon's
adapter and the laminas. The layer stands for it with two dashpots (pymunk ``DampedSpring``
of stiffness 0) from the pylon's ankle to a heel and a toe sole segment's body, at the body's
centre of mass: the segments whose midpoints lie nearest ``shell_anchor_fraction`` (10 %) of the
sole's length in from each end (``sr24`` and ``sr15`` of the shipped foot, at every preset; at
``fast`` their bodies also carry ``sr23`` and ``sr14``). The heel's damps with
``shell_heel_damping_Ns_per_m`` = 450 N·s/m, the toe's with ``shell_toe_damping_Ns_per_m`` =
1000 N·s/m, and each lamina end carries ``shell_mass_kg`` = 60 g of the shell (a point mass at
the body's centre of mass: its moment of inertia is the body's; 120 g in all, with the mounts'
64 g of foam a shell of 184 g). None of these is measured or sourced.

The shell's mass is what lets the dashpots damp that much on the presets' steps. pymunk's
``DampedSpring`` removes the share 1 − e^(−c·dt·κ) of the pair's relative velocity per substep,
κ the pair's inverse effective mass along its line; on the bare lamina body (4.1 g at the heel
at ``standard``) a dashpot of more than about 125 N·s/m leaves the substep to decide how much
it damps: 330 / 580 N·s/m at their damping limit read smoother at ``standard`` than the
reference solver (a quarter of its step, 40 iterations) and move the marker deflections 5-10 %
of their peak away from it, at 20 iterations as at 7 (BENCHMARKS.md, "The shell's dashpots at
the step limit"). With 60 g on each lamina end, 450 and 1000 N·s/m are well inside their limit
(c·dt·κ = 0.15 and 0.39 at ``standard``, 0.32 and 0.80 at ``fast``, the servo pylon's rotation included) and the presets keep their
accuracy on the measured stances (gait-band GRF within 0.18 / 0.58 % BW and marker deflections
within 1.74 / 2.62 % of their peak at ``standard`` / ``fast``, the sprint the worst; 50 g leaves
it at 1.97 %, 25 g or a toe of 1200 N·s/m past the 2 % target at ``standard``). The mass adds no body and no constraint: no preset's step changes, nor the cost of a step (the
stability limit, from the chain without it, is conservative: a heavier end lowers its modes).
The foam's stiffness is left out, so the dashpots change no static equilibrium (the thesis'
laminas carry the load alone; with the hysteresis the rest pose moves within the friction's
band, because the dashpots change the path to it); the shell's 1.2 N of weight does, by
about 12 µm under 700 N. A slow load cycle loses little in them (87.3 % returned at
``standard``, 88.7 % before), and its residual travel is 0.205 mm (``fast``: 0.218 mm 0.2 s
after the unload, 0.211 mm after 2 s; 0.171 / 0.189 mm before), a little past the 0.2 mm of the
target: the friction's band held a little further out by the slower return.

The parameters were chosen on four measured stances from three sources (BENCHMARKS.md,
"Measured stances from three sources" and "The shell's mass"): OpenSim's gait2354 walk, a
fast overground walk of a Qualisys sample trial (both feet) and a sprint. More heel damping
smooths the fast walk (its pylon bouncing after the heel lands) and, past about 450 N·s/m,
roughens the OpenSim walk; more toe damping smooths the sprint (a forefoot contact); more shell
mass keeps the presets accurate but adds chatter of its own (it lands with the lamina). GRF
residual above 30 Hz, % BW RMS, OpenSim / Qualisys L / Qualisys R / sprint, ``standard`` (7
iterations) and ``fast`` (5):

    125 / 125 N·s/m, no shell mass (before)   0.188 / 0.983 / 1.790 / 2.324   0.213 / 0.795 / 1.634 / 2.238
    450 / 1000, 60 g (the default)            0.182 / 0.508 / 0.786 / 2.323   0.214 / 0.520 / 0.921 / 2.187
    450 / 1000, 50 g                          0.179 / 0.493 / 0.740 / 2.236   0.211 / 0.516 / 0.875 / 1.994
    450 / 1000, 25 g                          0.176 / 0.441 / 0.573 / 1.793   0.195 / 0.455 / 0.696 / 1.324
    450 / 1200, 60 g                          0.188 / 0.523 / 0.758 / 1.972   0.221 / 0.561 / 0.914 / 1.520

(the sprint's marker deflections at ``standard`` against the reference: 1.74 % of peak at the
default, 1.97 % at 50 g, 3.20 % at 25 g, 2.11 % with the toe at 1200 N·s/m; target 2 %.) Since the pivot correction (:mod:`footenv.chain.configurations`:
the dashpots first in the solver's order, the pivots last, gaps closed within 1.5 ms) the pivots
hold within a few hundredths of a millimetre under the heel strikes of BENCHMARKS.md ("The
pivot correction"). Other parameters tried on the same stances (100 N·s/m):
mounts under the rear 30-50 % of the sole, moduli 0.5 and 2-3 MPa, a loss factor of 0.4, a
30 mm foam, half the mass, anchors 20-30 % in from the ends: none improves every stance; mounts
under the whole sole (at 125-300 N·s/m) smooth the sprint (0.79-1.25 % BW) and roughen the walks
and the running stance, at 1.5× the cost. The dashpots' losses, like the mounts' foam, are
outside the joints: they are not in the foot's energy return (:mod:`footenv.analysis.energy`).
The mounts' groove and gear joints keep warm-start impulses; :mod:`footenv.physics.solver_state`
rescales them when the substep length changes and carries them into copies, so a copy of a model
with mounts continues bit-identically (tested).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..common import validation as v
from .geometry import BASE, FootGeometry


@dataclass(frozen=True)
class MountLayer:
    """Parameters of the compliant mounts (SI units; see the module doc)."""

    name: str = "custom-mounts"
    modulus_Pa: float = 1.0e6
    thickness_m: float = 0.015          # the foam thickness the spring stands for; none is added
    density_kg_m3: float = 1000.0
    mass_fraction: float = 1.0          # the whole foam block (see the module doc)
    loss_factor: float = 0.24
    loss_frequency_Hz: float = 20.0
    heel_fraction: float = 0.2          # mounts under the rear 20 % of the sole ...
    toe_fraction: float = 0.15          # ... and the front 15 %
    rotary_inertia_scale: float = 100.0   # the mounts' moments of inertia × this (see the module doc)
    shell_heel_damping_Ns_per_m: float = 450.0  # the foot shell's dashpot to the heel (module doc); 0: none
    shell_toe_damping_Ns_per_m: float = 1000.0  # ... and to the toe
    shell_mass_kg: float = 0.06                 # the shell's mass each dashpot's lamina end carries (none without that dashpot)
    shell_anchor_fraction: float = 0.1     # where they hold the sole: this far in from each end

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.strip():
            raise ValueError(f"mount_layer.name = {self.name!r}: must be a non-empty string")
        checked = {
            "modulus_Pa": v.positive("mount_layer.modulus_Pa", self.modulus_Pa),
            "thickness_m": v.positive("mount_layer.thickness_m", self.thickness_m),
            "density_kg_m3": v.positive("mount_layer.density_kg_m3", self.density_kg_m3),
            "mass_fraction": v.positive("mount_layer.mass_fraction", self.mass_fraction),
            "loss_factor": v.non_negative("mount_layer.loss_factor", self.loss_factor),
            "loss_frequency_Hz": v.positive("mount_layer.loss_frequency_Hz", self.loss_frequency_Hz),
            "heel_fraction": v.non_negative("mount_layer.heel_fraction", self.heel_fraction),
            "toe_fraction": v.non_negative("mount_layer.toe_fraction", self.toe_fraction),
            "rotary_inertia_scale": v.positive("mount_layer.rotary_inertia_scale", self.rotary_inertia_scale),
            "shell_heel_damping_Ns_per_m": v.non_negative("mount_layer.shell_heel_damping_Ns_per_m",
                                                          self.shell_heel_damping_Ns_per_m),
            "shell_toe_damping_Ns_per_m": v.non_negative("mount_layer.shell_toe_damping_Ns_per_m",
                                                         self.shell_toe_damping_Ns_per_m),
            "shell_mass_kg": v.non_negative("mount_layer.shell_mass_kg", self.shell_mass_kg),
            "shell_anchor_fraction": v.non_negative("mount_layer.shell_anchor_fraction", self.shell_anchor_fraction),
        }
        for key, value in checked.items():        # plain floats: JSON-ready
            object.__setattr__(self, key, float(value))
        if self.mass_fraction > 1.0:
            raise ValueError(f"mount_layer.mass_fraction = {self.mass_fraction}: must be <= 1 (a part of the foam block)")
        if self.thickness_m > 0.1:
            raise ValueError(f"mount_layer.thickness_m = {self.thickness_m}: must be <= 0.1 m")
        if self.loss_factor > 2.0:
            raise ValueError(f"mount_layer.loss_factor = {self.loss_factor}: must be <= 2")
        if self.heel_fraction + self.toe_fraction > 1.0:
            raise ValueError(f"mount_layer.heel_fraction + toe_fraction = {self.heel_fraction + self.toe_fraction:g}: "
                             "must be <= 1 (the whole sole)")
        if self.shell_anchor_fraction >= 0.5:
            raise ValueError(f"mount_layer.shell_anchor_fraction = {self.shell_anchor_fraction}: must be < 0.5 "
                             "(a point in the rear and one in the front half of the sole)")
        if self.shell_mass_kg > 1.0:
            raise ValueError(f"mount_layer.shell_mass_kg = {self.shell_mass_kg}: must be <= 1 kg (a part of a foot shell)")
        if self.heel_fraction == 0.0 and self.toe_fraction == 0.0:
            raise ValueError("mount_layer.heel_fraction and toe_fraction are both 0: no segment would get a mount")

    @property
    def retardation_time_s(self) -> float:
        """τ = η / (2π·f): each spring's damping is τ times its stiffness."""
        return self.loss_factor / (2.0 * math.pi * self.loss_frequency_Hz)

    def to_dict(self) -> dict:
        return {"kind": "mounts", **self.__dict__}


@dataclass(frozen=True)
class Mount:
    """The mount of one sole segment, at the reference configuration (world coordinates)."""

    segment: str
    body: int                            # index of the segment's body in the geometry
    centre_m: tuple[float, float]        # the capsule's midpoint: the mount body's centre
    normal: tuple[float, float]          # unit ground normal of the segment (pointing to the ground)
    mass_kg: float
    moment_kg_m2: float                  # scaled by the layer's rotary_inertia_scale
    stiffness_N_per_m: float             # E·W·L/t
    damping_Ns_per_m: float              # τ·k


def _sole_extent(geometry: FootGeometry) -> tuple[float, float]:
    """(heel end, toe end) of the sole along x [m]; a ValueError for a design without a sole."""
    if not geometry.sole:
        raise ValueError("mount layer: the design has no sole_segments to mount")
    ends = [x for name in geometry.sole for x in (geometry.segment(name).a[0], geometry.segment(name).b[0])]
    return min(ends), max(ends)


def mounted_segments(geometry: FootGeometry, layer: MountLayer) -> list[str]:
    """The sole segments that get a mount: midpoints in the rear ``heel_fraction`` or the
    front ``toe_fraction`` of the sole's extent along x, in the geometry's sole order."""
    heel_x, toe_x = _sole_extent(geometry)
    length = toe_x - heel_x
    out = []
    for name in geometry.sole:
        x = geometry.segment(name).midpoint[0]
        if x <= heel_x + layer.heel_fraction * length or x >= toe_x - layer.toe_fraction * length:
            out.append(name)
    return out


def mounts(geometry: FootGeometry, layer: MountLayer) -> list[Mount]:
    """The mounts of ``layer`` under ``geometry``'s heel and toe sole segments (module doc)."""
    t, tau = layer.thickness_m, layer.retardation_time_s
    out = []
    for name in mounted_segments(geometry, layer):
        seg = geometry.segment(name)
        a, b = np.asarray(seg.a, float), np.asarray(seg.b, float)
        u = (b - a) / float(np.linalg.norm(b - a))
        n = np.array([-u[1], u[0]])
        if n[1] > 0.0:        # the side facing the ground
            n = -n
        area = seg.width_m * seg.length_m
        k = layer.modulus_Pa * area / t
        mass = layer.mass_fraction * layer.density_kg_m3 * area * t
        moment = layer.rotary_inertia_scale * mass * (seg.length_m**2 + seg.thickness_m**2) / 12.0
        out.append(Mount(name, seg.body, tuple(0.5 * (a + b)), (float(n[0]), float(n[1])), float(mass),
                         float(moment), float(k), float(tau * k)))
    return out


@dataclass(frozen=True)
class Dashpot:
    """One of the foot shell's dashpots, at the reference configuration (world coordinates)."""

    segment: str
    body: int                            # index of the segment's body in the geometry
    base_anchor_m: tuple[float, float]   # on the base (the pylon's ankle)
    anchor_m: tuple[float, float]        # on the lamina: the centre of mass of the segment's body
    damping_Ns_per_m: float
    mass_kg: float = 0.0                 # the shell's mass carried there (added to the body, at its centre)


def shell_dashpots(geometry: FootGeometry, layer: MountLayer, ankle_m) -> list[Dashpot]:
    """The foot shell's dashpots of ``layer`` (module doc): from ``ankle_m`` (on the base) to the
    centre of mass of the body carrying the sole segment whose midpoint lies nearest
    ``shell_anchor_fraction`` of the sole's length in from its heel end (damping
    ``shell_heel_damping_Ns_per_m``), and to the one as far in from its toe end
    (``shell_toe_damping_Ns_per_m``); none where the damping is 0."""
    heel_x, toe_x = _sole_extent(geometry)
    inset = layer.shell_anchor_fraction * (toe_x - heel_x)
    out = []
    for target, damping in ((heel_x + inset, layer.shell_heel_damping_Ns_per_m),
                            (toe_x - inset, layer.shell_toe_damping_Ns_per_m)):
        if damping == 0.0:
            continue
        name = min(geometry.sole, key=lambda n: abs(geometry.segment(n).midpoint[0] - target))
        seg = geometry.segment(name)
        if seg.body == BASE:       # the base's own body: a dashpot would join it to itself
            raise ValueError(f"mount layer: the shell's dashpot would hold sole segment {name}, which is part of "
                             "the base's body; give shell_anchor_fraction elsewhere or its damping 0")
        out.append(Dashpot(name, seg.body, (float(ankle_m[0]), float(ankle_m[1])),
                           tuple(float(x) for x in geometry.bodies[seg.body].centre_m), damping,
                           layer.shell_mass_kg))
    return out


def shell_mass_by_body(dashpots: list[Dashpot], scale: float = 1.0) -> dict[int, float]:
    """The shell's mass [kg] each body carries at its dashpots, times ``scale`` (the inertia
    scale, as simulated): {body index: mass}."""
    out: dict[int, float] = {}
    for d in dashpots:
        out[d.body] = out.get(d.body, 0.0) + scale * d.mass_kg
    return out


def dashpot_step_limit(geometry: FootGeometry, dashpots: list[Dashpot], base_mass_kg: float,
                       base_moment_kg_m2: float, base_centre_m, density_scale: float = 1.0) -> float:
    """The damping limit [s] of the shell's dashpots: c·dt·κ below ``DAMPING_NUMBER``, κ the
    inverse effective mass of the pair of bodies along the dashpot's line (translation and
    rotation of both, as pymunk's ``DampedSpring`` sees it; the lamina's body with the shell's
    mass of every dashpot on it, scaled by ``density_scale`` like the body); inf without dashpots."""
    from .stability import DAMPING_NUMBER

    worst = 0.0
    shell = shell_mass_by_body(dashpots, density_scale)
    for d in dashpots:
        a, b = np.asarray(d.base_anchor_m, float), np.asarray(d.anchor_m, float)
        n = (a - b) / float(np.linalg.norm(a - b))
        rb = geometry.bodies[d.body]
        kappa = 1.0 / (rb.mass_kg + shell[d.body]) + _cross(b - np.asarray(rb.centre_m, float), n) ** 2 / rb.moment_kg_m2
        if base_mass_kg > 0.0:        # a static or kinematic base takes no impulse
            kappa += 1.0 / base_mass_kg + _cross(a - np.asarray(base_centre_m, float), n) ** 2 / base_moment_kg_m2
        worst = max(worst, d.damping_Ns_per_m * kappa)
    return DAMPING_NUMBER / worst if worst > 0 else math.inf


def _cross(r, n) -> float:
    return float(r[0] * n[1] - r[1] * n[0])


def step_limits(geometry: FootGeometry, layer_mounts: list[Mount], density_scale: float = 1.0) -> tuple[float, float]:
    """(stiffness limit 2/ω, damping limit) [s] of the mounts' springs for pymunk.

    Each mount and its segment's body, joined along the normal, are a pair of masses on the
    spring: ω² = k·(1/m + 1/M), the masses as simulated (scaled by ``density_scale`` like the
    segments). The damping limit keeps c·dt·(1/m + 1/M) below ``DAMPING_NUMBER``, as for the
    joints (:mod:`footenv.chain.stability`)."""
    from .stability import DAMPING_NUMBER

    omega_max, damping_worst = 0.0, 0.0
    for mount in layer_mounts:
        kappa = 1.0 / (mount.mass_kg * density_scale) + 1.0 / geometry.bodies[mount.body].mass_kg
        omega_max = max(omega_max, math.sqrt(mount.stiffness_N_per_m * kappa))
        damping_worst = max(damping_worst, mount.damping_Ns_per_m * kappa)
    stiff = 2.0 / omega_max if omega_max > 0 else math.inf
    damp = DAMPING_NUMBER / damping_worst if damping_worst > 0 else math.inf
    return stiff, damp
