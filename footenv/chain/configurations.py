"""Named foot configurations: the realistic foot (the default) and the thesis' idealized one.

A configuration names the two settings that decide how the foot loses energy and meets the
ground, on top of a design and a fidelity preset:

* ``"realistic"`` (the default of the library, the command line, the environment and the FMU):
  the laminate's hysteresis ``hysteresis = 0.1`` (:mod:`footenv.physics.hysteresis`: Coulomb
  friction in every joint, about 10 % of a slow body-weight load cycle lost) and the heel's and
  toe's sole capsules on compliant mounts, with the foot shell's two dashpots from the ankle to
  the heel and the toe, whose lamina ends carry 60 g of the shell each (``sole_layer =
  "mounts"``, :mod:`footenv.chain.mounts`). It dissipates,
  stops ringing within a few milliseconds and removes about 80 % of the impact chatter of a
  measured stance (BENCHMARKS.md, "Realistic foot").
* ``"ideal"``: the thesis' foot, lossless joints on rigid sole capsules (``hysteresis = 0``, no
  sole layer). Every comparison with the thesis in the README and BENCHMARKS.md is made with it,
  and the golden outputs (``tests/test_identical_outputs.py``) hold it bit for bit.

``hysteresis`` and ``sole_layer`` given explicitly override the configuration's values; the
configuration a model reports is the one its values match, or ``"custom"``. The sole layer of a
configuration applies where there is a sole on the ground: a design without ``sole_segments``
(the beam checks), a foot with no ground, and the bench tests (whose plate presses the bare
laminas, as the thesis' Instron tests did) get none; the hysteresis applies everywhere.

Solver iterations: the realistic foot runs ``standard`` with 7 pymunk iterations and ``fast``
with 5 instead of the presets' 10 (``REALISTIC_STANDARD_ITERATIONS``, ``REALISTIC_FAST_ITERATIONS``),
where it is the foot a model gets: its hysteresis and sole layer the configuration's (a foot with
no ground and the bench tests, which get no sole layer, included) and the preset's own numerics
(iterations, step safety, chain and rotary-inertia scaling and pivot correction not given, no
physics step or inertia scale of its own). A foot that dissipates converges in fewer: on four measured stances from three
sources its gait-band vertical GRF stays within 0.18 % BW (``standard``) and 0.58 % BW (``fast``)
of the reference solver (40 iterations, a quarter of the step) and its marker deflections within
1.74 % and 2.62 % of their peak (targets 0.5 / 1 % BW and 2 / 5 %), while the lossless foot at 10
differs from its own reference by 1.26 % BW and 2.2 % at ``standard`` (BENCHMARKS.md, the ideal
foot's measured-stance table). ``thesis`` keeps 10 as the thesis' chain. With 7 iterations the
default replay of a measured stance executes 1.13× the instructions of the ideal foot's at 10
(callgrind); the environment at ``fast`` with 5, 1.17× (1.66× before the correction, at 10).

Pivot correction (``pivot_correction_s``, :data:`PIVOT_CORRECTION_S`): Chipmunk closes a gap
opened at a pivot joint by a share of it per substep, set by the joint's error bias, by default
about 10 % per 1/60 s (a time constant of 0.16 s), and solves the constraints in the order they
were added, every iteration. On the realistic foot the mounts and the shell's dashpots, added
after the pivots, pulled the light heel segments off their pivots faster than that closed them:
at ``fast`` (10 iterations) a heel strike of 2000 N within 10 ms, or 2640 N within 40 ms, drifted
a pivot past the divergence tolerance (0.907 mm), and fewer iterations were not possible. Every
foot but the ideal one therefore solves the shell's dashpots first and the pivots last, each
pivot closing a gap with the time constant τ = 1.5 ms (error bias e^(−1/τ), the share left after
1 s; below 1/745 s it underflows to 0, so τ is at least ``MIN_PIVOT_CORRECTION_S``, 1.4 ms). The
same heel strikes then open the pivots by at most 0.03 mm at ``fast`` with 5 iterations (the ideal
foot's own: 0.12-0.26 mm at 10) and the measured stances at 2640 N by 0.03 mm (0.62 mm before).
In Chipmunk's order τ alone held the 2640 N heel strike to 0.18 mm at 10 iterations and
0.64 mm at 5, where 2000 N within 10 ms diverged; at 5 iterations τ = 3 ms doubled the measured stances'
gaps, and with 10 ms the SYNTHETIC running stance and a fast walk at 2640 N diverged. The correction moves
no static equilibrium (the gaps close at rest either way; where friction holds the foot, its rest
pose within the friction's band follows the path there, tens of µm) and changes the GRF residual above
30 Hz of the measured stances by -2.6 to +11.5 %, at ``fast`` partly from its fewer iterations
(BENCHMARKS.md, "The pivot correction"). The ideal
foot keeps Chipmunk's default and order, so the thesis' chain and every comparison with it stay
bit for bit; ``pivot_correction_s=None`` gives any foot Chipmunk's (and, as any correction given,
the preset's iterations). The correction follows the foot's values, not the name asked for: a
foot that is not the ideal one's values (``configuration="ideal", hysteresis=0.05``, say) gets it.
"""

