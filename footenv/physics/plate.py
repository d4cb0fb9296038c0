"""The loading plate of the bench tests: a rigid line moved along its normal, in the engine.

A kinematic pymunk body carrying a thick segment. Moving it by setting its position
would teleport it into the foot; instead :meth:`Plate.start_step` gives it the constant
velocity that reaches the target offset at the end of the step, so Chipmunk's contacts
see a moving wall, and :meth:`Plate.end_step` stops it and puts it exactly at the target
(the velocity integrated over the substeps reaches it only up to rounding). Its contact
impulses are summed by :class:`~footenv.physics.sensing.ContactReader` with the plate's
normal, from which :meth:`Plate.reading` gives the force and the centre of pressure.
"""

from __future__ import annotations

import numpy as np
import pymunk

from ..common import validation as v
from .sensing import CAT_PLATE, PLATE

THICKNESS_M = 0.02     # half-thickness of the plate's segment: nothing tunnels through it


class Plate:
    """A rigid, kinematic plate: the line {x : n·x = offset} with the foot on the side the unit
    ``normal`` points to, ``friction`` against the foot (whose shapes carry ``foot_friction``),
    spanning ``half_length_m`` either side of the point of the line nearest the origin."""

    def __init__(self, space: pymunk.Space, normal, offset_m: float, friction: float,
                 half_length_m: float, foot_friction: float):
        n = np.array(v.point("normal", normal))
        if np.linalg.norm(n) == 0:
            raise ValueError(f"normal = {normal!r}: must not be the zero vector")
        n /= np.linalg.norm(n)
        v.finite("offset_m", offset_m)
        body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        centre = n * (offset_m - THICKNESS_M)
        body.position = tuple(centre)
        t = np.array([-n[1], n[0]]) * v.positive("half_length_m", half_length_m)
        shape = pymunk.Segment(body, tuple(-t), tuple(t), THICKNESS_M)
        friction = v.non_negative("friction", friction)
        if friction > 0.0 and foot_friction == 0.0:
            raise ValueError(f"friction = {friction}: the foot's shapes are frictionless "
                             "(ground_friction = 0), so the plate friction can only be 0")
        # pymunk multiplies the two shapes' coefficients; the foot's is ground_friction
        shape.friction = friction / foot_friction if friction > 0.0 else 0.0
        shape.collision_type = PLATE
        shape.filter = pymunk.ShapeFilter(categories=CAT_PLATE)
        space.add(body, shape)
        self.body, self.shape, self.normal = body, shape, n
        self.offset_m = float(offset_m)
        self.target_m = None
        self.friction, self.half_length_m, self.foot_friction = friction, float(half_length_m), foot_friction

    def rebuilt(self, space: pymunk.Space) -> "Plate":
        """The same plate, where it is now, in a new space."""
        return Plate(space, tuple(self.normal), self.offset_m, self.friction, self.half_length_m,
                     self.foot_friction)

    def move(self, offset_m: float) -> None:
        """Reach ``offset_m`` at the end of the next step."""
        self.target_m = v.finite("offset_m", offset_m)

    def start_step(self, duration_s: float) -> float:
        """Set the velocity for a step of ``duration_s``; returns the speed along the normal [m/s]."""
        rate = 0.0
        if self.target_m is not None:
            rate = (self.target_m - self.offset_m) / duration_s
            self.body.velocity = tuple(self.normal * rate)
        return rate

    def end_step(self, rate: float) -> None:
        """Stop, at the target exactly if the plate moved."""
        self.body.velocity = (0.0, 0.0)
        if rate:
            self.offset_m = self.target_m
            self.body.position = tuple(self.normal * (self.offset_m - THICKNESS_M))
        self.target_m = None

    def reading(self, impulse, contact_duration_s: float) -> tuple[float, tuple[float, float] | None]:
        """Force along the normal [N] (on the plate, see sensing.IMPULSE_SIGN) and the centre of
        pressure [m] from the plate's summed impulse (J_x, J_y, Σ t·J_n) over ``contact_duration_s``."""
        n = self.normal
        normal_impulse = impulse[0] * n[0] + impulse[1] * n[1]
        force = float(normal_impulse / contact_duration_s)
        cop = None
        if normal_impulse != 0.0:
            t = impulse[2] / normal_impulse
            cop = (float(n[0] * self.offset_m - n[1] * t), float(n[1] * self.offset_m + n[0] * t))
        return force, cop
