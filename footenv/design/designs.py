"""Foot designs as data: the design file format, its validation and loading.

A design is a JSON file (format ``footenv-design/1``). Lengths are metres,
masses kilograms, stiffness-related values SI. Fields:

``name``, ``description``
    Identification; the description says where the geometry comes from.
``stiffness_law``
    ``"analytic"`` (thesis law, §2.2.2) or ``"fey-miller"``.
``material``
    ``young_modulus_Pa``, ``density_kg_m3``, ``damping_Nms_per_rad`` (joint damping).
``laminas``
    List of laminas, each ``{name, polyline_m, segments, width_m, thickness_m}``.
    ``polyline_m`` is the lamina mid-line, proximal end first (the keel from the
    pylon to the toe, the heel from the junction to the heel). ``width_m`` and
    ``thickness_m`` are a number (uniform) or one value per segment. Segments are
    named ``sr1``, ``sr2``, ... in lamina order (the keel first), as in the thesis.
``rigid_segments``
    Segments joined rigidly to their proximal neighbour (``sr1`` to the base).
    The thesis can be read two ways for the pylon end of the keel
    (:meth:`Design.with_rigid_pylon_segments`): its quasi-static script starts the
    joint stiffnesses at k4, so sr1–sr3 are rigid (the shipped foot), while its
    gait script also defines k2 and k3, so only sr1 is rigid (appendix scripts).
``junction`` (optional)
    ``shared``: pairs ``[keel_segment, heel_segment]`` that lie on top of each
    other (the heel's first segments, in order); ``welds``: pairs merged into one
    rigid body; ``merge_weld_stiffness``: add the welded heel segment's joint
    stiffness to the keel joint it is welded next to (appendix scripts:
    ``k12 = k(12) + k(17)``); ``clearance_m``: gap between the two laminas'
    surfaces in the shared part.
``sole_segments``
    The ground-facing segments, heel to toe.
``base``
    ``{"kind": "wall"}`` (a clamp at the first node) or ``{"kind": "pylon",
    axis_bottom_m, axis_top_m, mass_kg, ankle_m, load_point_m}``.
``markers``
    ``{name: {"on": "base", "position_m": [x, y]}}`` or
    ``{name: {"on": lamina_name, "arc_fraction": f}}`` (0 = proximal end, 1 = distal).
``lamina_contact``
    Whether different laminas collide with each other (default false: the
    thesis' Single model has no keel–heel contact; see :mod:`footenv.design.contact`).
``lamina_friction``
    Friction coefficient of a keel–heel contact (default 0.3, see
    :mod:`footenv.design.contact`); used only with ``lamina_contact``.
"""

from __future__ import annotations

import copy
import json
import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from ..common import validation as v
from ..common.validation import read_text_file
from .contact import LAMINA_FRICTION_DEFAULT
from ..common.cost import describe_wall_time, wall_time_estimate_s
from ..common.plausibility import check_design, check_thickness_scale
from .stiffness import LAWS

FORMAT = "footenv-design/1"

# The physics step shrinks with the segment length: the Vari-Flex cut into 120 + 80 segments
# has a step of 22 ns (measured, tests/test_faults.py), just above the 10 ns floor of
# footenv.physics.budget, below which a model is refused after building it. A lamina of
# more segments is refused before any work, with the step and wall time it would cost.
MAX_SEGMENTS_PER_LAMINA = 200
_STEP_AT_SEGMENTS = (200, 22e-9)      # (segments, physics step [s]) measured on the Vari-Flex


def check_segment_count(where: str, n) -> int:
    """A lamina's segment count: a whole number in 1..MAX_SEGMENTS_PER_LAMINA.

    Above the cap the message estimates the cost, taking the step to shrink at
    least as 1/N from the measured one (it shrinks faster where the joints stiffen)."""
    count = v.positive_int(where, n)
    if count > MAX_SEGMENTS_PER_LAMINA:
        ref_n, ref_step = _STEP_AT_SEGMENTS
        step = ref_step * ref_n / count
        wall = describe_wall_time(wall_time_estimate_s(1.0 / step, count))
        raise ValueError(f"{where} = {count}: at most {MAX_SEGMENTS_PER_LAMINA} segments per lamina "
                         f"(the physics step shrinks with the segment length: {ref_step * 1e9:g} ns at "
                         f"{ref_n} segments, near the 10 ns floor); {count} segments would be a step of "
                         f"about {step:.2g} s or less, one simulated second {1.0 / step:.2g} substeps, "
                         f"about {wall} of wall time or more")
    return count
