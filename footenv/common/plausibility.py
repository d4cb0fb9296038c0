"""Plausibility checks: inputs that are valid numbers but most likely a mistake.

The validation in :mod:`footenv.common.validation`, :mod:`footenv.design` and
:mod:`footenv.stance` refuses what is not a number or outside what the format
allows. The checks here catch inputs that pass those rules yet would give a
wrong or endless run without a word: a unit mistake, broken geometry, a
physically absurd value. They are plausibility checks, not laws: each limit
below is chosen for a passive carbon-fibre foot and a walking stance, and says
so in its message.

Refused (``ValueError``), because no run of the model on them can be valid:

* a stance whose COP never exceeds 1 % of the foot length: a 0–1 fraction
  given in the percent column (``cop_percent_foot``);
* a stance shorter than 0.2 s or longer than 5 s (walking stance lasts about
  0.5–1.5 s); above 100 s the message says the time column looks like
  milliseconds;
* a design whose lamina mid-line crosses itself or doubles back (a turn of more
  than 135° between consecutive polyline edges);
* an ankle or load point farther than ``PYLON_POINT_DISTANCE_M`` (5 cm) from
  the pylon axis segment;
* a sole segment listed twice;
* a Young's modulus below 0.1 GPa or above 10 TPa, a body weight above 30 kN
  or below 10 N (a 1 kg subject);
* a lamina thickness scale outside ``THICKNESS_SCALE_RANGE`` (0.25-4): the
  lumped chain is slender-beam theory, and at 4 times the shipped thickness the
  heel is already about 1/7 of its length thick (2.4 cm on 18 cm) and the keel's
  thickest section about half its tightest bend radius; below a quarter the
  laminas are thinner than one carbon ply stack of a commercial foot (< 1 mm).

Warned (:class:`ImplausibleInputWarning`), because the model runs but the
value is far from any carbon-fibre foot: a Young's modulus outside
1 GPa–1 TPa (carbon-fibre laminates are 20–150 GPa), a body weight above
3,000 N (about 300 kg) or below 200 N (a 20 kg subject: the number is most
likely a mass in kilograms, and the message says what it is in newtons), a
lamina cut into fewer segments than the thesis' stiffness law needs to
converge (:func:`check_segment_convergence`).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

STANCE_DURATION_RANGE_S = (0.08, 5.0)   # a sprint's contact (0.08-0.2 s) to a slow walk's
STANCE_MS_HINT_S = 100.0
COP_PERCENT_FLOOR = 1.0
STANCE_PEAK_FLOOR_BW = 0.1      # a walking stance peaks near 1 BW; below 0.1 BW it never loads the foot
MAX_TURN_DEG = 135.0
PYLON_POINT_DISTANCE_M = 0.05
YOUNG_MODULUS_WARN_PA = (1e9, 1e12)
YOUNG_MODULUS_REFUSE_PA = (1e8, 1e13)
BODY_WEIGHT_WARN_N = 3000.0
BODY_WEIGHT_REFUSE_N = 30000.0
THICKNESS_SCALE_RANGE = (0.25, 4.0)
BODY_WEIGHT_KG_HINT_N = 200.0      # below: a 20 kg subject, most likely a mass in kg
BODY_WEIGHT_FLOOR_N = 10.0         # below: a 1 kg subject, no foot of this kind
# The thesis law k = c(N)·3·E·J/L (§2.2.2, c(N) = Σi²/N²) is exact for a uniform lamina at any N;
# for a lamina of varying section each joint takes its own J, which is right only where the law
# has converged to the local beam stiffness E·J/l (l = L/N): 3·c(N)/N = (N+1)(2N+1)/(2N²) -> 1.
# Within 20 % of it from N = 8 (the thesis: keel 16, heel 9).
THESIS_LAW_CONVERGENCE = 0.2
GRAVITY_M_S2 = 9.81              # as everywhere in footenv


class ImplausibleInputWarning(UserWarning):
    """A value the model accepts but that is far from any carbon-fibre foot or walking stance."""


def _warn(message: str) -> None:
    warnings.warn(message, ImplausibleInputWarning, stacklevel=3)


# ------------------------------------------------------------------ stance
def check_stance(stance, where: str = "stance") -> None:
    """Refuse a stance with a COP given as a fraction, a vertical GRF that never loads the foot,
    or an implausible duration."""
    cop_percent = 100.0 * np.asarray(stance.cop_fraction)
    if cop_percent.size and float(np.max(cop_percent)) <= COP_PERCENT_FLOOR:
        raise ValueError(
            f"{where}: cop_percent_foot never exceeds {COP_PERCENT_FLOOR:g} % "
            f"(largest {float(np.max(cop_percent)):.3g}): this looks like a 0-1 fraction of the foot "
            "length in the percent column; multiply it by 100 (0 = heel end, 100 = toe end)")
    vertical = np.asarray(stance.grf_vertical_bw)
    if vertical.size and float(np.max(vertical)) < STANCE_PEAK_FLOOR_BW:
        raise ValueError(
            f"{where}: grf_vertical_bw peaks at {float(np.max(vertical)):.3g} BW, below "
            f"{STANCE_PEAK_FLOOR_BW:g} BW: the stance never loads the foot (a walking stance peaks near "
            "1 BW; the column is a fraction of body weight)")
    duration = float(stance.duration_s)
    low, high = STANCE_DURATION_RANGE_S
    if not low <= duration <= high:
        hint = ""
        if duration > STANCE_MS_HINT_S:
            hint = f"; the time column looks like milliseconds (as seconds: {duration / 1e3:.3g} s)"
        raise ValueError(f"{where}: the stance lasts {duration:.6g} s; a stance lasts {low:g}-{high:g} s "
                         f"(a sprint's contact 0.08-0.2 s, a walking stance 0.4-1.5 s; plausibility check){hint}")


CURVE_DEFLECTION_LIMIT_M = 0.2    # a bench-test deflection; a foot 0.2 m deep cannot deflect more


def check_curve_deflection(where: str, deflection_m: float) -> None:
    """Refuse a bench-curve deflection beyond 0.2 m (millimetres written in the metres column)."""
    if abs(deflection_m) > CURVE_DEFLECTION_LIMIT_M:
        raise ValueError(f"{where}: {deflection_m:g} m is beyond {CURVE_DEFLECTION_LIMIT_M:g} m, more than a "
                         "foot deflects; deflections are in metres "
                         f"(read as millimetres it is {deflection_m * 1e-3:g} m)")


# ------------------------------------------------------------------ design
def _segments_cross(p1, p2, q1, q2) -> bool:
    """Whether the closed segments p1-p2 and q1-q2 share a point (touching included)."""
    def orient(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    def on(a, b, c):   # c on segment a-b, given collinear
        return min(a[0], b[0]) <= c[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= c[1] <= max(a[1], b[1])

    d1, d2 = orient(q1, q2, p1), orient(q1, q2, p2)
    d3, d4 = orient(p1, p2, q1), orient(p1, p2, q2)
    if ((d1 > 0) != (d2 > 0)) and d1 != 0 and d2 != 0 and ((d3 > 0) != (d4 > 0)) and d3 != 0 and d4 != 0:
        return True
    return ((d1 == 0 and on(q1, q2, p1)) or (d2 == 0 and on(q1, q2, p2))
            or (d3 == 0 and on(p1, p2, q1)) or (d4 == 0 and on(p1, p2, q2)))


def check_polyline(where: str, points) -> None:
    """Refuse a mid-line that doubles back or crosses itself."""
    p = np.asarray(points, dtype=float)
    edges = np.diff(p, axis=0)
    lengths = np.linalg.norm(edges, axis=1)
    for i in range(len(edges) - 1):
        if lengths[i] == 0 or lengths[i + 1] == 0:
            continue   # repeated points are the design loader's to refuse
        cos = float(np.dot(edges[i], edges[i + 1]) / (lengths[i] * lengths[i + 1]))
        turn = math.degrees(math.acos(max(-1.0, min(1.0, cos))))
        if turn > MAX_TURN_DEG:
            raise ValueError(f"{where}: the mid-line doubles back at point {i + 1} {tuple(p[i + 1])} "
                             f"(turns {turn:.0f}°, more than {MAX_TURN_DEG:g}°)")
    for i in range(len(edges)):
        for j in range(i + 2, len(edges)):
            if _segments_cross(p[i], p[i + 1], p[j], p[j + 1]):
                raise ValueError(f"{where}: the mid-line crosses itself (edge {i}-{i + 1} meets "
                                 f"edge {j}-{j + 1} of the polyline)")


def _distance_to_segment(q, a, b) -> float:
    q, a, b = (np.asarray(x, dtype=float) for x in (q, a, b))
    ab = b - a
    t = float(np.clip(np.dot(q - a, ab) / np.dot(ab, ab), 0.0, 1.0))
    return float(np.linalg.norm(a + t * ab - q))


DESIGN_BOX_M = 2.0                 # every point of a design within 2 m of its origin (the beam is 1 m long)
LAMINA_THICKNESS_LIMIT_M = 0.5     # the shipped laminas are 2.7-9.7 mm thick, the test beam 100 mm (400 at scale 4)
LAMINA_WIDTH_LIMIT_M = 0.5         # the shipped laminas are 35-66 mm wide, the test beam 100 mm


def check_design_sizes(design, where: str) -> None:
    """Refuse coordinates, thicknesses and widths no foot (nor the test beam) can have:
    millimetres in a metres field, or an overflow, before any geometry is built from them."""
    def refuse(field, value, limit, what):
        raise ValueError(f"{where}: {field} = {value:g} m: {what} {limit:g} m, more than any foot; "
                         "lengths are in metres (not millimetres)")
    for i, lam in enumerate(design.laminas):
        for k, point in enumerate(lam.polyline_m):
            for x in point:
                if abs(x) > DESIGN_BOX_M:
                    refuse(f"laminas[{lam.name}].polyline_m[{k}]", x, DESIGN_BOX_M, "beyond")
        for k, h in enumerate(lam.thickness_m):
            if h > LAMINA_THICKNESS_LIMIT_M:
                refuse(f"laminas[{lam.name}].thickness_m[{k}]", h, LAMINA_THICKNESS_LIMIT_M, "above")
        for k, b in enumerate(lam.width_m):
            if b > LAMINA_WIDTH_LIMIT_M:
                refuse(f"laminas[{lam.name}].width_m[{k}]", b, LAMINA_WIDTH_LIMIT_M, "above")
    if design.base.kind == "pylon":
        for key in ("axis_bottom_m", "axis_top_m"):      # the ankle and load point: near the axis (below)
            for x in getattr(design.base, key):
                if abs(x) > DESIGN_BOX_M:
                    refuse(f"base.{key}", x, DESIGN_BOX_M, "beyond")


def check_design(design, where: str | None = None) -> None:
    """Refuse broken geometry (sizes no foot has, crossing or doubling-back mid-lines, an
    ankle or load point off the pylon, duplicate sole segments); check the modulus."""
    where = where or design.source or f"design {design.name!r}"
    check_design_sizes(design, where)
    for lam in design.laminas:
        check_polyline(f"{where}: laminas[{lam.name}].polyline_m", lam.polyline_m)
    seen = set()
    for name in design.sole_segments:
        if name in seen:
            raise ValueError(f"{where}: sole_segments lists {name!r} twice; each segment once")
        seen.add(name)
    base = design.base
    if base.kind == "pylon":
        for key in ("ankle_m", "load_point_m"):
            point = getattr(base, key)
            distance = _distance_to_segment(point, base.axis_bottom_m, base.axis_top_m)
            if distance > PYLON_POINT_DISTANCE_M:
                raise ValueError(f"{where}: base.{key} = {list(point)} is {distance * 1e3:.0f} mm from the "
                                 f"pylon axis (axis_bottom_m to axis_top_m); it must lie within "
                                 f"{PYLON_POINT_DISTANCE_M * 1e3:.0f} mm of it")
    check_young_modulus(design.material.young_modulus_Pa, f"{where}: material.young_modulus_Pa")
    if design.stiffness_law == "analytic":
        for lam in design.laminas:
            check_segment_convergence(lam, f"{where}: laminas[{lam.name}].segments")


def thesis_law_ratio(n_segments: int) -> float:
    """3·c(N)/N: the thesis law's joint stiffness over the local E·J/l (1 as N grows)."""
    n = int(n_segments)
    return (n + 1) * (2 * n + 1) / (2.0 * n * n)


