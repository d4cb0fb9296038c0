"""Compliant mounts of the heel's and toe's sole capsules (footenv.chain.mounts, sole layer "mounts")."""

from __future__ import annotations

import numpy as np
import pymunk
import pytest

from footenv.benchmarks.gait import highpass_residual
from footenv.chain.geometry import build_geometry
from footenv.chain.mounts import MountLayer, mounted_segments, mounts
from footenv.chain.sole import SOLE_LAYERS, resolve
from footenv.design import load_design
from footenv.model import FootModel
from footenv.protocols.replay import replay

MOUNTS = SOLE_LAYERS["mounts"]


def _mount_springs(model):
    mount_bodies = {id(b) for b in model.pad_bodies}
    return [c for c in model.space.constraints if isinstance(c, pymunk.DampedSpring) and id(c.b) in mount_bodies]


def test_mounts_sit_under_the_rear_and_front_of_the_sole_only():
    geo = build_geometry(load_design("variflex"))
    names = mounted_segments(geo, MOUNTS)
    xs = [x for n in geo.sole for x in (geo.segment(n).a[0], geo.segment(n).b[0])]
    heel_x, toe_x = min(xs), max(xs)
    length = toe_x - heel_x
    assert names and set(names) < set(geo.sole)
    for n in geo.sole:
        x = geo.segment(n).midpoint[0]
        at_an_end = x <= heel_x + MOUNTS.heel_fraction * length or x >= toe_x - MOUNTS.toe_fraction * length
        assert (n in names) == at_an_end, n


def test_each_mount_is_the_foam_block_under_its_segment():
    """Spring k = E·W·L/t along the segment's ground normal, damping c = τ·k, mass a fraction of ρ·W·L·t."""
    geo = build_geometry(load_design("variflex"))
    layer = MountLayer("t", modulus_Pa=3e6, thickness_m=0.01, density_kg_m3=900.0, mass_fraction=0.4)
    for m in mounts(geo, layer):
        seg = geo.segment(m.segment)
        area = seg.width_m * seg.length_m
        assert m.stiffness_N_per_m == pytest.approx(3e6 * area / 0.01, rel=1e-12)
        assert m.damping_Ns_per_m == pytest.approx(layer.retardation_time_s * m.stiffness_N_per_m, rel=1e-12)
        assert m.mass_kg == pytest.approx(0.4 * 900.0 * area * 0.01, rel=1e-12)
        u = (np.asarray(seg.b) - np.asarray(seg.a)) / seg.length_m
        assert abs(np.dot(m.normal, u)) < 1e-12 and m.normal[1] < 0.0      # normal, towards the ground


def test_mounts_keep_the_bare_sole_geometry_at_rest():
    """No thickness is added: placed, every contact capsule is where the bare foot's is."""
    bare, mounted = FootModel(pylon="servo", sole_layer=None), FootModel(pylon="servo", sole_layer="mounts")
    bare.place(0.1), mounted.place(0.1)
    a, b = bare.outline(), mounted.outline()
    assert a.names == b.names
    np.testing.assert_allclose(b.capsules_m, a.capsules_m, atol=1e-12)
    np.testing.assert_allclose(b.radii_m, a.radii_m, rtol=0, atol=0)
    assert len(mounted.pad_bodies) == len(mounted.settings.mounts) > 0
    assert FootModel(configuration="ideal").settings.mounts == ()      # the thesis' foot is bare
    assert FootModel().settings.mounts == mounted.settings.mounts     # the default has the mounts


@pytest.fixture(scope="module", params=[0.3, 0.0, -0.3], ids=["heel", "flat", "toe"])
def standing(request):
    """At rest under 700 N, pylon tilted +0.3 rad (on the heel's mounts), 0, or -0.3 rad (on the toe's)."""
    model = FootModel(pylon="servo", sole_layer="mounts", fidelity="fast")
    model.place(request.param)
    load = 700.0
    model.set_pylon_force((0.0, -load))
    for _ in range(40):
        model.step(0.01)
    model.settle(max_time_s=1.0, speed_tolerance_m_s=1e-4, drag_rate_per_s=50.0)
    return model, load, model.step(0.01), request.param        # no drag: the momentum-balance reading