from __future__ import annotations

from dataclasses import dataclass

REALISTIC_STANDARD_ITERATIONS = 7    # the solver iterations of the realistic foot at ``standard`` (module doc)
REALISTIC_FAST_ITERATIONS = 5        # ... and at ``fast``
PIVOT_CORRECTION_S = 1.5e-3          # the pivots' error-correction time constant of every foot but the ideal one
MIN_PIVOT_CORRECTION_S = 1.4e-3      # Chipmunk's error bias exp(-1/τ) underflows to 0 below 1/745 s


@dataclass(frozen=True)
class Configuration:
    """What a named configuration sets (a sole layer by its name in ``footenv.chain.sole.SOLE_LAYERS``)."""

    name: str
    hysteresis: float
    sole_layer: str
    summary: str
    iterations: tuple = ()           # ((preset name, solver iterations), ...): where they differ from the preset's
    pivot_correction_s: float | None = PIVOT_CORRECTION_S   # the pivots' error correction (module doc); None: Chipmunk's

    def preset_iterations(self, preset_name: str) -> int | None:
        """The solver iterations this configuration runs at the named preset, or None (the preset's)."""
        return dict(self.iterations).get(preset_name)


CONFIGURATIONS: dict[str, Configuration] = {
    "realistic": Configuration("realistic", 0.1, "mounts",
                               "laminate hysteresis 0.1, compliant heel and toe mounts and the shell's dashpots",
                               iterations=(("standard", REALISTIC_STANDARD_ITERATIONS),
                                           ("fast", REALISTIC_FAST_ITERATIONS))),
    "ideal": Configuration("ideal", 0.0, "none", "the thesis' lossless bare foot", pivot_correction_s=None),
}
CONFIGURATION_NAMES = tuple(CONFIGURATIONS)
DEFAULT_CONFIGURATION = "realistic"


class _Configured:
    """The sentinel :data:`CONFIGURED`: "the configuration's value"."""

    def __repr__(self) -> str:
        return "CONFIGURED"

    def __reduce__(self):
        return "CONFIGURED"


CONFIGURED = _Configured()


def pivot_correction(name: str) -> float | None:
    """The pivots' error-correction time constant [s] of the configuration named ``name`` (as
    :func:`matching` names it): the ideal foot's is None (Chipmunk's own), every other foot's,
    ``"custom"`` included, :data:`PIVOT_CORRECTION_S`."""
    return PIVOT_CORRECTION_S if name == "custom" else configuration(name).pivot_correction_s


def check_pivot_correction(value) -> float | None:
    """``value`` as a pivot correction time constant [s]: None (Chipmunk's default) or a finite
    number of at least :data:`MIN_PIVOT_CORRECTION_S`."""
    if value is None:
        return None
    from ..common import validation as v
    tau = v.positive("pivot_correction_s", value)
    if tau < MIN_PIVOT_CORRECTION_S:
        raise ValueError(f"pivot_correction_s = {value!r}: must be at least {MIN_PIVOT_CORRECTION_S:g} s "
                         "(Chipmunk's error bias exp(-1/τ) underflows below it), or None for Chipmunk's default")
    return tau


def configuration(name) -> Configuration:
    """The named configuration, or a ValueError naming the allowed ones."""
    if isinstance(name, Configuration):
        return name
    if not isinstance(name, str) or name not in CONFIGURATIONS:
        raise ValueError(f"configuration = {name!r}: unknown; allowed: {', '.join(CONFIGURATION_NAMES)}")
    return CONFIGURATIONS[name]


def configured(name, hysteresis=CONFIGURED, sole_layer=CONFIGURED, *, sole: bool = True) -> tuple:
    """``(hysteresis, sole_layer)`` for configuration ``name``: the values given, or the
    configuration's for those left :data:`CONFIGURED`. ``sole=False`` (no sole on the ground)
    makes the configuration's sole layer none; an explicit one is kept (and refused downstream
    where it cannot act)."""
    config = configuration(name)
    if hysteresis is CONFIGURED:
        hysteresis = config.hysteresis
    if sole_layer is CONFIGURED:
        sole_layer = config.sole_layer if sole else "none"
    return hysteresis, sole_layer


def matching(hysteresis: float, sole_layer, *, sole: bool = True) -> str:
    """The name of the configuration these values are (with ``sole=False``, one whose sole layer
    does not apply), or ``"custom"``. ``sole_layer``: a layer (or None) or a layer's name; a
    layer matches a configuration's only if all its parameters are that layer's, whatever its
    name."""
    from dataclasses import replace

    from .sole import resolve
    layer = resolve(sole_layer)
    for config in CONFIGURATIONS.values():
        expected = resolve(config.sole_layer if sole else "none")
        same = (layer is None and expected is None) or (
            layer is not None and type(layer) is type(expected) and replace(layer, name=expected.name) == expected)
        if float(hysteresis) == config.hysteresis and same:
            return config.name
    return "custom"
