"""The named foot configurations: the realistic default and the thesis' idealized foot.

The default foot (``configuration="realistic"``: laminate hysteresis 0.1 and compliant heel and
toe mounts) must dissipate and must not ring; ``configuration="ideal"`` is the lossless bare
foot of the thesis, which rings. Every face takes the default and the named alternative.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from footenv.chain.configurations import CONFIGURATIONS, DEFAULT_CONFIGURATION, configured
from footenv.model import FootModel
from footenv.protocols.quasistatic import run_quasistatic

STEP_S = 1e-3
LOAD_N = 800.0


def _standing_grf(**kwargs) -> np.ndarray:
    """Vertical GRF per 1 ms step on the servo pylon: a 0.2 s ramp to 800 N, then held 0.31 s."""
    model = FootModel("variflex", pylon="servo", **kwargs)
    model.place(0.0)
    grf = []
    for i in range(510):
        model.set_pylon_force((0.0, -LOAD_N * min(1.0, (i + 1) * STEP_S / 0.2)))
        grf.append(model.step(STEP_S).grf_vertical_N)
    return np.asarray(grf)


def test_the_default_is_the_realistic_foot_and_ideal_is_the_thesis_foot():
    default = FootModel("variflex", pylon="servo")
    assert DEFAULT_CONFIGURATION == "realistic"
    assert default.configuration == "realistic"
    assert default.hysteresis == CONFIGURATIONS["realistic"].hysteresis == 0.1
    assert default.sole_layer.name == "mounts" and len(default.settings.mounts) > 0
    assert default.joint_friction_Nm is not None and (default.joint_friction_Nm > 0).all()
    ideal = FootModel("variflex", pylon="servo", configuration="ideal")
    assert ideal.configuration == "ideal"
    assert ideal.hysteresis == 0.0 and ideal.sole_layer is None and ideal.joint_friction_Nm is None
    # an explicit value overrides the configuration, and the model says it is no longer a named one
    mixed = FootModel("variflex", pylon="servo", configuration="ideal", hysteresis=0.2)
    assert mixed.hysteresis == 0.2 and mixed.sole_layer is None and mixed.configuration == "custom"
    # the same values given one by one are the named configuration
    assert FootModel("variflex", pylon="servo", hysteresis=0.0, sole_layer=None).configuration == "ideal"


def test_no_ground_means_no_sole_layer_but_the_hysteresis_stays():
    model = FootModel("variflex", ground=False)
    assert model.sole_layer is None and model.hysteresis == 0.1 and model.configuration == "realistic"
    assert configured("realistic", sole=False) == (0.1, "none")


@pytest.mark.parametrize("bad", ["thesis", "", None, 3, "Realistic"])
def test_an_unknown_configuration_is_refused_naming_the_allowed_ones(bad):
    with pytest.raises(ValueError, match=r"configuration = .*allowed: realistic, ideal"):
        FootModel("variflex", configuration=bad)


def test_the_default_foot_does_not_ring_and_the_ideal_one_does():
    """Ten consecutive 1 ms GRF readings 0.3 s after a 0.2 s ramp to 800 N span at most 2 % of
    the load on the default foot; the thesis' lossless foot swings by more."""
    default = _standing_grf(fidelity="fast")
    ideal = _standing_grf(fidelity="fast", configuration="ideal")
    span_default = np.ptp(default[500:510]) / LOAD_N
    span_ideal = np.ptp(ideal[500:510]) / LOAD_N
    assert span_default <= 0.02 < span_ideal
    assert default[-1] == pytest.approx(LOAD_N, rel=0.02)      # and it carries the load


def test_the_default_bench_test_unloads_and_shows_its_loop():
    """``footenv quasistatic --test heel20 --json F`` with defaults: the unloading branch and a
    loop of positive area; the ideal foot has none."""
    result = run_quasistatic("heel20", fidelity="fast", points=3)
    assert result.configuration == "realistic" and result.hysteresis == 0.1
    assert len(result.unloading_force_N) == 4 and result.unloading_force_N[-1] == 0.0
    assert result.hysteresis_percent > 0.5
    assert 0.0 <= result.unloading_deflection_m[-1] < 0.5e-3
    ideal = run_quasistatic("heel20", method="fixed-point", fidelity="fast", points=3, configuration="ideal")
    assert ideal.unloading_force_N == [] and ideal.hysteresis_percent == 0.0 and ideal.hysteresis == 0.0