_TOP_KEYS = {"format", "name", "description", "stiffness_law", "material", "laminas",
             "rigid_segments", "junction", "sole_segments", "base", "markers", "lamina_contact",
             "lamina_friction"}
_REQUIRED = {"name", "material", "laminas", "base"}
_MATERIAL_KEYS = {"young_modulus_Pa", "density_kg_m3", "damping_Nms_per_rad"}
_LAMINA_KEYS = {"name", "polyline_m", "segments", "width_m", "thickness_m"}
_JUNCTION_KEYS = {"shared", "welds", "merge_weld_stiffness", "clearance_m"}
_PYLON_KEYS = {"kind", "axis_bottom_m", "axis_top_m", "mass_kg", "ankle_m", "load_point_m"}
MARKER_NAMES_FOOT = ("TibiaUpFront", "FootBack", "FootMid", "FootFront")


@dataclass(frozen=True)
class Material:
    young_modulus_Pa: float
    density_kg_m3: float
    damping_Nms_per_rad: float


@dataclass(frozen=True)
class Lamina:
    name: str
    polyline_m: tuple[tuple[float, float], ...]
    segments: int
    width_m: tuple[float, ...]
    thickness_m: tuple[float, ...]


@dataclass(frozen=True)
class Junction:
    shared: tuple[tuple[str, str], ...] = ()
    welds: tuple[tuple[str, str], ...] = ()
    merge_weld_stiffness: bool = False
    clearance_m: float = 0.0


@dataclass(frozen=True)
class Base:
    kind: str  # "wall" or "pylon"
    axis_bottom_m: tuple[float, float] | None = None
    axis_top_m: tuple[float, float] | None = None
    mass_kg: float = 0.0
    ankle_m: tuple[float, float] | None = None
    load_point_m: tuple[float, float] | None = None


@dataclass(frozen=True)
class Marker:
    name: str
    on: str  # "base" or a lamina name
    position_m: tuple[float, float] | None = None
    arc_fraction: float | None = None