def test_standing_on_mounts_the_ground_carries_load_and_weight(standing):
    """Force balance at rest: GRF = pylon load + the weight of foot, pylon and mounts."""
    model, load, s, _ = standing
    assert s.grf_vertical_N == pytest.approx(load + model.total_mass_kg * 9.81, rel=2e-3)


def test_standing_on_mounts_the_springs_carry_their_share_and_nothing_sinks(standing):
    """Each mount's spring pushes (compressed by its force / k), on the heel or the toe the
    mounts carry more than 30 % of the load, and no contact capsule sinks more than 0.02 mm into the
    ground (a mount's rotation resolved: its rotary inertia scaled, footenv.chain.mounts)."""
    model, load, s, angle = standing
    carried = 0.0
    for spring, mount in zip(_mount_springs(model), model.settings.mounts):
        pa, pb = spring.a.local_to_world(spring.anchor_a), spring.b.local_to_world(spring.anchor_b)
        compression = spring.rest_length - (pb - pa).length
        # the ground only pushes; a mount off the ground hangs by its own weight, m·g/k (within
        # 5 %: a hanging mount still vibrates by about 2 % of it, 0.04 µm, after settling)
        assert compression > -1.05 * mount.mass_kg * 9.81 / mount.stiffness_N_per_m
        carried += spring.stiffness * compression
    assert carried < s.grf_vertical_N
    if angle != 0.0:                      # on the heel or the toe, the mounts take a large share
        assert carried > 0.3 * load
    deepest = min(sh.body.local_to_world(e).y - sh.radius for sh in model.shapes.values() for e in (sh.a, sh.b))
    assert -2e-5 < deepest < 1e-5


def test_mounts_reduce_the_heel_strike_chatter_of_the_synthetic_stance():
    """SYNTHETIC shipped stance, fast preset: the residual of (GRF − load) above 30 Hz falls
    at least twofold, while the mean GRF still carries the load and the foot's weight."""
    bare = replay("contact", fidelity="fast", configuration="ideal")
    mounted = replay("contact", fidelity="fast", configuration="ideal", sole_layer="mounts")
    b, m = highpass_residual(bare), highpass_residual(mounted)
    assert m["rms_percent_bw"] < b["rms_percent_bw"] / 2.0
    assert m["peak_percent_bw"] < b["peak_percent_bw"] / 2.0
    assert mounted.metrics["grf_vertical_mean_ratio_with_weight"] == pytest.approx(1.0, abs=0.02)
    assert mounted.sole_layer["kind"] == "mounts" and mounted.sole_layer["name"] == "mounts"


@pytest.mark.parametrize("field, value, message", [
    ("modulus_Pa", 0.0, "mount_layer.modulus_Pa"),
    ("mass_fraction", 1.5, "mount_layer.mass_fraction = 1.5"),
    ("heel_fraction", 0.9, "heel_fraction \\+ toe_fraction"),
    ("loss_factor", 3.0, "mount_layer.loss_factor = 3.0"),
    ("shell_heel_damping_Ns_per_m", -1.0, "mount_layer.shell_heel_damping_Ns_per_m"),
    ("shell_toe_damping_Ns_per_m", float("nan"), "mount_layer.shell_toe_damping_Ns_per_m"),
    ("shell_anchor_fraction", 0.5, "mount_layer.shell_anchor_fraction = 0.5"),
])
def test_bad_mount_layers_are_refused_naming_the_field(field, value, message):
    with pytest.raises(ValueError, match=message):
        MountLayer(**{field: value})


def test_mount_layer_resolves_by_name_and_as_itself():
    assert resolve("mounts") is MOUNTS
    custom = MountLayer("mine", modulus_Pa=3e6)
    assert resolve(custom) is custom
    with pytest.raises(ValueError, match="mounts"):
        resolve("mount")


@pytest.mark.parametrize("hysteresis", [0.0, 0.1])
def test_a_copy_of_a_mounted_model_continues_bit_identically(hysteresis):
    """The mounts' groove and gear joints' warm starts travel with the copy (solver_state), with
    the joints' friction sliders too: deepcopy and pickle continue bit for bit while the foot rolls."""
    import copy
    import pickle
    model = FootModel(pylon="servo", sole_layer="mounts", fidelity="fast", hysteresis=hysteresis)
    model.place(0.2)
    model.set_pylon_force((0.0, -600.0))
    for _ in range(10):
        model.step(0.01)
    twins = [copy.deepcopy(model), pickle.loads(pickle.dumps(model))]
    for k in range(30):
        runs = []
        for m in [model] + twins:
            m.set_pylon_angle(0.2 - 0.01 * k)
            runs.append(m.step(0.01))
        a = runs[0]
        for b in runs[1:]:
            assert (b.grf_vertical_N, b.grf_horizontal_N, b.cop_x_m, b.ankle_m) == \
                (a.grf_vertical_N, a.grf_horizontal_N, a.cop_x_m, a.ankle_m), k
    assert a.in_contact and a.grf_vertical_N > 500.0


