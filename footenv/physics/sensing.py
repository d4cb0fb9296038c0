"""What the model measures: contact impulses read in Chipmunk's callbacks, the momentum-balance GRF,
and the :class:`Sensors` a step returns.

Reading a contact costs a Python callback per substep, which dominates the cost of a substep, so
:class:`ContactReader` switches its callbacks on only for the substeps that are sampled and sums
their impulses into :class:`ContactTotals`. Where the ground is the only thing the foot pushes on
through a force, the GRF over a step is instead the change of the bodies' momentum minus gravity
and the held loads (:func:`momentum`, :func:`external_force`): exact, every substep counted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pymunk

# A momentum-balance GRF below this fraction of the loads and weight, with no contact on the
# sampled substeps, is read as no force (see Sensors)
BALANCE_FLOOR = 1e-6
# pymunk reports an arbiter's impulse as applied to its first shape (the ground or the plate);
# the reaction on the foot is the opposite.
IMPULSE_SIGN = -1.0

# collision types and categories
GROUND, FOOT, PLATE = 1, 2, 3
CAT_GROUND, CAT_PLATE = 0x1, 0x2
CAT_SOLE = 0x4     # the sole layer's pads
CAT_LAMINA0 = 0x8  # lamina i uses bit 3 + i


@dataclass
class Sensors:
    """What the model measures, in SI units, at the end of the last :meth:`FootModel.step`.

    Forces and the COP are averages over that step, from the contact impulses
    read on the model's ``contact_samples`` substeps (the last substep always);
    ``in_contact`` and ``lamina_contact`` say whether a contact was seen on those.
    Where the ground is the only thing the foot and pylon push on through a force
    (a servo or free pylon, no plate, no drag), the GRF is instead the exact mean
    over the step from the momentum balance: the change of the bodies' momentum
    minus gravity and the held loads, every substep counted at no extra cost. It
    equals the mean of every substep's contact impulses (tested), which the
    samples only estimate: a sole layer's pads ring against the ground at a few
    hundred hertz, which sampled readings alias into the gait band. It agrees with
    the mean of every substep's contact impulses to ``IMPULSE_READING_BOUND`` (1e-6) of
    the force in every step (measured on the shipped stance at every preset, both
    configurations, 10 ms and 1 ms steps: at most 6e-8): an arbiter that touches again
    after a gap starts its substep with the old accumulated impulses Chipmunk keeps in
    its cache and does not apply, and the reading takes them off (:class:`ContactReader`);
    ``tests/test_contact_readings.py`` measures it. Its own error is the held loads'
    drift within the step, about 1e-7 of a load; with no contact on the samples, a
    reading below ``BALANCE_FLOOR`` (1e-6) of the loads and weight is 0 (a free
    pylon tumbling in the air can read a few mN). ``in_contact``, the COP and the
    pylon moment still come from the samples, so in a step whose only contact fell
    between samples the GRF is non-zero with ``in_contact`` False.
    ``pylon_moment_Nm`` is the servo's torque on the pylon (counter-clockwise
    positive), 0 without a servo (``clamped`` and ``free`` pylons).

    ``extra`` is deprecated and left empty by the model: :meth:`FootModel.settle`
    returns a :class:`~footenv.physics.settle.SettleResult` with what it used to put there.
    """

    time_s: float
    grf_vertical_N: float        # ground on foot, +y
    grf_horizontal_N: float      # ground on foot, +x (anterior)
    cop_x_m: float | None        # None when the foot does not touch the ground
    in_contact: bool
    pylon_angle_rad: float
    pylon_angular_rate_rad_s: float
    pylon_moment_Nm: float       # moment the angle servo applied to the pylon (0 unless "servo")
    ankle_m: tuple[float, float]
    markers_m: dict[str, tuple[float, float]]
    deflection_m: dict[str, float]   # back, mid, front: distance to TibiaUpFront minus unloaded
    joint_angles_rad: np.ndarray     # deformation of every joint, geometry.joints order
    spring_energy_J: float
    plate_force_N: float = 0.0       # plate on foot along the plate normal, > 0 pressing (bench tests)
    plate_cop_m: tuple[float, float] | None = None  # centre of pressure on the plate; None without contact
    lamina_contact: bool = False
    extra: dict = field(default_factory=dict)


@dataclass
class ContactTotals:
    """Sums over one step's sampled substeps, as pymunk reports them (on the ground or the plate)."""

    ground: np.ndarray = field(default_factory=lambda: np.zeros(3))  # J_x, J_y [N·s], Σ x·J_y [N·s·m]
    plate: np.ndarray = field(default_factory=lambda: np.zeros(3))   # J_x, J_y [N·s], Σ t·J_n [N·s·m]
    lamina: int = 0                  # keel-heel contacts seen
    servo: float = 0.0               # the servo's angular impulse [N·m·s]
    dt: float = 0.0                  # the step's duration [s]
    contact_dt: float = 0.0          # time the sampled substeps stand for [s]
    ground_step_impulse: np.ndarray | None = None   # from the momentum balance [N·s], where it holds
    ground_floor_N: float = 0.0      # the balance's reading below this is no force