@dataclass(frozen=True)
class Design:
    name: str
    description: str
    stiffness_law: str
    material: Material
    laminas: tuple[Lamina, ...]
    rigid_segments: tuple[str, ...]
    junction: Junction
    sole_segments: tuple[str, ...]
    base: Base
    markers: tuple[Marker, ...]
    lamina_contact: bool
    source: str = field(default="", compare=False)
    lamina_friction: float = LAMINA_FRICTION_DEFAULT

    @property
    def segment_names(self) -> list[str]:
        total = sum(lam.segments for lam in self.laminas)
        return [f"sr{i}" for i in range(1, total + 1)]

    def with_changes(self, *, young_modulus_Pa: float | None = None,
                     damping_Nms_per_rad: float | None = None,
                     segments: dict[str, int] | None = None,
                     thickness_scale: float | None = None) -> "Design":
        """A copy with a new material, segment count or lamina thickness (re-validated).

        Changing a lamina's segment count needs uniform width and thickness,
        or per-segment lists are resampled by arc position. ``thickness_scale``
        multiplies the thickness of every lamina segment (mass, bending stiffness
        ∝ h³ and contact radius follow; the mid-lines stay where they are); it
        must lie in :data:`~footenv.common.plausibility.THICKNESS_SCALE_RANGE`.
        """
        raw = self.to_dict()
        if thickness_scale is not None:
            factor = check_thickness_scale(v.positive("thickness_scale", thickness_scale))
            for lam in raw["laminas"]:
                lam["thickness_m"] = [h * factor for h in lam["thickness_m"]]
        if young_modulus_Pa is not None:
            raw["material"]["young_modulus_Pa"] = young_modulus_Pa
        if damping_Nms_per_rad is not None:
            raw["material"]["damping_Nms_per_rad"] = damping_Nms_per_rad
        if segments:
            if self.junction.shared or self.rigid_segments:
                raise ValueError(f"design {self.name!r}: changing segment counts of a design with a "
                                 "junction or rigid segments is not supported (segment names would "
                                 "change meaning)")
            names = [lam["name"] for lam in raw["laminas"]]
            for lam_name, n in segments.items():
                v.choice("segments lamina", lam_name, names)
                lam = raw["laminas"][names.index(lam_name)]
                lam["segments"] = check_segment_count(f"segments[{lam_name}]", n)
                for key in ("width_m", "thickness_m"):
                    lam[key] = _resample_profile(lam[key], lam["segments"])
            raw["name"] = resegmented_name(self, {lam["name"]: lam["segments"] for lam in raw["laminas"]})
        return design_from_dict(raw, source=self.source)

    def with_rigid_pylon_segments(self, count: int) -> "Design":
        """A copy whose first ``count`` segments of the first lamina (from the pylon)
        are rigid and the rest of that lamina's pylon end is jointed; other rigid
        segments are kept. The thesis' two readings are ``count = 3`` (sr1–sr3, its
        quasi-static script, the shipped foot) and ``count = 1`` (its gait script)."""
        n_first = self.laminas[0].segments
        count = v.positive_int("count", count)
        if count > n_first:
            raise ValueError(f"count = {count}: must be <= {n_first}, the segments of lamina "
                             f"{self.laminas[0].name!r}")
        leading = set()
        for i in range(1, n_first + 1):          # the run of rigid segments from the pylon
            if f"sr{i}" not in self.rigid_segments:
                break
            leading.add(f"sr{i}")
        others = [s for s in self.rigid_segments if s not in leading]
        raw = self.to_dict()
        raw["rigid_segments"] = [f"sr{i}" for i in range(1, count + 1)] + others
        return design_from_dict(raw, source=f"{self.source} with {count} rigid pylon segment(s)")

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "name": self.name,
            "description": self.description,
            "stiffness_law": self.stiffness_law,
            "material": {"young_modulus_Pa": self.material.young_modulus_Pa,
                         "density_kg_m3": self.material.density_kg_m3,
                         "damping_Nms_per_rad": self.material.damping_Nms_per_rad},
            "laminas": [{"name": lam.name, "polyline_m": [list(p) for p in lam.polyline_m],
                         "segments": lam.segments, "width_m": list(lam.width_m),
                         "thickness_m": list(lam.thickness_m)} for lam in self.laminas],
            "rigid_segments": list(self.rigid_segments),
            "junction": {"shared": [list(p) for p in self.junction.shared],
                         "welds": [list(p) for p in self.junction.welds],
                         "merge_weld_stiffness": self.junction.merge_weld_stiffness,
                         "clearance_m": self.junction.clearance_m},
            "sole_segments": list(self.sole_segments),
            "base": ({"kind": "wall"} if self.base.kind == "wall" else
                     {k: (list(val) if isinstance(val, tuple) else val)
                      for k, val in self.base.__dict__.items()}),
            "markers": {m.name: ({"on": m.on, "position_m": list(m.position_m)} if m.position_m
                                 else {"on": m.on, "arc_fraction": m.arc_fraction})
                        for m in self.markers},
            "lamina_contact": self.lamina_contact,
            "lamina_friction": self.lamina_friction,
        }


def _resample_profile(values, n: int):
    if not isinstance(values, list):
        return values
    if len(values) == n:
        return values
    import numpy as np
    old = (np.arange(len(values)) + 0.5) / len(values)
    new = (np.arange(n) + 0.5) / n
    return [float(x) for x in np.interp(new, old, values)]


def available_designs() -> list[str]:
    """Names of the designs shipped with the package."""
    folder = resources.files("footenv") / "data" / "designs"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".json"))


