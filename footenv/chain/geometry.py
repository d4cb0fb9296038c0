"""From a design to an assembled chain: segments, rigid bodies, joints, markers.

Pure numpy (no physics engine). The reference configuration is the undeformed
foot in the design's coordinates (x forward, y up, metres). Every rigid body is
described in that frame: its mass, centre of mass and moment of inertia, and
every joint by its anchor point, the two bodies it joins and its stiffness.

Rigid links and welds are **merged**: segments joined rigidly to their
neighbour (``rigid_segments``) and welded pairs become one rigid body with
several contact shapes. Merging, rather than joining stiff constraints, cannot
drift under load and removes the stiffest, most expensive degrees of freedom.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from ..design.designs import Design, load_design
from ..design.segmentation import resample_equal_arc, segment_with_shared_start
from ..design.stiffness import lamina_joint_stiffness
from ..common import validation as v

BASE = 0  # body index of the base (pylon or wall)


@dataclass(frozen=True)
class Segment:
    name: str
    lamina: str
    index: int            # 0-based over the whole design (sr1 -> 0)
    a: np.ndarray         # proximal node [m]
    b: np.ndarray         # distal node [m]
    width_m: float
    thickness_m: float
    mass_kg: float
    body: int             # index of the rigid body that carries it

    @property
    def length_m(self) -> float:
        return float(np.linalg.norm(self.b - self.a))

    @property
    def midpoint(self) -> np.ndarray:
        return 0.5 * (self.a + self.b)


@dataclass(frozen=True)
class RigidBody:
    index: int
    segments: tuple[str, ...]
    mass_kg: float          # 0 for a wall base (static)
    centre_m: np.ndarray
    moment_kg_m2: float     # about the centre of mass
    is_base: bool


@dataclass(frozen=True)
class Joint:
    name: str               # "j<k>": the joint at the proximal end of segment sr<k>
    segment: str            # the distal segment
    parent: int             # body index, closer to the base
    child: int
    anchor_m: np.ndarray
    stiffness_Nm_per_rad: float
    group: str = ""         # stiffness group: its lamina's name, or "junction" (see build_geometry)


@dataclass(frozen=True)
class MarkerPlacement:
    name: str
    body: int
    position_m: np.ndarray


@dataclass
class FootGeometry:
    design: Design
    segments: list[Segment]
    bodies: list[RigidBody]
    joints: list[Joint]
    markers: dict[str, MarkerPlacement]
    sole: list[str]
    lamina_nodes: dict[str, np.ndarray] = field(default_factory=dict)

    def segment(self, name: str) -> Segment:
        """The segment called ``name`` (``sr1``, ``sr2``, ...)."""
        for seg in self.segments:
            if seg.name == name:
                return seg
        raise ValueError(f"segment = {name!r}: no such segment; allowed: sr1..sr{len(self.segments)}")

    def body_of(self, name: str) -> int:
        """Body index carrying ``name`` ("base" or a segment name)."""
        if name == "base":
            return BASE
        return self.segment(name).body

    def tree_order(self) -> list[Joint]:
        """Joints ordered from the base outwards; raises if the joints do not form a tree."""
        children: dict[int, list[Joint]] = {}
        for j in self.joints:
            children.setdefault(j.parent, []).append(j)
        order, seen, queue = [], {BASE}, [BASE]
        while queue:
            body = queue.pop(0)
            for j in children.get(body, []):
                if j.child in seen:
                    raise ValueError(f"joint {j.name}: closes a loop; the joint structure is not a tree")
                seen.add(j.child)
                order.append(j)
                queue.append(j.child)
        return order

    @property
    def stiffness_groups(self) -> list[str]:
        """Names accepted by ``build_geometry(stiffness_scale=...)`` for this design."""
        return stiffness_group_names(self.design)

    @property
    def lamina_length_m(self) -> dict[str, float]:
        return {name: float(np.sum(np.linalg.norm(np.diff(n, axis=0), axis=1)))
                for name, n in self.lamina_nodes.items()}


class _UnionFind:
    def __init__(self, n: int):
        self.parent = list(range(n))

    def find(self, i: int) -> int:
        while self.parent[i] != i:
            self.parent[i] = self.parent[self.parent[i]]
            i = self.parent[i]
        return i

    def union(self, i: int, j: int) -> None:
        ri, rj = self.find(i), self.find(j)
        if ri != rj:
            # keep the smaller root so the base (-> index 0) stays a root
            self.parent[max(ri, rj)] = min(ri, rj)


def _lamina_nodes(design: Design) -> dict[str, np.ndarray]:
    """Segment nodes of every lamina, with the shared junction segments made to coincide."""
    nodes: dict[str, np.ndarray] = {}
    first = design.laminas[0]
    nodes[first.name] = resample_equal_arc(first.polyline_m, first.segments)
    for lam in design.laminas[1:]:
        shared = design.junction.shared
        if not shared:
            nodes[lam.name] = resample_equal_arc(lam.polyline_m, lam.segments)
            continue
        keel_idx = [int(a[2:]) - 1 for a, _ in shared]          # 0-based keel segments, distal first
        n_shared = len(shared)
        under = np.array(_heel_shared_nodes(tuple(map(tuple, nodes[first.name])), first.thickness_m,
                                            lam.thickness_m, keel_idx[-1], keel_idx[0], n_shared,
                                            design.junction.clearance_m))
        nodes[lam.name] = segment_with_shared_start(lam.polyline_m, lam.segments, under[::-1])
    return nodes


def _point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    t = float(np.clip(np.dot(p - a, ab) / np.dot(ab, ab), 0.0, 1.0))
    return float(np.linalg.norm(a + t * ab - p))


def segment_distance(a1, b1, a2, b2) -> float:
    """Smallest distance [m] between the segments a1-b1 and a2-b2 (0 if they cross)."""
    a1, b1, a2, b2 = (np.asarray(x, float) for x in (a1, b1, a2, b2))

    def side(p, q, r):
        return (r[1] - p[1]) * (q[0] - p[0]) - (q[1] - p[1]) * (r[0] - p[0])
    if side(a1, b1, a2) * side(a1, b1, b2) < 0 and side(a2, b2, a1) * side(a2, b2, b1) < 0:
        return 0.0
    return min(_point_segment_distance(a1, a2, b2), _point_segment_distance(b1, a2, b2),
               _point_segment_distance(a2, a1, b1), _point_segment_distance(b2, a1, b1))


@functools.lru_cache(maxsize=64)
def _heel_shared_nodes(keel_nodes: tuple, keel_h: tuple, heel_h: tuple, k_first: int, k_last: int,
                       n_shared: int, clearance: float) -> np.ndarray:
    """Nodes of the heel's shared segments, under the keel's segments ``k_first`` ..
    ``k_last`` (0-based, proximal to distal), proximal keel node first.

    Contact shapes are capsules of radius H/2 on the mid-lines, so a lamina's
    surface is its capsules' outline, with a step where the thickness changes.
    Each heel node lies under its keel node on the bisector of the keel normals,
    at the smallest distance for which every keel capsule meeting at the keel node
    (a thicker non-shared neighbour included) is at least ``clearance`` from every
    heel capsule meeting at the heel node. So the smallest surface gap between the
    laminas is exactly the clearance and nowhere are they closer. (Offsetting the
    mid-line by the mean half-thickness instead leaves the thicker capsule of a
    thickness step overlapping, or nearer than the clearance.)
    """
    keel_nodes = np.array(keel_nodes)
    chain = keel_nodes[k_first:k_last + 2]                     # proximal -> distal keel nodes
    tangents = np.diff(chain, axis=0)
    tangents /= np.linalg.norm(tangents, axis=1)[:, None]
    normals = np.column_stack([tangents[:, 1], -tangents[:, 0]])   # below a chain running in +x
    bisectors = np.vstack([normals[:1], normals[:-1] + normals[1:], normals[-1:]])
    bisectors /= np.linalg.norm(bisectors, axis=1)[:, None]
    n_keel, n_nodes = len(keel_nodes) - 1, len(chain)
    # heel segment h (0 = its root, under the distal keel segment) runs from heel node
    # n_shared - h (proximal chain order) to n_shared - h - 1; beyond the shared part the
    # heel continues from chain node 0 along its own polyline, drawn here by its first
    # segment's direction only through the capsule radius at that node.
    pairs_at = []
    for i in range(n_nodes):
        keel_segs = [k for k in (k_first + i - 1, k_first + i) if 0 <= k < n_keel]
        heel_segs = [h for h in (n_shared - i - 1, n_shared - i) if 0 <= h < n_shared]
        pairs_at.append([(k, h) for k in keel_segs for h in heel_segs])
    r_k = np.asarray(keel_h, float) / 2
    r_h = np.asarray(heel_h, float) / 2
    # a heel segment past the shared part meets chain node 0 with its own radius
    extra = r_h[n_shared] if n_shared < len(r_h) else 0.0

    def heel_segment(h, d):
        i0, i1 = n_shared - h, n_shared - h - 1                # proximal-order node indices
        return chain[i0] + d[i0] * bisectors[i0], chain[i1] + d[i1] * bisectors[i1]

    def worst_gap(i, d):
        gap = np.inf
        for k, h in pairs_at[i]:
            ha, hb = heel_segment(h, d)
            dist = segment_distance(keel_nodes[k], keel_nodes[k + 1], ha, hb)
            gap = min(gap, dist - r_k[k] - r_h[h])
        if i == 0 and extra:                                   # the first non-shared heel capsule
            p = chain[0] + d[0] * bisectors[0]
            for k in (k_first - 1, k_first):
                if 0 <= k < n_keel:
                    dist = _point_segment_distance(p, keel_nodes[k], keel_nodes[k + 1])
                    gap = min(gap, dist - r_k[k] - extra)
        return gap

    d = np.full(n_nodes, 2.0 * max(r_k.max(), r_h.max()) + clearance)
    # a heel node this far under its keel node means no placement exists (laminas far
    # too thick for their bends: the capsules of the neighbouring segments overlap at
    # any offset); refuse rather than search without end
    farthest = 10.0 * d[0]
    width = 2.0 * d[0]
    for _ in range(50):                                        # Gauss-Seidel over the nodes
        before = d.copy()
        for i in range(n_nodes):
            # smallest d[i] with the worst gap at the clearance (the gap grows with d[i])
            lo, hi = max(0.0, d[i] - width), d[i] + width
            d[i] = hi
            while worst_gap(i, d) < clearance:
                if hi > farthest:
                    raise ValueError(
                        f"junction: no heel placement keeps the clearance of {clearance * 1e3:g} mm "
                        f"under keel node {k_first + i} within {farthest * 1e3:.0f} mm (keel up to "
                        f"{2e3 * r_k.max():.3g} mm, heel up to {2e3 * r_h.max():.3g} mm thick): the "
                        "laminas are too thick for their bends")
                d[i] = hi = hi + width
            while hi - lo > 1e-10:
                d[i] = 0.5 * (lo + hi)
                if worst_gap(i, d) < clearance:
                    lo = d[i]
                else:
                    hi = d[i]
            d[i] = hi
        change = float(np.max(np.abs(d - before)))
        if change < 1e-9:
            break
        width = max(4.0 * change, 1e-8)
    # the result is cached (a fit builds the same geometry many times): hand out tuples
    return tuple(map(tuple, chain + d[:, None] * bisectors))


JUNCTION_GROUP = "junction"


def stiffness_group_names(design: Design) -> list[str]:
    """Stiffness groups of a design: its lamina names, then ``"junction"`` if a
    rigid body carries segments of two laminas (a weld)."""
    names = [lam.name for lam in design.laminas]
    lamina_of, index = {}, 1
    for lam in design.laminas:
        for _ in range(lam.segments):
            lamina_of[f"sr{index}"] = lam.name
            index += 1
    across = any(lamina_of[a] != lamina_of[b] for a, b in design.junction.welds)
    return names + [JUNCTION_GROUP] if across else names


def _check_stiffness_scale(design: Design, stiffness_scale) -> dict[str, float]:
    if stiffness_scale is None:
        return {}
    if not isinstance(stiffness_scale, dict):
        raise ValueError(f"stiffness_scale = {stiffness_scale!r}: expected a dict "
                         "{group name: factor}")
    allowed = stiffness_group_names(design)
    out = {}
    for name, factor in stiffness_scale.items():
        if name not in allowed:
            raise ValueError(f"stiffness_scale: group {name!r} is unknown for design {design.name!r}; "
                             f"allowed: {', '.join(allowed)}")
        out[name] = v.positive(f"stiffness_scale[{name!r}]", factor)
    return out


def build_geometry(design: Design | str = "variflex", *, young_modulus_Pa: float | None = None,
                   density_scale: float = 1.0, stiffness_scale: dict[str, float] | None = None) -> FootGeometry:
    """Assemble the segment chain of a design.

    ``young_modulus_Pa`` overrides the design's material; ``density_scale``
    multiplies every segment mass and moment, not the pylon's (inertia
    scaling, see the model).
    ``stiffness_scale`` multiplies joint stiffnesses by group (parameter fitting):
    ``{"keel": 1.0, "heel": 1.0, "junction": 1.0}``. A joint belongs to
    ``"junction"`` if its parent or child body carries segments of more than one
    lamina (the welded bodies), otherwise to the lamina of its distal segment.
    Missing groups keep factor 1.
    """
    design = load_design(design) if not isinstance(design, Design) else design
    e_mod = design.material.young_modulus_Pa if young_modulus_Pa is None else \
        v.positive("young_modulus_Pa", young_modulus_Pa)
    v.positive("density_scale", density_scale)
    scale = _check_stiffness_scale(design, stiffness_scale)
    rho = design.material.density_kg_m3 * density_scale
    lamina_nodes = _lamina_nodes(design)

    raw_segments = []   # (name, lamina, a, b, w, h, mass)
    roots = set()
    stiffness: dict[str, float] = {}
    index = 0
    for lam in design.laminas:
        n = lamina_nodes[lam.name]
        lengths = np.linalg.norm(np.diff(n, axis=0), axis=1)
        ks = lamina_joint_stiffness(design.stiffness_law, e_mod, lam.width_m, lam.thickness_m, lengths)
        roots.add(f"sr{index + 1}")
        for i in range(lam.segments):
            name = f"sr{index + 1}"
            mass = rho * lengths[i] * lam.width_m[i] * lam.thickness_m[i]
            raw_segments.append((name, lam.name, n[i], n[i + 1], lam.width_m[i], lam.thickness_m[i], mass))
            stiffness[name] = float(ks[i])
            index += 1
    names = [s[0] for s in raw_segments]
    pos = {name: i + 1 for i, name in enumerate(names)}  # union-find slots; 0 = base

    uf = _UnionFind(len(names) + 1)
    first_root = names[0]
    for name in design.rigid_segments:
        if name == first_root:
            uf.union(0, pos[name])
        elif name in roots:
            raise ValueError(f"rigid_segments: {name!r} is the first segment of a lamina that does not "
                             "attach to the base; use a weld instead")
        else:
            uf.union(pos[name], pos[names[pos[name] - 2]])
    for a, b in design.junction.welds:
        uf.union(pos[a], pos[b])

    # Two pivots between the same two bodies lock them together (e.g. a Double
    # weld, or a weld spanning several segments): merge such pairs, so that the
    # joint structure stays a tree of real hinges.
    while True:
        links: dict[tuple[int, int], int] = {}
        for i, name in enumerate(names):
            if name == first_root:
                a, b = uf.find(0), uf.find(pos[name])
            elif name in roots:
                continue
            else:
                a, b = uf.find(pos[names[i - 1]]), uf.find(pos[name])
            if a != b:
                key = (min(a, b), max(a, b))
                links[key] = links.get(key, 0) + 1
        locked = [key for key, count in links.items() if count > 1]
        if not locked:
            break
        for a, b in locked:
            uf.union(a, b)

    # Body indices: base first, then in order of first segment.
    root_to_body = {uf.find(0): BASE}
    for name in names:
        r = uf.find(pos[name])
        if r not in root_to_body:
            root_to_body[r] = len(root_to_body)
    seg_body = {name: root_to_body[uf.find(pos[name])] for name in names}

    segments = [Segment(name, lam, i, np.asarray(a, float), np.asarray(b, float), w, h, m, seg_body[name])
                for i, (name, lam, a, b, w, h, m) in enumerate(raw_segments)]

    # Joints: every segment to its proximal neighbour (the base for the first
    # lamina's root), unless both are on the same body.
    body_laminas: dict[int, set[str]] = {}
    for seg in segments:
        body_laminas.setdefault(seg.body, set()).add(seg.lamina)
    joints = []
    extra_k = {}
    if design.junction.merge_weld_stiffness:
        for a, b in design.junction.welds:
            root, other = (a, b) if a in roots else (b, a) if b in roots else (None, None)
            if root is not None and root != first_root:
                extra_k[other] = extra_k.get(other, 0.0) + stiffness[root]
    for seg in segments:
        if seg.name == first_root:
            parent = BASE
        elif seg.name in roots:
            continue
        else:
            parent = seg_body[names[seg.index - 1]]
        if parent == seg.body:
            continue
        k = stiffness[seg.name] + extra_k.get(seg.name, 0.0)
        at_weld = len(body_laminas.get(parent, ())) > 1 or len(body_laminas[seg.body]) > 1
        group = JUNCTION_GROUP if at_weld else seg.lamina
        k *= scale.get(group, 1.0)
        joints.append(Joint(f"j{seg.index + 1}", seg.name, parent, seg.body, seg.a.copy(), k, group))

    bodies = _rigid_bodies(design, segments, len(root_to_body), density_scale)
    geometry = FootGeometry(design, segments, bodies, joints, {}, list(design.sole_segments), lamina_nodes)
    _check_connected(geometry)
    geometry.markers = _place_markers(design, geometry)
    return geometry


def _rigid_bodies(design: Design, segments: list[Segment], n_bodies: int,
                  density_scale: float) -> list[RigidBody]:
    bodies = []
    for b in range(n_bodies):
        parts = []  # (mass, centre, moment about own centre)
        for seg in segments:
            if seg.body == b:
                moment = seg.mass_kg * (seg.length_m**2 + seg.thickness_m**2) / 12.0
                parts.append((seg.mass_kg, seg.midpoint, moment))
        if b == BASE and design.base.kind == "pylon":
            bottom, top = np.array(design.base.axis_bottom_m), np.array(design.base.axis_top_m)
            m = design.base.mass_kg
            parts.append((m, 0.5 * (bottom + top), m * float(np.sum((top - bottom) ** 2)) / 12.0))
        seg_names = tuple(s.name for s in segments if s.body == b)
        if b == BASE and design.base.kind == "wall":
            origin = segments[0].a.copy()
            bodies.append(RigidBody(b, seg_names, 0.0, origin, 0.0, True))
            continue
        mass = sum(p[0] for p in parts)
        centre = sum(p[0] * p[1] for p in parts) / mass
        moment = sum(p[2] + p[0] * float(np.sum((p[1] - centre) ** 2)) for p in parts)
        bodies.append(RigidBody(b, seg_names, mass, centre, moment, b == BASE))
    return bodies


def _check_connected(geometry: FootGeometry) -> None:
    reached = {BASE}
    changed = True
    while changed:
        changed = False
        for j in geometry.joints:
            if (j.parent in reached) != (j.child in reached):
                reached |= {j.parent, j.child}
                changed = True
    loose = [s.name for s in geometry.segments if s.body not in reached]
    if loose:
        raise ValueError(f"design {geometry.design.name!r}: segments {loose} are not connected to the base "
                         "by joints, rigid links or welds")


def _place_markers(design: Design, geometry: FootGeometry) -> dict[str, MarkerPlacement]:
    out = {}
    for m in design.markers:
        if m.on == "base":
            out[m.name] = MarkerPlacement(m.name, BASE, np.array(m.position_m, float))
            continue
        segs = [s for s in geometry.segments if s.lamina == m.on]
        lengths = np.array([s.length_m for s in segs])
        target = m.arc_fraction * lengths.sum()
        cum = np.concatenate([[0.0], np.cumsum(lengths)])
        i = int(np.clip(np.searchsorted(cum, target, side="right") - 1, 0, len(segs) - 1))
        t = (target - cum[i]) / lengths[i]
        p = segs[i].a + t * (segs[i].b - segs[i].a)
        out[m.name] = MarkerPlacement(m.name, segs[i].body, p)
    return out