def test_replay_reports_its_configuration_and_counts_the_friction(tmp_path):
    out = tmp_path / "r.json"
    subprocess.run([sys.executable, "-m", "footenv", "replay", "--fidelity", "fast", "--json", str(out)],
                   check=True, capture_output=True, text=True)
    data = json.loads(out.read_text())
    assert data["configuration"] == "realistic" and data["hysteresis"] == 0.1
    assert data["sole_layer"]["name"] == "mounts"
    energy = data["energy"]
    assert energy["friction_loss_J"] > 0.0 and energy["energy_return"] < 0.99
    for key in ("grf_vertical_N", "applied_vertical_N", "body_weight_N", "control_step_s", "deflection_m"):
        assert key in data


def test_the_environment_and_the_fmu_default_to_the_realistic_foot():
    import gymnasium as gym
    import footenv  # noqa: F401

    env = gym.make("footenv/FootStance-v0", fidelity="fast")
    try:
        env.reset(seed=0)
        model = env.unwrapped.model
        assert model.configuration == "realistic" and model.sole_layer.name == "mounts"
    finally:
        env.close()
    env = gym.make("footenv/FootStance-v0", fidelity="fast", configuration="ideal")
    try:
        env.reset(seed=0)
        assert env.unwrapped.model.configuration == "ideal"
    finally:
        env.close()
    from footenv.fmu.interface import start_values
    values = start_values()
    assert (values["hysteresis"], values["sole_layer"]) == (0.1, "mounts")


@pytest.mark.slow
@pytest.mark.parametrize("test", ["heel20", "heel10", "toe10", "toe20"])
def test_every_default_bench_test_reaches_its_points_and_shows_a_loop(test):
    """The default foot's friction makes a plate press path-dependent: each of the ten points up
    and down is still reached within the tolerance (0.5 % of the test's largest force), with a
    loop of positive area and the ideal foot's curve within the friction band."""
    result = run_quasistatic(test, fidelity="fast")
    fmax = result.target_force_N[-1]
    for got, want in zip(result.force_N, result.target_force_N):
        assert got == pytest.approx(want, abs=0.005 * fmax)
    assert len(result.unloading_force_N) == len(result.force_N)
    assert 0.5 < result.hysteresis_percent < 10.0
    ideal = run_quasistatic(test, fidelity="fast", configuration="ideal")
    # the friction stiffens the loading branch by at most its band: within 5 % of the ideal's travel
    assert result.deflection_m[-1] == pytest.approx(ideal.deflection_m[-1], rel=0.05)


def test_the_default_foot_weighs_its_mounts_and_the_ground_carries_them():
    """The mounts' foam and the shell's mass at the dashpots are mass the foot carries: the
    model's total mass counts them, and at rest the ground carries the load plus that whole weight."""
    ideal = FootModel("variflex", pylon="servo", configuration="ideal")
    default = FootModel("variflex", pylon="servo")
    mounts_kg = sum(m.mass_kg for m in default.settings.mounts)
    shell_kg = sum(d.mass_kg for d in default.settings.dashpots)
    assert mounts_kg > 0.05 and shell_kg == pytest.approx(0.12)
    assert default.total_mass_kg == pytest.approx(ideal.total_mass_kg + mounts_kg + shell_kg, rel=1e-12)
    default.place(0.0)
    default.set_pylon_force((0.0, -LOAD_N))
    rest = default.settle()
    weight = default.total_mass_kg * default.gravity_m_s2
    assert rest.sensors.grf_vertical_N == pytest.approx(LOAD_N + weight, rel=2e-3)