def load_design(name_or_path: str | Path = "variflex") -> Design:
    """Load a shipped design by name, or a design file by path."""
    if isinstance(name_or_path, Design):
        return name_or_path
    if not isinstance(name_or_path, (str, Path)):
        raise ValueError(f"design = {name_or_path!r}: expected a design name or a file path")
    text_name = str(name_or_path)
    shipped = available_designs()
    if not text_name.strip():
        raise ValueError(f"design = {text_name!r}: empty; give a design name ({', '.join(shipped)}) "
                         "or a .json design file")
    if text_name in shipped:
        ref = resources.files("footenv") / "data" / "designs" / f"{text_name}.json"
        return _parse_text(ref.read_text(encoding="utf-8"), source=f"shipped design {text_name!r}")
    path = Path(text_name)
    if path.is_dir():
        raise ValueError(f"design = {text_name!r}: is a directory; give a design name "
                         f"({', '.join(shipped)}) or a .json design file")
    if path.suffix == ".json" and path.exists() and not path.is_file():
        raise ValueError(f"design = {text_name!r}: is not a regular file")
    if path.suffix == ".json" and path.is_file():
        return _parse_text(read_text_file("a design JSON file (footenv-design/1)", path), source=str(path))
    raise ValueError(f"design = {text_name!r}: unknown design; available: {', '.join(shipped)} "
                     "(or the path of a .json design file)")


def _parse_text(text: str, source: str) -> Design:
    try:
        raw = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{source}: not valid JSON ({exc})") from None
    return design_from_dict(raw, source=source)


def _keys(where: str, raw: Any, allowed: set[str], required: set[str] = frozenset()) -> dict:
    if not isinstance(raw, dict):
        raise ValueError(f"{where}: expected an object, got {type(raw).__name__}")
    unknown = set(raw) - allowed
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {sorted(unknown)}; allowed: {sorted(allowed)}")
    missing = set(required) - set(raw)
    if missing:
        raise ValueError(f"{where}: missing key(s) {sorted(missing)}")
    return raw


def _profile(where: str, value: Any, n: int) -> tuple[float, ...]:
    if isinstance(value, list):
        if len(value) != n:
            raise ValueError(f"{where}: has {len(value)} values but the lamina has {n} segments; "
                             f"give one value per segment or a single number")
        return tuple(v.positive(f"{where}[{i}]", x) for i, x in enumerate(value))
    return (v.positive(where, value),) * n