class ContactReader:
    """Collision callbacks that add contact impulses to ``totals``, switched on only when read.

    ``last`` is the totals of the last completed step; ``plate_normal`` the plate's unit normal
    (the plate's COP is a tangent coordinate); ``lamina_friction`` the keel-heel friction.
    """

    def __init__(self, lamina_contact: bool, lamina_friction: float):
        self.lamina_friction = lamina_friction
        self.handlers = [(GROUND, FOOT, self._on_ground), (PLATE, FOOT, self._on_plate)]
        if lamina_contact:
            self.handlers.append((FOOT, FOOT, self._on_lamina))
        self.plate_normal = None
        self.reading = False
        self.space = None
        self.last = self.totals = ContactTotals()
        self._stale: dict = {}

    def attach(self, space: pymunk.Space) -> None:
        """Register the callbacks on ``space`` (reading on)."""
        self.space, self.reading = space, False
        if len(self.handlers) > 2:
            space.on_collision(FOOT, FOOT, pre_solve=self._lamina_contact_friction)
        self.read(True)

    def read(self, on: bool) -> None:
        """Switch the contact-reading callbacks on or off (off costs nothing per substep)."""
        self._stale.clear()      # a begin's stale impulse belongs to its own substep's post-solve
        if on == self.reading:
            return
        for a, b, func in self.handlers:
            begin = self._on_begin if on and func != self._on_lamina else pymunk.empty_callback
            self.space.on_collision(a, b, begin=begin, post_solve=func if on else pymunk.empty_callback)
        self.reading = on

    def _on_begin(self, arbiter, space, data):
        # An arbiter that touches again after a gap (Chipmunk keeps it cached for a few substeps)
        # starts its substep with the contacts' old accumulated impulses, which Chipmunk does not
        # apply (no warm start on a first contact) but which its post-solve total includes: keep
        # them here, and the post-solve reading of this substep takes them off.
        j = arbiter.total_impulse
        if j.x or j.y:
            a, b = arbiter.shapes
            self._stale[(id(a), id(b))] = (j.x, j.y)

    def _applied(self, arbiter):
        """The impulse the arbiter applied in this substep (post-solve), its stale start taken off."""
        j = arbiter.total_impulse
        if self._stale:
            a, b = arbiter.shapes
            stale = self._stale.pop((id(a), id(b)), None)
            if stale is not None:
                return j.x - stale[0], j.y - stale[1]
        return j.x, j.y

    def restart(self) -> None:
        """No reading from before now (the foot was placed)."""
        self.last = self.totals = ContactTotals()

    def _on_ground(self, arbiter, space, data):
        jx, jy = self._applied(arbiter)
        pts = arbiter.contact_point_set.points
        if pts:
            x = sum(p.point_a.x + p.point_b.x for p in pts) / (2 * len(pts))
        else:
            x = 0.0
        acc = self.totals.ground
        acc[0] += jx
        acc[1] += jy
        acc[2] += x * jy

    def _on_plate(self, arbiter, space, data):
        jx, jy = self._applied(arbiter)
        acc = self.totals.plate
        acc[0] += jx
        acc[1] += jy
        pts = arbiter.contact_point_set.points
        if pts:
            n = self.plate_normal
            x = sum(p.point_a.x + p.point_b.x for p in pts) / (2 * len(pts))
            y = sum(p.point_a.y + p.point_b.y for p in pts) / (2 * len(pts))
            # tangent coordinate t = (-n_y, n_x)·point, weighted by the normal impulse
            acc[2] += (-n[1] * x + n[0] * y) * (jx * n[0] + jy * n[1])

    def _lamina_contact_friction(self, arbiter, space, data):
        # pymunk multiplies the shapes' frictions (ground_friction² here): set the design's
        arbiter.friction = self.lamina_friction

    def _on_lamina(self, arbiter, space, data):
        self.totals.lamina += 1


