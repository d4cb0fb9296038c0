"""Estimated wall time of a simulation, to tell minutes from days before any work.

``SUBSTEP_COST_PER_BODY_S`` is the measured cost of a physics substep of the
shipped Vari-Flex divided by its body count (14 µs for 22 bodies on a shared
two-core machine). The physics layer (:mod:`footenv.physics.budget`) and the
checks of the layers below it (segment counts, bench-test points) estimate
with it.
"""

from __future__ import annotations

SUBSTEP_COST_PER_BODY_S = 0.6e-6


def wall_time_estimate_s(n_substeps: float, n_bodies: int) -> float:
    """Rough wall time [s] of ``n_substeps`` substeps of a model with ``n_bodies`` bodies."""
    return float(n_substeps) * SUBSTEP_COST_PER_BODY_S * max(int(n_bodies), 1)


def describe_wall_time(seconds: float) -> str:
    """'12 s', '3.4 min', '2.1 h', '5.0 days' or '3e+05 years'."""
    if seconds < 120:
        return f"{seconds:.2g} s"
    if seconds < 7200:
        return f"{seconds / 60:.2g} min"
    if seconds < 2 * 86400:
        return f"{seconds / 3600:.2g} h"
    if seconds < 2 * 365.25 * 86400:
        return f"{seconds / 86400:.2g} days"
    return f"{seconds / (365.25 * 86400):.2g} years"
