"""Solver state that pymunk keeps private: the warm start and the bias velocities.

Two jobs need it: forces that are right at any step length (the warm start
when the substep length changes) and copies that continue bit-identically.

Warm start when the substep length changes
------------------------------------------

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

:meth:`SolverState.prepare` removes the inconsistency at its source: before a
substep of a new length it scales every accumulator (cached contacts and pivot
joints) by ``dt / dt_previous`` itself and tells Chipmunk that the previous
length was ``dt``, so Chipmunk re-applies the scaled accumulators as they are
and the accumulators equal what was applied. Other constraints the model uses
(``DampedRotarySpring``) recompute their impulse every substep and keep no
warm start.

Copies
------
pymunk pickles a space with its bodies, constraints, handlers and the contacts'
accumulators, but not the pivot joints' accumulated impulses nor the bodies'
bias velocities (the pseudo-velocities by which Chipmunk pushes overlapping
shapes apart; the position update of the next substep uses them). Without them
a copy solves its first substep differently. And Chipmunk solves contacts in
the order its bounding-box tree reports the pairs, a tree whose shape depends
on its whole history, while a copy builds a fresh one.
:meth:`SolverState.private_state` and :meth:`SolverState.restore` carry the
first two; :meth:`SolverState.canonical_collision_order` gives the original the
tree a copy builds.

pymunk exposes the contacts' accumulators but keeps the pivot joint's and the
body's fields private. They are read at fixed offsets in Chipmunk's
``cpPivotJoint`` and ``cpBody`` structs, checked against the public anchors,
impulse, mass, position, velocity and angle before they are trusted
(:func:`check_layout`); when the check fails (another pymunk build) the model
warns and rescales only the contacts, and copies may differ slightly.
"""

from __future__ import annotations

import math
import warnings

import pymunk
from pymunk._chipmunk_cffi import ffi, lib

# cpPivotJoint as doubles: ... anchorA [13:15], anchorB [15:17], r1, r2, k (2x2), jAcc [25:27], bias
_ANCHOR_A, _ANCHOR_B, _J_ACC = 13, 15, 25
# cpBody as doubles: 2 function pointers, m, m_inv, i, i_inv, cog, p [8:10], v [10:12], f, a [14],
# w [15], t, transform [17:23], userData, v_bias [24:26], w_bias [26]
_MASS, _POSITION, _VELOCITY, _ANGLE, _V_BIAS = 2, 8, 10, 14, 24
# cpGearJoint as doubles: the constraint [0:13], phase [13], ratio [14], ratio_inv, iSum, bias, jAcc [18]
_GEAR_PHASE, _GEAR_RATIO, _GEAR_J_ACC = 13, 14, 18
# cpGrooveJoint as doubles: the constraint [0:13], grv_n [13:15], grv_a [15:17], grv_b [17:19],
# anchorB [19:21], grv_tn, clamp, r1, r2, k (2x2), jAcc [32:34], bias
_GROOVE_A, _GROOVE_B, _GROOVE_ANCHOR_B, _GROOVE_J_ACC = 15, 17, 19, 32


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


def _gear_layout_ok(joint: pymunk.GearJoint) -> bool:
    """Whether the private offsets agree with the gear joint's public phase, ratio and impulse."""
    d = _doubles(joint)
    return (d[_GEAR_PHASE] == joint.phase and d[_GEAR_RATIO] == joint.ratio
            and math.isclose(abs(d[_GEAR_J_ACC]), joint.impulse, rel_tol=1e-12, abs_tol=1e-300))


def _groove_layout_ok(joint: pymunk.GrooveJoint) -> bool:
    """Whether the private offsets agree with the groove joint's public groove, anchor and impulse."""
    d = _doubles(joint)
    a, b, anchor = joint.groove_a, joint.groove_b, joint.anchor_b
    return ((d[_GROOVE_A], d[_GROOVE_A + 1], d[_GROOVE_B], d[_GROOVE_B + 1], d[_GROOVE_ANCHOR_B],
             d[_GROOVE_ANCHOR_B + 1]) == (a.x, a.y, b.x, b.y, anchor.x, anchor.y)
            and math.isclose(math.hypot(d[_GROOVE_J_ACC], d[_GROOVE_J_ACC + 1]), joint.impulse,
                             rel_tol=1e-12, abs_tol=1e-300))


def _body_doubles(body: pymunk.Body):
    return ffi.cast("double *", body._body)