@pytest.mark.slow
def test_the_realistic_foot_runs_fewer_iterations_at_standard_and_fast_and_still_matches_the_reference():
    from footenv.benchmarks.accuracy import REFERENCE_FIDELITY, REFERENCE_SOLVER, replay_accuracy
    from footenv.benchmarks.speed import truncated_stance
    from footenv.protocols.replay import replay
    from footenv.stance import load_stance

    realistic = CONFIGURATIONS["realistic"]
    assert FootModel("variflex").iterations == realistic.preset_iterations("standard") < 10
    assert FootModel("variflex", fidelity="fast").iterations == realistic.preset_iterations("fast") < 10
    # given iterations, another preset or a custom foot keep theirs
    assert FootModel("variflex", iterations=10).iterations == 10
    assert FootModel("variflex", fidelity="thesis").iterations == 10
    assert FootModel("variflex", hysteresis=0.2).iterations == 10
    # ... and so does the preset's chain or step changed: only the preset's own numerics were checked at 7
    for changed in ({"reduced_joints": {"keel": 7, "heel": 4}}, {"rotary_inertia_shift": None},
                    {"step_safety": 0.4}, {"physics_step_s": 1e-5}, {"inertia_scale": 3.0},
                    {"pivot_correction_s": 0.01}):
        assert FootModel("variflex", **changed).iterations == 10, changed
    # the preset's accuracy budget (0.5 % BW gait-band GRF, 2 % of the peak deflection) holds
    # at the fewer iterations
    # (1 % BW and 5 % at fast), against the reference solver's 40 at a quarter of the step
    stance = truncated_stance(load_stance(), 0.5)
    reference = replay("contact", stance, fidelity=REFERENCE_FIDELITY, solver=REFERENCE_SOLVER)
    for fidelity, grf_budget, deflection_budget in (("standard", 0.5, 2.0), ("fast", 1.0, 5.0)):
        accuracy = replay_accuracy(replay("contact", stance, fidelity=fidelity), reference)
        assert accuracy["grf_rms_percent_bw"] < grf_budget, fidelity
        assert accuracy["deflection_rms_percent"] < deflection_budget, fidelity


@pytest.mark.parametrize("fidelity", ["thesis", "standard", "fast"])
def test_the_default_foot_carries_a_running_stance_at_every_preset(fidelity):
    # 2.5 BW in 0.23 s, the pylon turning 0.85 rad: no divergence, the GRF balances the load
    # and the foot's weight over the stance, and the friction takes a share of the work
    from footenv.protocols.replay import replay
    from footenv.stance import synthetic_running_stance

    result = replay("contact", synthetic_running_stance(), fidelity=fidelity)
    grf = np.asarray(result.grf_vertical_N)
    assert np.all(np.isfinite(grf))
    assert grf.max() > 2.3 * result.body_weight_N
    assert result.metrics["grf_vertical_mean_ratio_with_weight"] == pytest.approx(1.0, abs=0.02)
    assert result.energy["friction_loss_J"] > 0.0
    assert 0.8 < result.energy["energy_return"] < 1.0


def test_the_bench_records_the_iterations_the_default_foot_ran():
    from footenv.benchmarks.speed import _default_foot_iterations, _default_foot_pivot_correction
    from footenv.chain.fidelity import PRESETS

    for name, preset in PRESETS.items():
        expected = CONFIGURATIONS[DEFAULT_CONFIGURATION].preset_iterations(name) or preset.iterations
        assert _default_foot_iterations(name) == expected
        assert _default_foot_pivot_correction(name) == CONFIGURATIONS[DEFAULT_CONFIGURATION].pivot_correction_s


def _solved_order(space) -> list:
    """The constraints in the order Chipmunk holds (and solves) them."""
    from pymunk._chipmunk_cffi import ffi, lib

    pointers = []
    lib.cpSpaceEachConstraint(space._space, lib.ext_cpSpaceConstraintIteratorFunc, ffi.new_handle(pointers))
    by_pointer = {c._constraint: c for c in space.constraints}
    return [by_pointer[p] for p in pointers]