def design_from_dict(raw: dict, source: str = "design") -> Design:
    """Validate a design dictionary and build a :class:`Design`."""
    raw = copy.deepcopy(raw)
    _keys(source, raw, _TOP_KEYS, _REQUIRED)
    fmt = raw.get("format", FORMAT)
    if fmt != FORMAT:
        raise ValueError(f"{source}: format = {fmt!r}; allowed: {FORMAT!r}")
    name = raw["name"]
    if not isinstance(name, str) or not name:
        raise ValueError(f"{source}: name = {name!r}: expected a non-empty string")
    law = v.choice(f"{source}: stiffness_law", raw.get("stiffness_law", "analytic"), LAWS)

    mat_raw = _keys(f"{source}: material", raw["material"], _MATERIAL_KEYS, _MATERIAL_KEYS)
    material = Material(
        young_modulus_Pa=v.positive(f"{source}: material.young_modulus_Pa", mat_raw["young_modulus_Pa"]),
        density_kg_m3=v.positive(f"{source}: material.density_kg_m3", mat_raw["density_kg_m3"]),
        damping_Nms_per_rad=v.non_negative(f"{source}: material.damping_Nms_per_rad",
                                           mat_raw["damping_Nms_per_rad"]),
    )

    if not isinstance(raw["laminas"], list) or not raw["laminas"]:
        raise ValueError(f"{source}: laminas: expected a non-empty list")
    laminas = []
    for i, lam_raw in enumerate(raw["laminas"]):
        where = f"{source}: laminas[{i}]"
        _keys(where, lam_raw, _LAMINA_KEYS, _LAMINA_KEYS)
        n = check_segment_count(f"{where}.segments", lam_raw["segments"])
        poly = lam_raw["polyline_m"]
        if not isinstance(poly, list) or len(poly) < 2:
            raise ValueError(f"{where}.polyline_m: expected a list of at least two [x, y] points")
        points = tuple(v.point(f"{where}.polyline_m[{j}]", p) for j, p in enumerate(poly))
        for j in range(len(points) - 1):
            if points[j] == points[j + 1]:
                raise ValueError(f"{where}.polyline_m: points {j} and {j + 1} coincide")
        lam_name = lam_raw["name"]
        if not isinstance(lam_name, str) or not lam_name or lam_name == "base":
            raise ValueError(f"{where}.name = {lam_name!r}: expected a non-empty string other than 'base'")
        laminas.append(Lamina(lam_name, points, n, _profile(f"{where}.width_m", lam_raw["width_m"], n),
                              _profile(f"{where}.thickness_m", lam_raw["thickness_m"], n)))
    lamina_names = [lam.name for lam in laminas]
    if len(set(lamina_names)) != len(lamina_names):
        raise ValueError(f"{source}: laminas: duplicate names {lamina_names}")
    seg_names = [f"sr{i}" for i in range(1, sum(lam.segments for lam in laminas) + 1)]

    def segment(where: str, value: Any) -> str:
        if value not in seg_names:
            raise ValueError(f"{where} = {value!r}: no such segment; allowed: sr1..sr{len(seg_names)}")
        return value

    rigid = tuple(segment(f"{source}: rigid_segments[{i}]", s)
                  for i, s in enumerate(_list(source, raw, "rigid_segments")))
    sole = tuple(segment(f"{source}: sole_segments[{i}]", s)
                 for i, s in enumerate(_list(source, raw, "sole_segments")))

    j_raw = _keys(f"{source}: junction", raw.get("junction", {}), _JUNCTION_KEYS)
    shared = tuple(_pair(f"{source}: junction.shared[{i}]", p, segment)
                   for i, p in enumerate(j_raw.get("shared", [])))
    welds = tuple(_pair(f"{source}: junction.welds[{i}]", p, segment)
                  for i, p in enumerate(j_raw.get("welds", [])))
    merge = j_raw.get("merge_weld_stiffness", False)
    if not isinstance(merge, bool):
        raise ValueError(f"{source}: junction.merge_weld_stiffness = {merge!r}: expected true or false")
    junction = Junction(shared, welds, merge,
                        v.non_negative(f"{source}: junction.clearance_m", j_raw.get("clearance_m", 0.0)))
    if shared:
        _check_shared(source, shared, laminas)

    base = _base(source, raw["base"])
    markers = []
    m_raw = raw.get("markers", {})
    if not isinstance(m_raw, dict):
        raise ValueError(f"{source}: markers: expected an object of name -> marker")
    for m_name, spec in m_raw.items():
        where = f"{source}: markers.{m_name}"
        _keys(where, spec, {"on", "position_m", "arc_fraction"}, {"on"})
        on = v.choice(f"{where}.on", spec["on"], ["base", *lamina_names])
        if on == "base":
            if "position_m" not in spec or "arc_fraction" in spec:
                raise ValueError(f"{where}: a marker on the base needs position_m (and no arc_fraction)")
            markers.append(Marker(m_name, on, position_m=v.point(f"{where}.position_m", spec["position_m"])))
        else:
            if "arc_fraction" not in spec or "position_m" in spec:
                raise ValueError(f"{where}: a marker on a lamina needs arc_fraction (and no position_m)")
            f = v.finite(f"{where}.arc_fraction", spec["arc_fraction"])
            if not 0.0 <= f <= 1.0:
                raise ValueError(f"{where}.arc_fraction = {f}: must be within [0, 1]")
            markers.append(Marker(m_name, on, arc_fraction=f))
    if base.kind == "pylon":
        missing = [m for m in MARKER_NAMES_FOOT if m not in m_raw]
        if missing:
            raise ValueError(f"{source}: markers: a foot (pylon base) needs markers {list(MARKER_NAMES_FOOT)}; "
                             f"missing {missing}")
    contact = raw.get("lamina_contact", False)
    if not isinstance(contact, bool):
        raise ValueError(f"{source}: lamina_contact = {contact!r}: expected true or false")
    lamina_friction = v.non_negative(f"{source}: lamina_friction",
                                     raw.get("lamina_friction", LAMINA_FRICTION_DEFAULT))
    desc = raw.get("description", "")
    if not isinstance(desc, str):
        raise ValueError(f"{source}: description: expected a string")
    design = Design(name, desc, law, material, tuple(laminas), rigid, junction, sole, base,
                    tuple(markers), contact, source, lamina_friction)
    check_design(design, source)   # geometry and material that pass the format but cannot be a foot
    return design


