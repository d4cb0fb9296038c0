"""Coming to rest under held loads: a uniform velocity drag, tapered until its bias is negligible.

pymunk applies a uniform drag (``Space.damping``) after the spring impulses of a substep,
which biases the static equilibrium: spring deflections come out too large by the factor
e^(λ·dt). :func:`settle` therefore starts at a strong drag and cuts it tenfold each time the
foot is at rest, until λ·dt is below the allowed bias, then restores the drag the model had.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..common import validation as v
from .sensing import Sensors
from .settings import check_drag_rate


@dataclass
class SettleResult:
    """What :func:`settle` reached."""

    sensors: Sensors         # at the end of the last step
    settled: bool            # rest reached within the allowed simulated time
    time_s: float            # simulated time taken [s]
    max_speed_m_s: float     # largest body speed at the end [m/s]


def settle(model, max_time_s: float = 2.0, speed_tolerance_m_s: float = 1e-5, drag_rate_per_s: float = 300.0,
           bias_tolerance: float = 1e-5, check_every_s: float = 0.005) -> SettleResult:
    """Step ``model`` (a :class:`~footenv.model.FootModel`) with its loads held until no body is
    faster than ``speed_tolerance_m_s`` with λ·dt < ``bias_tolerance``, checking every
    ``check_every_s`` of simulated time, for at most ``max_time_s``; the drag starts at
    ``drag_rate_per_s`` and is restored to the model's own at the end."""
    v.positive("max_time_s", max_time_s)
    v.positive("speed_tolerance_m_s", speed_tolerance_m_s)
    v.positive("bias_tolerance", bias_tolerance)
    before = model.drag_rate_per_s
    rate = check_drag_rate("drag_rate_per_s", drag_rate_per_s)
    elapsed, settled = 0.0, False
    model.set_drag_rate(rate)
    try:
        while elapsed < max_time_s:
            sensors = model.step(check_every_s)
            elapsed += check_every_s
            speed = model.assembly.largest_speed()
            if speed < speed_tolerance_m_s:
                if rate * model.substep_s < bias_tolerance:
                    settled = True
                    break
                rate = rate / 10.0
                model.set_drag_rate(rate)
    finally:
        model.set_drag_rate(before)
    return SettleResult(sensors, settled, elapsed, speed)