def test_every_foot_but_the_ideal_one_solves_its_pivots_last_with_a_short_correction_time():
    # (and the shell's dashpots first: Chipmunk solves constraints in the order they were added)
    import math

    from footenv.chain.configurations import MIN_PIVOT_CORRECTION_S, PIVOT_CORRECTION_S

    chipmunk_default = 0.9 ** 60          # Chipmunk's error bias: 10 % of a gap per 1/60 s (in floats)
    for kwargs, tau in (({}, PIVOT_CORRECTION_S), ({"hysteresis": 0.2}, PIVOT_CORRECTION_S),
                        ({"configuration": "ideal"}, None), ({"pivot_correction_s": None}, None),
                        ({"configuration": "ideal", "pivot_correction_s": 0.01}, 0.01)):
        model = FootModel("variflex", pylon="servo", fidelity="fast", **kwargs)
        pivots = model.assembly.pivots
        assert model.pivot_correction_s == tau, kwargs
        expected = chipmunk_default if tau is None else math.exp(-1.0 / tau)
        assert all(p.error_bias == pytest.approx(expected, rel=1e-5) for p in pivots), kwargs
        for order in (list(model.assembly.space.constraints), _solved_order(model.assembly.space)):
            assert (order[-len(pivots):] == pivots) == (tau is not None), kwargs
            dashpots = model.assembly.dashpots
            if dashpots:                  # the shell's dashpots first, where the foot has them
                assert (order[:len(dashpots)] == dashpots) == (tau is not None), kwargs
    # the order Chipmunk solves is the order pymunk lists (and pickles), at every pylon
    for pylon in ("servo", "free", "clamped"):
        space = FootModel("variflex", pylon=pylon).assembly.space
        assert _solved_order(space) == list(space.constraints), pylon
    for bad in (0.5 * MIN_PIVOT_CORRECTION_S, 0.0, -1.0, float("nan"), "fast"):
        with pytest.raises(ValueError, match="pivot_correction_s"):
            FootModel("variflex", pivot_correction_s=bad)


@pytest.mark.parametrize("tau, closes", [(CONFIGURATIONS["realistic"].pivot_correction_s, True), (None, False)])
def test_a_gap_opened_at_a_pivot_closes_within_a_few_correction_times(tau, closes):
    # a segment pushed 0.3 mm off its pivot, the foot free of loads: 10 ms later the gap is
    # e^(-10/1.5) of it with the default correction, and still most of it with Chipmunk's
    model = FootModel("variflex", pylon="clamped", fidelity="fast", gravity=False, ground=False,
                      pivot_correction_s=tau)
    body = model.assembly.bodies[5]
    body.position = (body.position.x, body.position.y + 3e-4)
    opened = model.assembly.joint_separation_max_m()
    assert opened == pytest.approx(3e-4, rel=0.05)
    for _ in range(10):
        model.step(1e-3)
    left = model.assembly.joint_separation_max_m() / opened
    assert (left < 0.01) if closes else (left > 0.5), left


@pytest.mark.parametrize("fidelity", ["standard", "fast"])
def test_a_fast_heel_strike_keeps_the_default_foot_together(fidelity):
    # 2000 N within 10 ms on the heel (pylon at +0.3 rad, turning 0.6 rad in 0.2 s): the default
    # foot's pivots stay within a tenth of the divergence tolerance (0.03 mm of 0.907 at fast);
    # with Chipmunk's correction and order and the preset's 10 iterations (the default foot
    # before the pivot correction) it came apart
    from footenv.model import SimulationDiverged

    def largest_gap(**kwargs) -> tuple[float, float]:
        model = FootModel("variflex", pylon="servo", fidelity=fidelity, **kwargs)
        model.place(0.3)
        gaps = []
        for i in range(200):
            model.set_pylon_angle(0.3 - 0.6 * (i + 1) / 200)
            model.set_pylon_force((0.0, -2000.0 * min(1.0, (i + 1) / 10)))
            model.step(1e-3)
            gaps.append(model.assembly.joint_separation_max_m())
        return max(gaps), model.settings.divergence_tolerance_m

    gap, tolerance = largest_gap()
    assert gap < tolerance / 10
    if fidelity == "fast":            # a correction given: the preset's 10 iterations
        assert FootModel("variflex", fidelity="fast", pivot_correction_s=None).iterations == 10
    without = dict(pivot_correction_s=None) if fidelity == "fast" else dict(pivot_correction_s=None, iterations=7)
    try:                              # without it: apart, or 5× as far
        assert largest_gap(**without)[0] > 5 * gap
    except SimulationDiverged as error:
        assert "drifted" in str(error)