def check_layout(joint: pymunk.PivotJoint, body: pymunk.Body | None = None) -> None:
    """Raise ``RuntimeError`` unless the private offsets agree with the joint's
    public anchors and impulse magnitude and the body's mass and pose."""
    d = _doubles(joint)
    a, b = joint.anchor_a, joint.anchor_b
    jx, jy = d[_J_ACC], d[_J_ACC + 1]
    ok = ((d[_ANCHOR_A], d[_ANCHOR_A + 1], d[_ANCHOR_B], d[_ANCHOR_B + 1]) == (a.x, a.y, b.x, b.y)
          and math.isclose(math.hypot(jx, jy), joint.impulse, rel_tol=1e-12, abs_tol=1e-300))
    if ok and body is not None:
        e = _body_doubles(body)
        ok = ((e[_MASS], e[_POSITION], e[_POSITION + 1], e[_VELOCITY], e[_VELOCITY + 1], e[_ANGLE],
               e[_ANGLE + 1], e[_ANGLE + 3], e[_ANGLE + 4])
              == (body.mass, body.position.x, body.position.y, body.velocity.x, body.velocity.y,
                  body.angle, body.angular_velocity, math.cos(body.angle), math.sin(body.angle)))
    if not ok:
        raise RuntimeError(f"pymunk {pymunk.version}: the pivot joint's or body's struct layout is "
                           "not the one footenv knows; cannot keep the solver's private state")


def _checked(joints, layout_ok, kind: str, whose: str) -> list:
    """``joints`` as a list if the private layout of their ``kind`` is the one footenv knows;
    else a warning and no joints (their warm start then neither rescaled nor copied)."""
    joints = list(joints)
    if joints and not layout_ok(joints[0]):
        warnings.warn(f"pymunk {pymunk.version}: the {kind}'s struct layout is not the one footenv knows; "
                      f"{whose} warm start is neither rescaled nor copied", RuntimeWarning, stacklevel=4)
        return []
    return joints


class SolverState:
    """A space's private solver state: warm start kept consistent with the substep
    length, and saved and restored for copies (see the module doc)."""

    def __init__(self, space: pymunk.Space, pivots: list[pymunk.PivotJoint], bodies: list[pymunk.Body],
                 sliders=(), grooves=()):
        self.space = space
        self.pivots = list(pivots)
        # the sole mounts' groove joints (footenv.chain.mounts) and the joints' friction sliders
        # (GearJoint, footenv.physics.hysteresis) warm-start like pivots too
        self.grooves = _checked(grooves, _groove_layout_ok, "groove joint", "the mounts'")
        self.sliders = _checked(sliders, _gear_layout_ok, "gear joint", "the joint friction's")
        self.bodies = [b for b in bodies if b.body_type == pymunk.Body.DYNAMIC]
        try:
            if self.pivots:
                check_layout(self.pivots[0], self.bodies[0] if self.bodies else None)
        except RuntimeError as exc:
            warnings.warn(f"{exc}; rescaling contact impulses only", RuntimeWarning, stacklevel=3)
            self.pivots, self.bodies = [], []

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
        for joints, offset, size in ((self.pivots, _J_ACC, 2), (self.sliders, _GEAR_J_ACC, 1),
                                     (self.grooves, _GROOVE_J_ACC, 2)):
            for joint in joints:
                d = _doubles(joint)
                for i in range(offset, offset + size):
                    d[i] *= c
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

    def private_state(self) -> dict:
        """The pivots' accumulated impulses and the bodies' bias velocities."""
        bias = []
        for body in self.bodies:
            e = _body_doubles(body)
            bias.append((e[_V_BIAS], e[_V_BIAS + 1], e[_V_BIAS + 2]))
        state = {"pivot_impulses": [pivot_impulse(j) for j in self.pivots], "bias_velocities": bias}
        if self.sliders:
            state["slider_impulses"] = [_doubles(j)[_GEAR_J_ACC] for j in self.sliders]
        if self.grooves:
            state["groove_impulses"] = [(_doubles(j)[_GROOVE_J_ACC], _doubles(j)[_GROOVE_J_ACC + 1])
                                        for j in self.grooves]
        return state

    def restore(self, state: dict) -> None:
        """Put back what :meth:`private_state` returned (on the same model's copy)."""
        pivots, bias = state["pivot_impulses"], state["bias_velocities"]
        if len(pivots) != len(self.pivots) or len(bias) != len(self.bodies):
            raise ValueError(f"solver state: {len(pivots)} pivots and {len(bias)} bodies for a model "
                             f"with {len(self.pivots)} and {len(self.bodies)}")
        for joint, impulse in zip(self.pivots, pivots):
            set_pivot_impulse(joint, impulse)
        for joint, impulse in zip(self.sliders, state.get("slider_impulses", ())):
            _doubles(joint)[_GEAR_J_ACC] = float(impulse)
        for joint, (jx, jy) in zip(self.grooves, state.get("groove_impulses", ())):
            d = _doubles(joint)
            d[_GROOVE_J_ACC], d[_GROOVE_J_ACC + 1] = float(jx), float(jy)
        for body, values in zip(self.bodies, bias):
            e = _body_doubles(body)
            e[_V_BIAS], e[_V_BIAS + 1], e[_V_BIAS + 2] = values