def _dashpots(model):
    return model.assembly.dashpots


@pytest.mark.parametrize("fidelity", ["thesis", "standard", "fast"])
def test_the_shell_dashpots_join_the_ankle_to_a_heel_and_a_toe_segment(fidelity):
    """Two dashpots (stiffness 0) from the pylon's ankle to the bodies of sr24 and sr15, the
    shipped foot's sole segments nearest 10 % of the sole's length in from each end, at the
    bodies' centres of mass, at every preset, 450 N·s/m at the heel and 1000 at the toe, each
    body carrying 60 g of the shell at its centre (its moment unchanged); the thesis' foot and
    a layer with no shell damping have none."""
    model = FootModel(pylon="servo", fidelity=fidelity)
    dashpots = model.settings.dashpots
    assert [d.segment for d in dashpots] == ["sr24", "sr15"]
    geo = model.settings.geometry
    springs = _dashpots(model)
    assert len(springs) == 2 and all(sp in model.space.constraints for sp in springs)
    for spring, d in zip(springs, dashpots):
        assert spring.a is model.assembly.base and spring.b is model.assembly.bodies[geo.segment(d.segment).body]
        assert spring.stiffness == 0.0 and spring.damping == d.damping_Ns_per_m
        assert tuple(spring.anchor_b) == pytest.approx((0.0, 0.0), abs=1e-12)   # the body's centre of mass
        pa, pb = spring.a.local_to_world(spring.anchor_a), spring.b.local_to_world(spring.anchor_b)
        assert (pb - pa).length == pytest.approx(spring.rest_length, abs=1e-9)   # as built: no force
        # the anchors follow the foot's placement: the ankle and the body's centre, as placed
        assert tuple(pb) == pytest.approx(tuple(model.assembly.bodies[geo.segment(d.segment).body]
                                                .local_to_world(spring.anchor_b)))
    assert [d.damping_Ns_per_m for d in dashpots] == [450.0, 1000.0]
    for d in dashpots:
        rb, body = geo.bodies[d.body], model.assembly.bodies[d.body]
        assert d.mass_kg == 0.06 and body.mass == pytest.approx(rb.mass_kg + 0.06, rel=1e-12)
        assert body.moment == rb.moment_kg_m2
    ideal = FootModel(pylon="servo", fidelity=fidelity, configuration="ideal")
    assert model.total_mass_kg == pytest.approx(ideal.total_mass_kg + 0.12 + sum(m.mass_kg for m in model.settings.mounts))
    assert _dashpots(FootModel(pylon="servo", fidelity=fidelity, configuration="ideal")) == []
    assert FootModel(sole_layer="mounts-only").settings.dashpots == ()


def test_a_layer_is_its_configuration_only_with_all_its_parameters():
    """The mounts without the dashpots, by any name, are no longer the realistic foot: a custom
    foot, which runs the preset's own solver iterations; the shipped layer under another name is."""
    assert FootModel(sole_layer="mounts-only").configuration == "custom"
    assert FootModel(sole_layer=MountLayer("mounts", shell_heel_damping_Ns_per_m=0.0)).configuration == "custom"
    assert FootModel(sole_layer=MountLayer("mine")).configuration == "realistic"
    assert FootModel(sole_layer="mounts-only").settings.iterations == 10
    assert FootModel(sole_layer=MountLayer("mine")).settings.iterations == 7