def thesis_law_min_segments(tolerance: float = THESIS_LAW_CONVERGENCE) -> int:
    """The smallest N at which 3·c(N)/N is within ``tolerance`` of 1 (8 for 20 %)."""
    n = 1
    while thesis_law_ratio(n) - 1.0 > tolerance:
        n += 1
    return n


def check_segment_convergence(lamina, where: str = "segments") -> None:
    """Warn for a lamina of varying width or thickness cut into fewer segments than the
    thesis law needs to converge (see ``THESIS_LAW_CONVERGENCE``)."""
    uniform = len(set(lamina.width_m)) == 1 and len(set(lamina.thickness_m)) == 1
    n, need = lamina.segments, thesis_law_min_segments()
    if uniform or n >= need:
        return
    _warn(f"{where} = {n}: below {need}, where the thesis law c(N)·3·E·J/L converges to the local "
          f"beam stiffness (3·c(N)/N = {thesis_law_ratio(n):.2f} at {n}, within "
          f"{THESIS_LAW_CONVERGENCE:.0%} of 1 from {need}); this lamina's width or thickness varies, "
          f"so its joint stiffnesses are off: use at least {need} segments (the thesis: keel 16, heel 9)")


# ------------------------------------------------------------------ values
def check_young_modulus(young_modulus_Pa: float, where: str = "young_modulus_Pa") -> float:
    """Refuse a modulus outside 0.1 GPa-10 TPa, warn outside 1 GPa-1 TPa; returns it."""
    e = float(young_modulus_Pa)
    low, high = YOUNG_MODULUS_REFUSE_PA
    if not low <= e <= high:
        raise ValueError(f"{where} = {e:g} Pa: outside {low / 1e9:g} GPa-{high / 1e12:g} TPa, where the "
                         "lumped model of a carbon-fibre foot cannot be valid (carbon-fibre laminates: "
                         "20-150 GPa)")
    low, high = YOUNG_MODULUS_WARN_PA
    if not low <= e <= high:
        _warn(f"{where} = {e:g} Pa is outside {low / 1e9:g} GPa-{high / 1e12:g} TPa "
              "(carbon-fibre laminates: 20-150 GPa); check the unit (Pa, not GPa)")
    return e


