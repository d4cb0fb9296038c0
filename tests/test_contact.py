"""Keel-heel contact geometry: the undeformed foot has exactly the design's clearance
between the laminas' surfaces (the capsule outlines pymunk collides)."""

import dataclasses

import numpy as np
import pytest

from footenv.design import load_design, resegmented
from footenv.model import FootModel


def _smallest_lamina_gaps(model: FootModel, samples: int = 400) -> dict[tuple[str, str], float]:
    """Surface gap [m] of every keel-heel capsule pair, measured by pymunk itself:
    points along each heel capsule's mid-line are queried against the keel capsule
    (distance to its surface) and the heel capsule's radius is taken off."""
    geo = model.geometry
    keel = [s for s in geo.segments if s.lamina == geo.design.laminas[0].name]
    heel = [s for s in geo.segments if s.lamina == geo.design.laminas[1].name]
    gaps = {}
    for h in heel:
        hs = model.shapes[h.name]
        a, b = hs.body.local_to_world(hs.a), hs.body.local_to_world(hs.b)
        points = [a + (b - a) * t for t in np.linspace(0.0, 1.0, samples)]
        for k in keel:
            ks = model.shapes[k.name]
            if ks.body is hs.body:            # welded: one rigid body, never collide
                continue
            gaps[(k.name, h.name)] = min(ks.point_query(p).distance for p in points) - hs.radius
    return gaps


@pytest.mark.parametrize("counts", [None, pytest.param({"keel": 32, "heel": 18}, marks=pytest.mark.slow),
                                    {"keel": 8, "heel": 5}])
def test_undeformed_foot_has_the_design_clearance_and_no_overlap(counts):
    design = load_design("variflex")
    if counts:
        design = resegmented(design, counts)
    model = FootModel(design, gravity=False, ground=False)
    gaps = _smallest_lamina_gaps(model)
    clearance = design.junction.clearance_m
    smallest = min(gaps.values())
    # the smallest surface gap is the design's clearance within 1 µm; nowhere closer
    assert smallest == pytest.approx(clearance, abs=1e-6)
    assert all(g >= clearance - 1e-6 for g in gaps.values()), \
        {pair: round(g * 1e6, 1) for pair, g in gaps.items() if g < clearance - 1e-6}
    # the stacked pairs are within a few µm of it (a thicker neighbour may bind instead)
    for keel, heel in (pair for pair in design.junction.shared if pair in gaps):   # not welded
        assert gaps[(keel, heel)] == pytest.approx(clearance, abs=10e-6)


def test_clearance_follows_the_design_value():
    design = load_design("variflex")
    wide = dataclasses.replace(design, junction=dataclasses.replace(design.junction, clearance_m=1e-3))
    gaps = _smallest_lamina_gaps(FootModel(wide, gravity=False, ground=False))
    assert min(gaps.values()) == pytest.approx(1e-3, abs=1e-6)