def _list(source: str, raw: dict, key: str) -> list:
    value = raw.get(key, [])
    if not isinstance(value, list):
        raise ValueError(f"{source}: {key} = {value!r}: expected a list of segment names")
    return value


def _pair(where: str, value: Any, segment) -> tuple[str, str]:
    if not isinstance(value, list) or len(value) != 2:
        raise ValueError(f"{where} = {value!r}: expected a pair of segment names")
    return segment(f"{where}[0]", value[0]), segment(f"{where}[1]", value[1])


def _check_shared(source: str, shared, laminas) -> None:
    if len(laminas) != 2:
        raise ValueError(f"{source}: junction.shared needs exactly two laminas, got {len(laminas)}")
    n_first = laminas[0].segments
    for i, (a, b) in enumerate(shared):
        ia, ib = int(a[2:]), int(b[2:])
        if ia > n_first or ib <= n_first:
            raise ValueError(f"{source}: junction.shared[{i}] = [{a!r}, {b!r}]: the first name must be "
                             f"on lamina {laminas[0].name!r}, the second on {laminas[1].name!r}")
        if ib != n_first + 1 + i:
            raise ValueError(f"{source}: junction.shared[{i}]: the shared segments of "
                             f"{laminas[1].name!r} must be its first ones in order (expected sr{n_first + 1 + i})")
        if i and ia != int(shared[i - 1][0][2:]) - 1:
            raise ValueError(f"{source}: junction.shared[{i}]: the {laminas[0].name!r} segments must be "
                             "consecutive, running back towards its proximal end")


def _base(source: str, raw: Any) -> Base:
    where = f"{source}: base"
    if not isinstance(raw, dict):
        raise ValueError(f"{where}: expected an object")
    kind = v.choice(f"{where}.kind", raw.get("kind"), ["wall", "pylon"])
    if kind == "wall":
        _keys(where, raw, {"kind"})
        return Base("wall")
    _keys(where, raw, _PYLON_KEYS, _PYLON_KEYS)
    bottom = v.point(f"{where}.axis_bottom_m", raw["axis_bottom_m"])
    top = v.point(f"{where}.axis_top_m", raw["axis_top_m"])
    if bottom == top:
        raise ValueError(f"{where}: axis_bottom_m and axis_top_m coincide")
    return Base("pylon", bottom, top, v.positive(f"{where}.mass_kg", raw["mass_kg"]),
                v.point(f"{where}.ankle_m", raw["ankle_m"]),
                v.point(f"{where}.load_point_m", raw["load_point_m"]))


def resegmented_name(design: Design, counts: dict[str, int]) -> str:
    """The name of ``design`` cut into ``counts``: its own name if no count changes, else the
    name with the counts, lamina initials first (``variflex-k12h7``), so that titles and
    results name the foot that was simulated. A name already carrying counts is replaced."""
    if all(counts[lam.name] == lam.segments for lam in design.laminas):
        return design.name
    initials = [lam.name[0] for lam in design.laminas]
    labels = initials if len(set(initials)) == len(initials) else [lam.name for lam in design.laminas]
    pattern = "-" + "".join(f"{re.escape(label)}\\d+" for label in labels) + "$"
    base = re.sub(pattern, "", design.name)
    suffix = "".join(f"{label}{counts[lam.name]}" for label, lam in zip(labels, design.laminas))
    return f"{base}-{suffix}"


