"""Chipmunk's warm start when the substep length changes.

Chipmunk (pymunk's engine) warm-starts its iterative solver: each substep first
re-applies the impulses that contacts and pivot joints accumulated in the
previous substep, scaled by ``dt / dt_previous`` so that they stand for the
same force, and then iterates on velocity errors. It scales what it applies but
not the accumulators themselves. A contact's accumulated impulse after the
substep is therefore

    reported = accumulated_previous + corrections
    applied  = accumulated_previous · dt / dt_previous + corrections,

so after a change of length the reported impulse carries the previous
substep's whole impulse. A substep of 1 µs after substeps of 7 µs reports the
impulse of 7 µs of load, and dividing that by 1 µs gave a GRF seven times too
large (1/dt with ever shorter steps). The next substep of normal length then
warm-starts from the unscaled accumulator times 7, a kick the solver cannot
remove in its few iterations.

:func:`rescale_warm_start` removes the inconsistency at its source: before a
substep of a new length it scales every accumulator (cached contacts and pivot
joints) by ``dt / dt_previous`` itself and tells Chipmunk that the previous
length was ``dt``, so Chipmunk re-applies the scaled accumulators as they are
and the accumulators equal what was applied. Other constraints the model uses
(``DampedRotarySpring``) recompute their impulse every substep and keep no
warm start.

pymunk exposes the contacts' accumulators but keeps the pivot joint's private.
:class:`PivotImpulses` reads them at a fixed offset in Chipmunk's
``cpPivotJoint`` struct and checks that offset against the joint's public
anchors and impulse before trusting it (:func:`check_layout`); when the check
fails (another pymunk build) it warns and rescales only the contacts, and
copies of a model lose the pivots' warm start.
"""

from __future__ import annotations

import math
import warnings

import pymunk
from pymunk._chipmunk_cffi import ffi, lib

# cpPivotJoint as doubles: ... anchorA [13:15], anchorB [15:17], r1, r2, k (2x2), jAcc [25:27], bias
_ANCHOR_A, _ANCHOR_B, _J_ACC = 13, 15, 25


def _doubles(joint: pymunk.PivotJoint):
    return ffi.cast("double *", joint._constraint)


def pivot_impulse(joint: pymunk.PivotJoint) -> tuple[float, float]:
    """The pivot joint's accumulated impulse (x, y) [N·s], its warm start."""
    d = _doubles(joint)
    return (d[_J_ACC], d[_J_ACC + 1])


def set_pivot_impulse(joint: pymunk.PivotJoint, impulse: tuple[float, float]) -> None:
    """Set the pivot joint's accumulated impulse (restoring a saved state)."""
    d = _doubles(joint)
    d[_J_ACC], d[_J_ACC + 1] = float(impulse[0]), float(impulse[1])


def check_layout(joint: pymunk.PivotJoint) -> None:
    """Raise ``RuntimeError`` unless the private offsets agree with the joint's
    public anchors and impulse magnitude (call after at least one substep)."""
    d = _doubles(joint)
    a, b = joint.anchor_a, joint.anchor_b
    jx, jy = d[_J_ACC], d[_J_ACC + 1]
    ok = ((d[_ANCHOR_A], d[_ANCHOR_A + 1], d[_ANCHOR_B], d[_ANCHOR_B + 1]) == (a.x, a.y, b.x, b.y)
          and math.isclose(math.hypot(jx, jy), joint.impulse, rel_tol=1e-12, abs_tol=1e-300))
    if not ok:
        raise RuntimeError(f"pymunk {pymunk.version}: the pivot joint's struct layout is not the "
                           "one footenv knows; cannot keep the solver's warm start consistent")


class WarmStart:
    """Keeps a space's warm start consistent with its substep length (see module doc)."""

    def __init__(self, space: pymunk.Space, pivots: list[pymunk.PivotJoint]):
        self.space = space
        self.pivots = list(pivots)
        try:
            for joint in self.pivots[:1]:
                check_layout(joint)
        except RuntimeError as exc:
            warnings.warn(f"{exc}; rescaling contact impulses only", RuntimeWarning, stacklevel=3)
            self.pivots = []

    def prepare(self, dt: float) -> None:
        """Call before ``space.step(dt)`` whenever ``dt`` may differ from the last substep."""
        space = self.space
        previous = lib.cpSpaceGetCurrentTimeStep(space._space)
        if previous == 0.0 or previous == dt:
            return
        c = dt / previous
        for arbiter in space._get_arbiters():
            contacts = arbiter.contacts
            for i in range(arbiter.count):
                contacts[i].jnAcc *= c
                contacts[i].jtAcc *= c
        for joint in self.pivots:
            d = _doubles(joint)
            d[_J_ACC] *= c
            d[_J_ACC + 1] *= c
        lib.cpSpaceSetCurrentTimeStep(space._space, dt)

    # state for copies: pymunk's own pickling keeps contacts, not the pivots' accumulators
    def canonical_collision_order(self) -> None:
        """Re-insert every shape into the space's collision index as a copy of the
        space inserts them (same order, same ids, cached contacts kept).

        Chipmunk solves contacts in the order its bounding-box tree reports the
        pairs, and the tree's shape depends on its whole history; a copy of the
        space builds a fresh tree. Calling this on the original before a copy is
        taken gives both the same tree, so both solve in the same order from then on.
        """
        from pymunk.arbiter import _arbiter_from_dict, _arbiter_to_dict
        space = self.space
        arbiters = [_arbiter_to_dict(a, space) for a in space._get_arbiters()]
        shapes = list(space.shapes)
        counter = lib.cpSpaceGetShapeIDCounter(space._space)
        space.remove(*shapes)
        lib.cpSpaceSetShapeIDCounter(space._space, 0)
        space.add(*shapes)
        lib.cpSpaceSetShapeIDCounter(space._space, counter)
        for d in arbiters:
            lib.cpSpaceAddCachedArbiter(space._space, _arbiter_from_dict(d, space))

    def pivot_state(self) -> list[tuple[float, float]]:
        return [pivot_impulse(j) for j in self.pivots]

    def restore_pivot_state(self, state: list[tuple[float, float]]) -> None:
        if not self.pivots:
            return
        if len(state) != len(self.pivots):
            raise ValueError(f"pivot warm start: {len(state)} values for {len(self.pivots)} joints")
        for joint, impulse in zip(self.pivots, state):
            set_pivot_impulse(joint, impulse)