def check_body_weight(body_weight_N: float, where: str = "body_weight_N") -> float:
    """Refuse a body weight above 30 kN or below 10 N; warn above 3 kN and below
    200 N, where the number is most likely kilograms; returns it."""
    w = float(body_weight_N)
    if w > BODY_WEIGHT_REFUSE_N:
        raise ValueError(f"{where} = {w:g} N: above {BODY_WEIGHT_REFUSE_N:g} N, no foot of this kind "
                         "carries it (the simulation would diverge); give the weight in newtons")
    if w < BODY_WEIGHT_FLOOR_N:
        raise ValueError(f"{where} = {w:g} N: below {BODY_WEIGHT_FLOOR_N:g} N (a "
                         f"{BODY_WEIGHT_FLOOR_N / GRAVITY_M_S2:.0f} kg subject), no stance of this foot "
                         "is that light; give the weight in newtons")
    if w > BODY_WEIGHT_WARN_N:
        _warn(f"{where} = {w:g} N is above {BODY_WEIGHT_WARN_N:g} N (about 300 kg); check the unit (N)")
    elif w < BODY_WEIGHT_KG_HINT_N:
        _warn(f"{where} = {w:g} N is below {BODY_WEIGHT_KG_HINT_N:g} N (a "
              f"{BODY_WEIGHT_KG_HINT_N / GRAVITY_M_S2:.0f} kg subject): {w:g} looks like kilograms: "
              f"{w:g} kg is {w * GRAVITY_M_S2:.0f} N; give the weight in newtons")
    return w


def check_thickness_scale(scale: float, where: str = "thickness_scale") -> float:
    """Refuse a lamina thickness factor outside 0.25-4 (see the module doc); returns it."""
    x = float(scale)
    low, high = THICKNESS_SCALE_RANGE
    if not low <= x <= high:
        raise ValueError(f"{where} = {scale!r}: outside {low:g}-{high:g}, where the slender-beam chain "
                         "of a carbon-fibre foot holds (thickness well below the laminas' length and "
                         "bend radius)")
    return x