def resegmented(design: Design, segments: dict[str, int]) -> Design:
    """The same silhouette cut into other segment counts (scaling studies, §7.1).

    Segment-level data are mapped by arc position along each lamina: widths and
    thicknesses by the segment midpoint; rigid and sole segments keep the arc
    range they covered; shared junction segments keep the keel arc range they
    covered (rounded to whole segments) and the weld joins the heel root to its
    keel partner, as in the original. Markers are by arc fraction already.
    """
    import numpy as np

    counts = {lam.name: lam.segments for lam in design.laminas}
    for name, n in segments.items():
        v.choice("segments lamina", name, list(counts))
        counts[name] = check_segment_count(f"segments[{name}]", n)
    old_index, start = {}, 1
    for lam in design.laminas:
        old_index[lam.name] = (start, lam.segments)
        start += lam.segments

    def fraction_range(name: str) -> tuple[str, float, float]:
        i = int(name[2:])
        for lam in design.laminas:
            s0, n = old_index[lam.name]
            if s0 <= i < s0 + n:
                return lam.name, (i - s0) / n, (i - s0 + 1) / n
        raise ValueError(f"segment {name!r} not in design")

    new_start, s = {}, 1
    for lam in design.laminas:
        new_start[lam.name] = s
        s += counts[lam.name]

    def names_covering(lamina: str, lo: float, hi: float) -> list[str]:
        n = counts[lamina]
        out = []
        for k in range(n):
            mid = (k + 0.5) / n
            if lo <= mid <= hi:
                out.append(f"sr{new_start[lamina] + k}")
        return out

    raw = design.to_dict()
    raw["name"] = resegmented_name(design, counts)
    for lam_raw, lam in zip(raw["laminas"], design.laminas):
        n = counts[lam.name]
        mids = (np.arange(n) + 0.5) / n
        old = np.minimum((mids * lam.segments).astype(int), lam.segments - 1)
        lam_raw["segments"] = n
        lam_raw["width_m"] = [float(lam.width_m[k]) for k in old]
        lam_raw["thickness_m"] = [float(lam.thickness_m[k]) for k in old]

    def remap(names: tuple[str, ...]) -> list[str]:
        out = []
        for name in names:
            lam, lo, hi = fraction_range(name)
            out += [x for x in names_covering(lam, lo, hi) if x not in out]
        return out

    raw["rigid_segments"] = remap(design.rigid_segments)
    raw["sole_segments"] = remap(design.sole_segments)
    if design.junction.shared:
        first, second = design.laminas[0].name, design.laminas[1].name
        keel_names = [a for a, _ in design.junction.shared]            # distal first
        _, lo, _ = fraction_range(keel_names[-1])
        _, _, hi = fraction_range(keel_names[0])
        k = max(1, int(round((hi - lo) * counts[first])))
        last = int(round(hi * counts[first]))                          # 1-based within the keel
        keel_new = [f"sr{new_start[first] + last - 1 - i}" for i in range(k)]
        heel_new = [f"sr{new_start[second] + i}" for i in range(k)]
        raw["junction"]["shared"] = [[a, b] for a, b in zip(keel_new, heel_new)]
        # each original weld keeps the keel arc range it covered
        welds = []
        for a, b in design.junction.welds:
            keel_old = a if fraction_range(a)[0] == first else b
            _, w_lo, w_hi = fraction_range(keel_old)
            covered = names_covering(first, w_lo, w_hi)
            welds += [[hn, kn] for kn, hn in zip(keel_new, heel_new) if kn in covered]
        if design.junction.welds and not welds:      # too coarse: weld the heel root at least
            welds = [[heel_new[0], keel_new[0]]]
        raw["junction"]["welds"] = welds
    return design_from_dict(raw, source=f"{design.source} resegmented to {counts}")