def test_the_shell_dashpots_change_no_static_equilibrium():
    """Stiffness 0: standing at rest under 700 N with lossless joints on a frictionless ground,
    the laminas deflect as without them (every body's place relative to the pylon to 5 µm,
    against millimetres of deflection; 1-2 µm is where the settling stops either way; the foot as a whole may come to rest a little elsewhere
    on the ground). With friction the ground can hold a horizontal prestress between the heel
    and the toe that the transient left (24 µm apart here), and with the hysteresis the rest
    pose depends on the path within the friction's band: the dashpots change both paths. Without
    gravity: the shell's 120 g at the dashpots' ends weighs 1.2 N, which does move the pose."""
    poses = []
    for layer in ("mounts", "mounts-only"):
        model = FootModel(pylon="servo", fidelity="fast", hysteresis=0.0, sole_layer=layer, ground_friction=0.0,
                          gravity=False)
        model.place(0.1)
        model.set_pylon_force((0.0, -700.0))
        for _ in range(40):
            model.step(0.01)
        model.settle(max_time_s=2.0, speed_tolerance_m_s=1e-5, drag_rate_per_s=50.0)
        base = model.assembly.base
        poses.append(np.array([base.world_to_local(b.position) for b in model.assembly.bodies]))
    assert np.abs(poses[0] - poses[1]).max() < 5e-6


@pytest.mark.parametrize("pylon", ["servo", "clamped"])
def test_the_shell_dashpots_damping_limit_is_the_bodies_and_binds_the_step(pylon):
    """The dashpots' damping limit (c·dt·κ < 1.5, κ along the line from pymunk's bodies as built;
    a kinematic, clamped base adds no inverse mass) is above every preset's step at the default 450 / 1000 N·s/m and 60 g,
    and sets the step at 2000 N·s/m, saying so."""
    from footenv.chain.stability import DAMPING_NUMBER

    def limit_of(model):
        worst = 0.0
        for spring in _dashpots(model):
            pa, pb = spring.a.local_to_world(spring.anchor_a), spring.b.local_to_world(spring.anchor_b)
            n = (pa - pb).normalized()
            kappa = sum(1.0 / body.mass + (r.cross(n)) ** 2 / body.moment
                        for body, r in ((spring.a, pa - spring.a.position), (spring.b, pb - spring.b.position))
                        if body.body_type == pymunk.Body.DYNAMIC)
            worst = max(worst, spring.damping * kappa)
        return DAMPING_NUMBER / worst

    for fidelity in ("thesis", "standard", "fast"):
        model = FootModel(pylon=pylon, fidelity=fidelity)
        assert model.settings.physics_step_s < limit_of(model)
    stiff = FootModel(pylon=pylon, fidelity="fast", sole_layer=MountLayer("stiff", shell_heel_damping_Ns_per_m=2000.0,
                                                                                shell_toe_damping_Ns_per_m=2000.0,
                                                                                shell_mass_kg=0.0))
    assert stiff.settings.physics_step_s == pytest.approx(limit_of(stiff), rel=1e-9)
    assert "dashpots" in stiff.settings.step_reason


@pytest.mark.parametrize("which, rms, peak", [("shipped", 0.85, 0.75), ("brisk", 0.5, 0.5)])
def test_the_shell_dashpots_damp_the_chatter(which, rms, peak):
    """SYNTHETIC stances at standard, 7 solver iterations both: the residual of (GRF − load)
    above 30 Hz falls against the mounts alone, RMS / peak % BW: shipped 0.115 / 0.60 against
    0.149 / 0.92, brisk 0.266 / 1.09 against 0.625 / 3.06."""
    from footenv.stance.stances import synthetic_brisk_stance
    stance = None if which == "shipped" else synthetic_brisk_stance()
    with_shell = highpass_residual(replay("contact", stance))
    without = highpass_residual(replay("contact", stance, sole_layer="mounts-only", solver={"iterations": 7}))
    assert with_shell["rms_percent_bw"] < rms * without["rms_percent_bw"]
    assert with_shell["peak_percent_bw"] < peak * without["peak_percent_bw"]


def test_a_dashpot_on_the_base_body_is_refused():
    """A sole segment that is part of the base's body cannot hold a dashpot from the base."""
    from footenv.chain.mounts import shell_dashpots
    import dataclasses
    geo = build_geometry(load_design("variflex"))
    fake = dataclasses.replace(geo, segments=[dataclasses.replace(s, body=0) if s.name == "sr24" else s
                                              for s in geo.segments])
    with pytest.raises(ValueError, match="sr24, which is part of the base's body"):
        shell_dashpots(fake, MOUNTS, (0.0, 0.1))
