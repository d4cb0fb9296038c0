"""Bounded work: how many physics substeps a call may cost, and the smallest physics step.

The model takes equal substeps no longer than its physics step, so the work of
a call grows with the simulated time divided by the step. Two limits keep a
mistake (a step of 1e6 s, a stance file in milliseconds, 1000 segments, a
damping of 10 N·m·s/rad) from turning into a run that never ends:

* ``MAX_SUBSTEPS_PER_STEP``: a single :meth:`FootModel.step` (or FMU
  communication step) that would take more substeps is refused before any
  work, with :class:`WorkRefused` naming the substeps and the estimated wall
  time. For the shipped foot (a physics step of about 7 µs with the thesis
  chain, 18 µs with the default preset) the cap is 70-180 s of simulated time
  per call, a few minutes of wall time, far above any stance or FMU
  communication step.
* ``PHYSICS_STEP_WARN_S`` and ``PHYSICS_STEP_FLOOR_S``: a model whose physics
  step (from the stability estimate, the damping limit, or given) is below the
  first warns with :class:`SlowStepWarning` and the estimated wall time per
  simulated second; below the floor it is refused (a second of simulated time
  would be 1e8 substeps, hours of wall time).

* ``LONG_RUN_WARN_S``: a run (a stance replay, a bench test) whose estimated
  wall time, from its simulated time and physics step, is above it warns with
  :class:`SlowStepWarning` and the estimate before it starts (:func:`warn_long_run`):
  a damping of 1 N·m·s/rad makes a replay of the shipped stance take over a minute.

Wall times are estimates (:mod:`footenv.common.cost`); they are meant to tell
minutes from days.
"""

from __future__ import annotations

import math
import warnings

from ..common.cost import (SUBSTEP_COST_PER_BODY_S,  # noqa: F401  (re-exported)
                            describe_wall_time, wall_time_estimate_s)

MAX_SUBSTEPS_PER_STEP = 10_000_000
PHYSICS_STEP_WARN_S = 1e-7
PHYSICS_STEP_FLOOR_S = 1e-8
LONG_RUN_WARN_S = 60.0


class WorkRefused(ValueError):
    """A call or a configuration would cost more work than the documented limits allow."""


class SlowStepWarning(RuntimeWarning):
    """The physics step is so short that a run will take long (estimate in the message)."""


def substeps(duration_s: float, physics_step_s: float) -> int:
    """Equal substeps no longer than ``physics_step_s`` that make up ``duration_s``."""
    return max(1, math.ceil(duration_s / physics_step_s - 1e-9))


def check_step(duration_s: float, physics_step_s: float, n_bodies: int,
               cap: int = MAX_SUBSTEPS_PER_STEP) -> int:
    """The substep count of a step of ``duration_s``; raises :class:`WorkRefused` above ``cap``."""
    planned = duration_s / physics_step_s
    if planned > cap:
        wall = describe_wall_time(wall_time_estimate_s(planned, n_bodies))
        raise WorkRefused(
            f"duration_s = {duration_s!r}: would take {planned:.3g} substeps of {physics_step_s:.3g} s "
            f"(about {wall} of wall time); one step may take at most {cap:,} substeps "
            f"({cap * physics_step_s:.3g} s of simulated time): split it into shorter steps")
    return substeps(duration_s, physics_step_s)


def check_physics_step(physics_step_s: float, n_bodies: int, reason: str = "") -> None:
    """Warn below ``PHYSICS_STEP_WARN_S``, refuse below ``PHYSICS_STEP_FLOOR_S``.

    ``reason`` says what set the step (e.g. "limited by the joint damping ...")."""
    if physics_step_s >= PHYSICS_STEP_WARN_S:
        return
    per_second = 1.0 / physics_step_s
    wall = describe_wall_time(wall_time_estimate_s(per_second, n_bodies))
    why = f" ({reason})" if reason else ""
    message = (f"physics step {physics_step_s:.3g} s{why}: one second of simulated time is "
               f"{per_second:.3g} substeps, about {wall} of wall time")
    if physics_step_s < PHYSICS_STEP_FLOOR_S:
        raise WorkRefused(f"{message}; below the floor of {PHYSICS_STEP_FLOOR_S:g} s, refused")
    warnings.warn(f"{message} (below {PHYSICS_STEP_WARN_S:g} s)", SlowStepWarning, stacklevel=3)


def warn_long_run(what: str, simulated_s: float, physics_step_s: float, n_bodies: int,
                  at_least: bool = False) -> float:
    """Warn if ``simulated_s`` of simulated time would take more than ``LONG_RUN_WARN_S`` of
    wall time; returns the estimate [s]. ``at_least``: the simulated time is a lower bound."""
    n = simulated_s / physics_step_s
    wall = wall_time_estimate_s(n, n_bodies)
    if wall > LONG_RUN_WARN_S:
        bound = "at least " if at_least else ""
        warnings.warn(f"{what}: {bound}{simulated_s:.3g} s of simulated time at a physics step of "
                      f"{physics_step_s:.3g} s, {n:.3g} substeps, about {bound}{describe_wall_time(wall)} "
                      "of wall time", SlowStepWarning, stacklevel=3)
    return wall