@dataclass(frozen=True)
class ContactForces:
    """Mean contact forces over a step [N, m], on the foot."""

    grf_vertical_N: float
    grf_horizontal_N: float
    cop_x_m: float | None
    in_contact: bool
    pylon_moment_Nm: float
    plate_force_N: float
    plate_cop_m: tuple[float, float] | None
    lamina_contact: bool


def contact_forces(acc: ContactTotals, plate=None) -> ContactForces:
    """The mean forces of a step from its totals; ``plate`` a :class:`~footenv.physics.plate.Plate` or None."""
    duration = max(acc.dt, 1e-300)
    contact_duration = max(acc.contact_dt, 1e-300)
    g = acc.ground
    fy, fx = g[1] / contact_duration, g[0] / contact_duration
    in_contact = abs(g[1]) > 0.0
    if acc.ground_step_impulse is not None:     # the exact mean over the step (momentum balance)
        fx, fy = acc.ground_step_impulse / duration / IMPULSE_SIGN
        if not in_contact and math.hypot(fx, fy) <= acc.ground_floor_N:
            fx = fy = 0.0        # no contact seen and no force above the balance's error
    cop = float(g[2] / g[1]) if in_contact else None
    plate_force, plate_cop = (0.0, None) if plate is None else plate.reading(acc.plate, contact_duration)
    return ContactForces(
        grf_vertical_N=float(fy * IMPULSE_SIGN) + 0.0,     # + 0.0: no -0.0
        grf_horizontal_N=float(fx * IMPULSE_SIGN) + 0.0,
        cop_x_m=cop, in_contact=in_contact,
        pylon_moment_Nm=float(acc.servo / contact_duration),
        plate_force_N=plate_force * IMPULSE_SIGN, plate_cop_m=plate_cop,
        lamina_contact=acc.lamina > 0)


# The worst step of the contact-impulse readings (``in_contact``, the COP, the pylon moment, the
# plate force) against the momentum balance, as a share of the force, at any step length (Sensors).
IMPULSE_READING_BOUND = 1e-6


# ------------------------------------------------------------ momentum balance
def momentum(dynamic: list[tuple[pymunk.Body, float]]) -> np.ndarray:
    """Linear momentum [N·s] of ``dynamic`` bodies, given with their masses as simulated."""
    px = py = 0.0
    for b, m in dynamic:
        v = b.velocity
        px += m * v.x
        py += m * v.y
    return np.array([px, py])


def external_force(gravity, total_mass_kg: float, forces) -> np.ndarray:
    """The forces other than contacts on the dynamic bodies over the step just taken
    [N, mean]: gravity as simulated and the held loads (:class:`~footenv.physics.loads.ConstantForce`),
    each the mean of its spring's force at the start and at the end of the step, which
    follows the small drift of a load spring as its point moves."""
    f = np.array(gravity) * total_mass_kg
    for force in forces:
        if force._added:
            end = force.spring_force()
            f[0] += 0.5 * (force.force[0] * force._gain + end[0])
            f[1] += 0.5 * (force.force[1] * force._gain + end[1])
    return f


def balance_floor(external: np.ndarray, forces) -> float:
    """The momentum balance's reading below which it is no force [N]. The balance's own error is
    the load springs' drift within the step (about 1e-7 of a load in free flight), far below it."""
    return BALANCE_FLOOR * (float(np.hypot(*external)) + sum(math.hypot(*force.force) for force in forces))
