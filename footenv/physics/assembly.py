"""The foot assembled in a pymunk space: bodies, joints, springs, capsules, ground, sole pads.

:class:`Assembly` builds the space from :class:`~footenv.physics.settings.ModelSettings` and
reads its bodies back in plain numbers (poses, joint deformations, capsule outlines), so that
nothing outside :mod:`footenv.physics` needs pymunk's objects.

* One pymunk body per rigid piece of :mod:`footenv.chain.geometry` (rigid links and welds
  merged), pivot joints at the nodes, and a ``DampedRotarySpring`` per joint with the
  stiffness law's k, the joint damping b and a rest angle equal to the undeformed relative
  angle of the two bodies.
* Contact shapes are capsules (pymunk segments) on the lamina mid-lines with a radius of half
  the local thickness. Laminas collide with the ground, the plate and (``lamina_contact``)
  with each other, never within one lamina.
* A clamped pylon or a wall base is a kinematic body; a servo pylon is held to a kinematic
  reference body by a stiff, critically damped rotary spring.
* ``hysteresis`` adds a friction slider beside every joint spring (:mod:`footenv.physics.hysteresis`).
* The sole layer's pads hang on damped springs under their segments (:mod:`footenv.chain.sole`);
  a mount layer moves the heel's and toe's capsules onto mounts that slide along the segment's
  normal on a damped spring (:mod:`footenv.chain.mounts`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymunk

from ..chain.geometry import BASE
from ..chain.mounts import shell_mass_by_body
from ..design.contact import COLLISION_SLOP_M, collision_bias
from .hysteresis import add_joint_friction
from .loads import ConstantForce
from .sensing import CAT_GROUND, CAT_LAMINA0, CAT_PLATE, CAT_SOLE, FOOT, GROUND, ContactReader
from .settings import ModelSettings
from .solver_state import SolverState

GRAVITY_M_S2 = 9.81
SERVO_OMEGA_RAD_S = 2.88e4   # pylon angle servo's natural frequency (4.6 kHz), ...
SERVO_STEP_NUMBER = 0.6      # ... lowered where needed to keep ω·dt <= 0.6 (explicit spring)
GROUND_HALF_THICKNESS_M = 0.05   # a thick slab: nothing tunnels through it


@dataclass(frozen=True)
class Outline:
    """The foot as it touches and is drawn, in world coordinates [m], plain numbers."""

    names: tuple[str, ...]       # contact capsules: the segments (geometry order), then "sole:<segment>"
    capsules_m: np.ndarray       # (n, 2, 2) end centres of each contact capsule
    radii_m: np.ndarray          # (n,) capsule radii
    laminas: tuple[str, ...]     # lamina of each segment (the first len(laminas) capsules)
    pad_blocks_m: np.ndarray     # (p, 2, 2) the sole layer's blocks: mid-line ends, centred on the pad body
    pylon_axis_m: np.ndarray     # (2, 2) pylon axis bottom and top; (0, 2) for a wall base


class Assembly:
    """The pymunk space of one foot, built from ``settings`` with the uniform drag
    ``drag_rate_per_s`` [1/s] (the space is new and at rest)."""

    def __init__(self, settings: ModelSettings, drag_rate_per_s: float):
        self.settings = s = settings
        space = pymunk.Space()
        space.iterations = s.iterations
        # segment weights stay real under inertia scaling: s·m · g/s = m·g; the pylon,
        # not scaled, gets the rest of its weight as a ConstantForce
        space.gravity = (0.0, -GRAVITY_M_S2 / s.inertia_scale if s.gravity else 0.0)
        space.damping = math.exp(-drag_rate_per_s)
        space.collision_slop = COLLISION_SLOP_M       # metres (footenv.design.contact)
        space.collision_bias = collision_bias()
        self.space = space
        geo, design = s.geometry, s.design
        self.bodies: list[pymunk.Body] = []
        shell = shell_mass_by_body(list(s.dashpots), s.inertia_scale)   # at the dashpots' bodies, as simulated
        for i, rb in enumerate(geo.bodies):
            if rb.is_base and s.clamped_base:
                body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            else:                                     # the shell's mass at the centre: the moment is the body's
                body = pymunk.Body(rb.mass_kg + shell.get(i, 0.0), rb.moment_kg_m2)
            body.position = tuple(rb.centre_m)
            self.bodies.append(body)
            space.add(body)
        self.base = self.bodies[BASE]
        self.base_centre0 = np.array(self.base.position)     # the pose of place(), for a clamped pylon
        self.ankle_world0 = (np.array(design.base.ankle_m) if design.base.kind == "pylon"
                             else np.array(geo.segments[0].a))
        self._add_capsules()
        self.pivots, self.springs = [], []
        for j, damping in zip(geo.joints, s.joint_damping_Nms_per_rad):
            a, b = self.bodies[j.parent], self.bodies[j.child]
            pivot = pymunk.PivotJoint(a, b, tuple(j.anchor_m))
            pivot.collide_bodies = False
            rest = a.angle - b.angle   # undeformed relative angle, as pymunk defines it
            spring = pymunk.DampedRotarySpring(a, b, rest, j.stiffness_Nm_per_rad, float(damping))
            self.pivots.append(pivot)
            self.springs.append(spring)
            space.add(pivot, spring)
        self.sliders = ([] if s.joint_friction_Nm is None
                        else add_joint_friction(space, self.springs, s.joint_friction_Nm))
        self._add_sole_layer()
        self._add_mounts()
        self.solver_state = SolverState(space, self.pivots, self.bodies + self.pad_bodies,
                                        self.sliders + self.mount_gears, self.mount_grooves)
        self.rest_angles = np.array([sp.rest_angle for sp in self.springs])
        self.stiffness = np.array([j.stiffness_Nm_per_rad for j in geo.joints])
        self._add_servo()
        if s.pivot_correction_s is not None:
            self._order_for_pivot_correction()
        self.forces: dict[str, ConstantForce] = {}     # held by the model itself
        if (s.gravity and s.inertia_scale != 1.0 and design.base.kind == "pylon"
                and self.base.body_type == pymunk.Body.DYNAMIC):
            # at the centre: no torque
            self.forces["__pylon_weight"] = ConstantForce(
                space, self.base, (0.0, 0.0),
                (0.0, -design.base.mass_kg * GRAVITY_M_S2 * (1.0 - 1.0 / s.inertia_scale)))
        self.ground_shape = None
        if s.ground:
            h, thick = s.ground_height_m, GROUND_HALF_THICKNESS_M
            self.ground_shape = pymunk.Segment(space.static_body, (-5.0, h - thick), (5.0, h - thick), thick)
            self.ground_shape.friction = 1.0  # pymunk multiplies the two frictions
            self.ground_shape.collision_type = GROUND
            self.ground_shape.filter = pymunk.ShapeFilter(categories=CAT_GROUND)
            space.add(self.ground_shape)
        self.contacts = ContactReader(design.lamina_contact, design.lamina_friction)
        self.contacts.attach(space)
        self.markers_local = {name: (self.bodies[m.body], self.bodies[m.body].world_to_local(tuple(m.position_m)))
                              for name, m in geo.markers.items()}
        if design.base.kind == "pylon":
            self.ankle_local = self.base.world_to_local(design.base.ankle_m)
            self.load_local = self.base.world_to_local(design.base.load_point_m)
        else:
            self.ankle_local = self.base.world_to_local(tuple(geo.segments[0].a))
            self.load_local = self.ankle_local
        self.pylon_load = ConstantForce(space, self.base, self.load_local)
        self.dynamic = [(b, b.mass) for b in self.bodies + self.pad_bodies if b.body_type == pymunk.Body.DYNAMIC]
        self.dynamic_mass_kg = sum(m for _, m in self.dynamic)   # as simulated

    def _order_for_pivot_correction(self) -> None:
        """The pivot correction (:mod:`footenv.chain.configurations`). Chipmunk solves the
        constraints in the order they were added, every iteration: the shell's dashpots go first,
        the pivots last, each closing a gap with the time constant τ (Chipmunk's error bias, the
        share of a gap left after 1 s, is e^(−1/τ))."""
        space, moved = self.space, {id(c) for c in (*self.dashpots, *self.pivots)}
        everything = list(space.constraints)
        rest = [c for c in everything if id(c) not in moved]
        # all out, then all in: Chipmunk fills a removed constraint's place with its last one,
        # so only an empty space takes them in the order given (the order pymunk pickles)
        space.remove(*everything)
        for pivot in self.pivots:
            pivot.error_bias = math.exp(-1.0 / self.settings.pivot_correction_s)
        space.add(*self.dashpots, *rest, *self.pivots)

    def _add_capsules(self) -> None:
        s = self.settings
        self.shapes: dict[str, pymunk.Segment] = {}
        lamina_bits = {lam.name: CAT_LAMINA0 << i for i, lam in enumerate(s.design.laminas)}
        all_laminas = sum(lamina_bits.values())
        for seg in s.geometry.segments:
            body = self.bodies[seg.body]
            c = np.array(body.position)
            shape = pymunk.Segment(body, tuple(seg.a - c), tuple(seg.b - c), seg.thickness_m / 2)
            shape.friction = s.ground_friction
            shape.elasticity = 0.0
            shape.collision_type = FOOT
            mask = CAT_GROUND | CAT_PLATE
            if s.design.lamina_contact:
                mask |= all_laminas & ~lamina_bits[seg.lamina]
            shape.filter = pymunk.ShapeFilter(categories=lamina_bits[seg.lamina], mask=mask)
            self.shapes[seg.name] = shape
            self.space.add(shape)

    def _add_sole_layer(self) -> None:
        """The pads of the sole layer (:mod:`footenv.chain.sole`): bodies, capsules and springs,
        at the reference configuration (every body at angle 0, as built)."""
        s = self.settings
        self.pad_bodies: list[pymunk.Body] = []
        self.pad_frames = []     # (segment body, pad centre in that body's frame)
        for pad in s.pads:
            body = self.bodies[pad.body]
            pad_body = pymunk.Body(pad.mass_kg * s.inertia_scale, pad.moment_kg_m2 * s.inertia_scale)
            pad_body.position = pad.centre_m
            c = np.array(pad.centre_m)
            a, b = (np.array(p) - c for p in pad.capsule_m)
            shape = pymunk.Segment(pad_body, tuple(a), tuple(b), pad.radius_m)
            shape.friction = s.ground_friction
            shape.elasticity = 0.0
            shape.collision_type = FOOT
            shape.filter = pymunk.ShapeFilter(categories=CAT_SOLE, mask=CAT_GROUND | CAT_PLATE)
            springs = []
            cb = np.array(body.position)
            for sp in pad.springs:
                springs.append(pymunk.DampedSpring(body, pad_body, tuple(np.array(sp.anchor_body_m) - cb),
                                                   tuple(np.array(sp.anchor_pad_m) - c), sp.rest_length_m,
                                                   sp.stiffness_N_per_m, sp.damping_Ns_per_m))
            self.space.add(pad_body, shape, *springs)
            self.shapes["sole:" + pad.segment] = shape
            self.pad_bodies.append(pad_body)
            self.pad_frames.append((body, body.world_to_local(pad.centre_m)))

    def _add_mounts(self) -> None:
        """The mounts of a mount layer (:mod:`footenv.chain.mounts`): each mounted segment's capsule
        moves onto a body of its own, which a groove joint (along the normal) and a gear joint
        (ratio 1) keep sliding along the segment's normal, on a damped spring; at the reference
        configuration, where the capsule was. Its bodies join the pads' (posed, in the momentum)."""
        s = self.settings
        self.mount_grooves, self.mount_gears = [], []     # their warm starts: SolverState
        for mount in s.mounts:
            body = self.bodies[mount.body]
            old = self.shapes[mount.segment]
            c, n = np.array(mount.centre_m), np.array(mount.normal)
            cb = np.array(body.position)
            mount_body = pymunk.Body(mount.mass_kg * s.inertia_scale, mount.moment_kg_m2 * s.inertia_scale)
            mount_body.position = tuple(c)
            shape = pymunk.Segment(mount_body, tuple(np.array(body.local_to_world(old.a)) - c),
                                   tuple(np.array(body.local_to_world(old.b)) - c), old.radius)
            shape.friction, shape.elasticity = old.friction, old.elasticity
            shape.collision_type, shape.filter = old.collision_type, old.filter
            travel = 2.0 * s.sole_layer.thickness_m     # the groove: far beyond the spring's compression
            groove = pymunk.GrooveJoint(body, mount_body, tuple(c - cb - travel * n), tuple(c - cb + travel * n),
                                        (0.0, 0.0))
            gear = pymunk.GearJoint(body, mount_body, 0.0, 1.0)
            spring = pymunk.DampedSpring(body, mount_body, tuple(c - cb - s.sole_layer.thickness_m * n), (0.0, 0.0),
                                         s.sole_layer.thickness_m, mount.stiffness_N_per_m, mount.damping_Ns_per_m)
            for joint in (groove, gear, spring):
                joint.collide_bodies = False
            self.space.remove(old)
            self.space.add(mount_body, shape, groove, gear, spring)
            self.mount_grooves.append(groove)
            self.mount_gears.append(gear)
            self.shapes[mount.segment] = shape        # same name and place in the outline as before
            self.pad_bodies.append(mount_body)
            self.pad_frames.append((body, body.world_to_local(tuple(c))))
        self.dashpots = []
        for d in s.dashpots:                          # the foot shell's (footenv.chain.mounts.Dashpot)
            body = self.bodies[d.body]
            length = float(np.hypot(*(np.array(d.base_anchor_m) - np.array(d.anchor_m))))
            dashpot = pymunk.DampedSpring(self.base, body, self.base.world_to_local(d.base_anchor_m),
                                          body.world_to_local(d.anchor_m), length, 0.0, d.damping_Ns_per_m)
            self.space.add(dashpot)
            self.dashpots.append(dashpot)

    def _add_servo(self) -> None:
        # A stiff, critically damped rotary spring to a kinematic reference body:
        # its signed impulse is the servo moment (pymunk reports a gear joint's
        # impulse without sign). Its natural frequency is SERVO_OMEGA_RAD_S
        # (4.6 kHz) whatever the preset, so presets and steps model the same
        # servo, unless the physics step needs it lower (ω·dt <= 0.6, well
        # inside the explicit-spring limit 2); the angle lags by
        # moment / stiffness (about 6e-6 rad at 16 N·m).
        s = self.settings
        self.servo_body = self.servo = None
        if s.pylon_mode != "servo":
            return
        self.servo_body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.servo_body.position = self.base.position
        inertia = s.geometry.bodies[BASE].moment_kg_m2
        omega = min(SERVO_OMEGA_RAD_S, SERVO_STEP_NUMBER / s.physics_step_s)
        self.servo_stiffness_Nm_per_rad = inertia * omega**2
        self.servo = pymunk.DampedRotarySpring(self.servo_body, self.base, 0.0,
                                               self.servo_stiffness_Nm_per_rad, 2.0 * inertia * omega)
        self.space.add(self.servo_body, self.servo)

    # ---------------------------------------------------------------- pose
    def pose(self, angle: float, clearance_m: float) -> None:
        """The undeformed foot at rest, rotated by ``angle`` about the ankle, its lowest sole
        point ``clearance_m`` above the ground line."""
        s = self.settings
        ankle = np.array(s.design.base.ankle_m)
        c, sn = math.cos(angle), math.sin(angle)
        rot = np.array([[c, -sn], [sn, c]])
        lowest = math.inf
        for seg in s.geometry.segments:
            for node in (seg.a, seg.b):
                y = (ankle + rot @ (node - ankle))[1] - seg.thickness_m / 2
                lowest = min(lowest, y)
        for pad in s.pads:
            for p in pad.capsule_m:
                lowest = min(lowest, (ankle + rot @ (np.array(p) - ankle))[1] - pad.radius_m)
        shift = np.array([0.0, s.ground_height_m + clearance_m - lowest])
        for rb, body in zip(s.geometry.bodies, self.bodies):
            body.angle = angle
            body.position = tuple(ankle + rot @ (rb.centre_m - ankle) + shift)
            body.velocity = (0.0, 0.0)
            body.angular_velocity = 0.0
        for pad_body, (body, local) in zip(self.pad_bodies, self.pad_frames):
            # where its segment's body carries it, at rest, uncompressed
            pad_body.angle = body.angle
            pad_body.position = body.local_to_world(local)
            pad_body.velocity = body.velocity_at_world_point(pad_body.position)
            pad_body.angular_velocity = body.angular_velocity
        if self.servo_body is not None:
            self.servo_body.angle = angle
            self.servo_body.angular_velocity = 0.0
        self.base_centre0 = np.array(s.geometry.bodies[BASE].centre_m) + shift
        self.ankle_world0 = ankle + shift
        for body in self.bodies + self.pad_bodies:
            self.space.reindex_shapes_for_body(body)

    def drive_clamped(self, angle: float, rate: float, pose: bool = True) -> None:
        """Velocity (and, with ``pose``, the pose) of a kinematic pylon rotating about
        the ankle point at ``rate`` through ``angle``."""
        base = self.base
        ankle = self.ankle_world0
        c, s = math.cos(angle), math.sin(angle)
        r = self.base_centre0 - ankle
        rx, ry = c * r[0] - s * r[1], s * r[0] + c * r[1]
        if pose:
            base.angle = angle
            base.position = (ankle[0] + rx, ankle[1] + ry)
        base.angular_velocity = rate
        base.velocity = (-rate * ry, rate * rx)

    # ------------------------------------------------------------ readouts
    def marker(self, name: str) -> tuple[float, float]:
        """World position [m] of a design marker."""
        if name not in self.markers_local:
            raise ValueError(f"marker = {name!r}: unknown; allowed: {', '.join(self.markers_local)}")
        body, local = self.markers_local[name]
        p = body.local_to_world(local)
        return (p.x, p.y)

    def marker_distances(self) -> dict[str, float]:
        """Distances [m] of FootBack, FootMid and FootFront to TibiaUpFront (none without it)."""
        if "TibiaUpFront" not in self.markers_local:
            return {}
        ref = self.marker("TibiaUpFront")
        out = {}
        for key, name in (("back", "FootBack"), ("mid", "FootMid"), ("front", "FootFront")):
            p = self.marker(name)
            out[key] = math.hypot(p[0] - ref[0], p[1] - ref[1])
        return out

    def ankle(self) -> tuple[float, float]:
        """World position [m] of the ankle point (the proximal node for a wall base)."""
        p = self.base.local_to_world(self.ankle_local)
        return (p.x, p.y)

    def capsules(self, names) -> np.ndarray:
        """World end centres [m] of the contact capsules called ``names``, shape (n, 2, 2)."""
        out = np.empty((len(names), 2, 2))
        for i, name in enumerate(names):
            shape = self.shapes[name]
            a, b = shape.body.local_to_world(shape.a), shape.body.local_to_world(shape.b)
            out[i] = ((a.x, a.y), (b.x, b.y))
        return out

    def outline(self) -> Outline:
        """The contact capsules, the sole layer's blocks and the pylon axis, now."""
        s = self.settings
        names = tuple(self.shapes)
        blocks = np.empty((len(s.pads), 2, 2))
        for i, (pad, body) in enumerate(zip(s.pads, self.pad_bodies)):
            shape = self.shapes["sole:" + pad.segment]
            mid = (shape.a + shape.b) / 2                 # the contact capsule lies below the block's centre
            pa, pb = body.local_to_world(shape.a - mid), body.local_to_world(shape.b - mid)
            blocks[i] = ((pa.x, pa.y), (pb.x, pb.y))
        axis = np.empty((0, 2))
        if s.design.base.kind == "pylon":
            c0 = s.geometry.bodies[BASE].centre_m
            axis = np.array([tuple(self.base.local_to_world((p[0] - c0[0], p[1] - c0[1])))
                             for p in (s.design.base.axis_bottom_m, s.design.base.axis_top_m)])
        return Outline(names, self.capsules(names), np.array([self.shapes[n].radius for n in names]),
                       tuple(seg.lamina for seg in s.geometry.segments), blocks, axis)

    def local(self, on: str, point_m) -> tuple[float, float]:
        """Coordinates [m] in body ``on``'s frame of the design point ``point_m`` (bodies are built at angle 0)."""
        geo = self.settings.geometry
        rb = geo.bodies[geo.body_of(on)]
        return (point_m[0] - rb.centre_m[0], point_m[1] - rb.centre_m[1])

    def to_world(self, on: str, point_m) -> tuple[float, float]:
        """World position [m] now of the material point of body ``on`` (a segment name or "base")
        that is at ``point_m`` in the undeformed design."""
        p = self.bodies[self.settings.geometry.body_of(on)].local_to_world(self.local(on, point_m))
        return (p.x, p.y)

    def to_design(self, on: str, world_m) -> tuple[float, float]:
        """Where the world point ``world_m`` [m] is in the undeformed design, in the frame of body
        ``on`` as it is now (the inverse of :meth:`to_world`)."""
        geo = self.settings.geometry
        p = self.bodies[geo.body_of(on)].world_to_local(tuple(world_m))
        c = geo.bodies[geo.body_of(on)].centre_m
        return (p.x + c[0], p.y + c[1])

    def segment_endpoints(self) -> np.ndarray:
        """World positions [m] of every segment's proximal and distal node, shape (n, 2, 2)."""
        return self.capsules([seg.name for seg in self.settings.geometry.segments])

    def joint_angles(self) -> np.ndarray:
        """Deformation of every joint [rad]: child rotation minus parent rotation."""
        rel = np.array([sp.a.angle - sp.b.angle for sp in self.springs])
        return -(rel - self.rest_angles)

    def spring_energy(self) -> float:
        """Potential energy stored in the joint springs [J]."""
        q = self.joint_angles()
        return float(0.5 * np.sum(self.stiffness * q * q))

    def kinetic_energy(self) -> float:
        """Kinetic energy of the dynamic bodies [J]: the sum of ½·m·v² + ½·I·ω² over
        the bodies as simulated (with ``inertia_scale``, the scaled masses and moments).

        pymunk's ``Body.kinetic_energy`` is m·v² + I·ω² (no halves), so it is not used.
        """
        total = 0.0
        for b in self.bodies + self.pad_bodies:
            if b.body_type == pymunk.Body.DYNAMIC:
                vx, vy = b.velocity
                total += 0.5 * b.mass * (vx * vx + vy * vy) + 0.5 * b.moment * b.angular_velocity**2
        return float(total)

    def largest_speed(self) -> float:
        """The largest speed [m/s] of a dynamic body."""
        return max(b.velocity.length for b in self.bodies + self.pad_bodies
                   if b.body_type == pymunk.Body.DYNAMIC)

    def total_mass_kg(self) -> float:
        """Real mass of every dynamic body (the foot with its pads or mounts and the shell's
        mass at its dashpots, and the pylon unless clamped) [kg], without inertia scaling."""
        s = self.settings
        total = 0.0
        for rb, body in zip(s.geometry.bodies, self.bodies):
            if body.body_type == pymunk.Body.DYNAMIC:
                pylon = s.design.base.mass_kg if rb.is_base and s.design.base.kind == "pylon" else 0.0
                total += (rb.mass_kg - pylon) / s.inertia_scale + pylon
        total += (sum(pad.mass_kg for pad in s.pads) + sum(mount.mass_kg for mount in s.mounts)
                  + sum(d.mass_kg for d in s.dashpots))
        return float(total)

    def joint_separation_max_m(self) -> float:
        """Largest distance between the two anchors of any pivot joint [m]."""
        gaps = [(p.a.local_to_world(p.anchor_a) - p.b.local_to_world(p.anchor_b)).length for p in self.pivots]
        return float(max(gaps)) if gaps else 0.0

    def divergence(self) -> str | None:
        """What is wrong with the state (non-finite, out of the 10 m box, joints apart), or None."""
        for i, body in enumerate(self.bodies + self.pad_bodies):
            x, y = body.position
            vx, vy = body.velocity
            if not all(map(math.isfinite, (x, y, vx, vy, body.angle, body.angular_velocity))):
                return f"body {i} has a non-finite state"
            if abs(x) > 10.0 or abs(y) > 10.0:
                return f"body {i} left the 10 m box at ({x:.3g}, {y:.3g}) m"
        tol = self.settings.divergence_tolerance_m
        for joint, pivot in zip(self.settings.geometry.joints, self.pivots):
            pa = pivot.a.local_to_world(pivot.anchor_a)
            pb = pivot.b.local_to_world(pivot.anchor_b)
            gap = math.hypot(pa.x - pb.x, pa.y - pb.y)
            if gap > tol:
                return (f"joint {joint.name} drifted {gap * 1e3:.3f} mm apart "
                        f"(tolerance {tol * 1e3:.3f} mm); try a smaller physics_step_s or more iterations")
        return None
