"""Constant forces applied inside the physics engine, with no Python per substep.

pymunk clears a body's force after every substep, so a dead load applied with
``apply_force_at_world_point`` costs a Python call on every substep. Instead,
a :class:`ConstantForce` is a zero-length ``DampedSpring`` from the loaded
point to an anchor far away along the force (``FAR_M``), with stiffness
|F|/distance and no damping: Chipmunk applies k·d·dt along the line, i.e. the
force F at the point, within its own step. When the point moves by δ the force
changes by at most δ/FAR_M relatively (in magnitude and direction); the anchor
is re-set to the point's current position at every :meth:`ConstantForce.refresh`
(the model does it once per step), so δ is the motion within one step:
under 1e-5 of the force for motions below 10 cm.

A uniform velocity drag (``pymunk.Space.damping``) scales every velocity after
the constraints' impulses of a substep, this spring's included, while an
applied force is added after the drag. :meth:`ConstantForce.refresh` takes the
drag's factor per substep and divides it out (``gain`` = e^(λ·dt)), so the
force held is the force asked for with or without drag.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pymunk

FAR_M = 1.0e4   # distance of the anchor along the force [m]


class ConstantForce:
    """A force [N] (world x, y) held on ``body`` at the body-local point ``local``."""

    def __init__(self, space: pymunk.Space, body: pymunk.Body, local, force=(0.0, 0.0)):
        self.space, self.body, self.local = space, body, tuple(local)
        self.spring = None
        self.force = (0.0, 0.0)
        self._added = False
        self.set(force)

    def set(self, force) -> None:
        """Hold ``force`` [N]; a force on a kinematic or static body has no effect, as in pymunk."""
        self.force = (float(force[0]), float(force[1]))
        magnitude = math.hypot(*self.force)
        if magnitude == 0.0 or self.body.body_type != pymunk.Body.DYNAMIC:
            if self._added:
                self.space.remove(self.spring)
                self._added = False
            return
        if self.spring is None:
            self.spring = pymunk.DampedSpring(self.space.static_body, self.body, (0.0, 0.0), self.local,
                                              0.0, 0.0, 0.0)
            self.spring.collide_bodies = False
        if not self._added:
            self.space.add(self.spring)
            self._added = True
        self.refresh(self._gain)

    _gain = 1.0

    def refresh(self, gain: float = 1.0) -> None:
        """Put the far anchor back at FAR_M along the force from the point's current position;
        ``gain`` (e^(λ·dt) under a drag λ, see the module doc) multiplies the spring's force."""
        self._gain = gain
        if not self._added:
            return
        p = self.body.local_to_world(self.local)
        magnitude = math.hypot(*self.force)
        self.spring.stiffness = magnitude * gain / FAR_M
        self.spring.anchor_a = (p.x + self.force[0] / magnitude * FAR_M, p.y + self.force[1] / magnitude * FAR_M)

    def spring_force(self) -> tuple[float, float]:
        """The force [N] the spring applies now (it equals ``force`` right after
        :meth:`refresh`, and drifts by the point's motion over FAR_M as the point moves)."""
        if not self._added:
            return (0.0, 0.0)
        p = self.body.local_to_world(self.local)
        k = self.spring.stiffness
        ax, ay = self.spring.anchor_a
        return (k * (ax - p.x), k * (ay - p.y))

    def remove(self) -> None:
        """Stop applying the force (the spring leaves the space)."""
        self.set((0.0, 0.0))


@dataclass
class AppliedLoad:
    """A named dead load of :meth:`footenv.model.FootModel.set_load`: ``force_N`` (world x, y) at
    the body-local point ``local`` of ``body``, held by ``constant``."""

    body: pymunk.Body
    local: tuple[float, float]
    force_N: tuple[float, float]
    constant: ConstantForce
