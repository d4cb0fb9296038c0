"""The model's pieces: one settings object, one sentinel, one drag limit, readouts in plain numbers."""

from __future__ import annotations

import numpy as np
import pytest

from footenv.chain.configurations import CONFIGURATIONS
from footenv.chain.fidelity import PRESETS
from footenv.model import MAX_DRAG_RATE_PER_S, PRESET, FootModel, ModelSettings
from footenv.protocols.quasistatic import _Bench, bench_test


@pytest.mark.parametrize("name", list(PRESETS))
def test_the_preset_sentinel_and_its_older_spellings_take_the_presets_values(name):
    preset = PRESETS[name]
    for options in ({}, {"step_safety": PRESET, "iterations": PRESET, "contact_samples": PRESET},
                    {"step_safety": None, "iterations": None, "contact_samples": "default"}):
        model = FootModel(fidelity=name, configuration="ideal", **options)
        assert (model.iterations, model.contact_samples) == (preset.iterations, preset.contact_samples)
        # the realistic foot (the default) takes its configuration's iterations where it names them
        default = FootModel(fidelity=name, **options)
        assert default.iterations == (CONFIGURATIONS["realistic"].preset_iterations(name) or preset.iterations)
        assert model.physics_step_s == ModelSettings.resolve(fidelity=name).physics_step_s
    assert FootModel(fidelity=name, contact_samples=None).contact_samples is None   # every substep


def test_a_model_built_from_its_settings_steps_bit_identically():
    settings = ModelSettings.resolve(pylon="servo", fidelity="fast")
    a, b = FootModel(pylon="servo", fidelity="fast"), FootModel.from_settings(settings)
    for m in (a, b):
        m.place(0.05)
        m.set_pylon_force((-20.0, -600.0))
    for _ in range(10):
        sa, sb = a.step(0.005), b.step(0.005)
        assert (sa.grf_vertical_N, sa.cop_x_m) == (sb.grf_vertical_N, sb.cop_x_m)
        assert np.array_equal(sa.joint_angles_rad, sb.joint_angles_rad)


@pytest.mark.parametrize("physics_step_s", [None, 2e-6])
def test_the_bench_model_steps_at_the_intended_foots_physics_step(physics_step_s):
    """The bench's model has stiffer joints (drag compensation) but the intended foot's step."""
    bench = _Bench(bench_test("heel20"), 0.005, 1.0, 1e-4, 0.005, 12)
    fidelity = PRESETS["standard"]
    bench.build("variflex", None, None, None, False, physics_step_s, None, fidelity)
    intended = ModelSettings.resolve("variflex", fidelity=fidelity, pylon="clamped", gravity=False, ground=False,
                                     physics_step_s=physics_step_s)
    assert bench.model.physics_step_s == intended.physics_step_s
    assert bench.model.drag_rate_per_s * bench.model.physics_step_s <= 0.01


def test_drag_rates_above_the_one_limit_are_refused_everywhere():
    too_much = MAX_DRAG_RATE_PER_S * 1.01
    with pytest.raises(ValueError, match="drag_rate_per_s = .*: must be <= 700"):
        FootModel(drag_rate_per_s=too_much)
    model = FootModel()
    for call in (lambda: model.set_drag_rate(too_much), lambda: model.settle(drag_rate_per_s=too_much)):
        with pytest.raises(ValueError, match="must be <= 700"):
            call()
    model.set_drag_rate(MAX_DRAG_RATE_PER_S)      # the limit itself is allowed


def test_settle_reports_rest_as_a_typed_result():
    model = FootModel(pylon="servo", fidelity="fast")
    model.place(0.0)
    model.set_pylon_force((0.0, -500.0))
    rest = model.settle(max_time_s=2.0)
    assert rest.settled and rest.max_speed_m_s < 1e-5 and 0.0 < rest.time_s <= 2.0
    weight = model.total_mass_kg * 9.81
    assert rest.sensors.grf_vertical_N == pytest.approx(500.0 + weight, rel=0.01)
    assert rest.sensors.extra == {}


def test_outline_is_the_contact_capsules_in_world_coordinates():
    model = FootModel(pylon="servo", sole_layer="shoe")
    model.place(0.1)
    model.set_pylon_force((0.0, -400.0))
    model.step(0.01)
    o = model.outline()
    n = len(model.geometry.segments)
    assert np.array_equal(o.capsules_m[:n], model.segment_endpoints())
    assert len(o.names) == n + len(model.pads) and o.pad_blocks_m.shape == (len(model.pads), 2, 2)
    radii = [seg.thickness_m / 2 for seg in model.geometry.segments]
    assert np.allclose(o.radii_m[:n], radii, rtol=1e-15)
    lowest = min(float(np.min(o.capsules_m[i, :, 1])) - o.radii_m[i] for i in range(len(o.names)))
    assert lowest == pytest.approx(0.0, abs=2e-3)          # the shoe stands on the ground
    bottom, top = o.pylon_axis_m
    assert top[1] > bottom[1] + 0.2                        # the pylon stands up from the foot


def test_to_design_inverts_to_world_on_the_moving_foot():
    model = FootModel(pylon="servo")
    model.place(0.2)
    model.set_pylon_force((-50.0, -700.0))
    model.step(0.02)
    seg = model.geometry.segments[-1]
    world = model.to_world(seg.name, seg.b)
    assert np.allclose(model.to_design(seg.name, world), seg.b, atol=1e-12)
    assert world != pytest.approx(tuple(seg.b), abs=1e-3)   # the foot moved
