"""The presets stay within their accuracy targets in the gait band: against the thesis
chain at the reference solver settings (a quarter of the stability limit, 40 solver
iterations, contacts read every substep), on the contact replay of the shipped
stance, the vertical GRF, the marker deflections and the COP differ by at most the
issue's targets (BENCHMARKS.md has the whole table). A later speed change that trades
accuracy away fails here."""

import pytest

from footenv.chain.configurations import CONFIGURATIONS

from footenv.benchmarks.accuracy import REFERENCE_FIDELITY, REFERENCE_SOLVER, replay_accuracy
from footenv.benchmarks.speed import truncated_stance
from footenv.chain.fidelity import PRESETS
from footenv.model import FootModel
from footenv.protocols.replay import replay
from footenv.stance import load_stance

# preset: (vertical GRF RMS [% BW], marker deflection RMS [% of peak], COP RMS [% foot])
TARGETS = {"standard": (0.5, 2.0, 0.5), "fast": (1.0, 5.0, 2.0)}


@pytest.fixture(scope="module")
def reference():
    return replay("contact", load_stance(), fidelity=REFERENCE_FIDELITY, solver=REFERENCE_SOLVER)


@pytest.mark.slow
@pytest.mark.parametrize("fidelity", list(TARGETS))
def test_preset_is_within_its_gait_band_targets(reference, fidelity):
    result = replay("contact", load_stance(), fidelity=fidelity)
    assert result.physics_step_s > 2 * reference.physics_step_s        # they really differ
    acc = replay_accuracy(result, reference)
    grf, deflection, cop = TARGETS[fidelity]
    assert acc["grf_rms_percent_bw"] < grf
    assert acc["deflection_rms_percent"] < deflection
    assert acc["cop_rms_percent_foot"] < cop


@pytest.mark.slow
def test_the_error_measure_sees_a_coarse_configuration(reference):
    # two solver iterations at 0.95 of the stability limit, with Chipmunk's slow pivot correction
    # (the default's holds the chain's shape even at two: 2.0× instead): the same measure must see it
    stance = truncated_stance(load_stance(), 0.4)
    short_reference = replay("contact", stance, fidelity=REFERENCE_FIDELITY, solver=REFERENCE_SOLVER)
    good = replay("contact", stance, fidelity="thesis")
    coarse = replay("contact", stance, fidelity="thesis",
                    solver={"iterations": 2, "step_safety": 0.95, "pivot_correction_s": None})
    assert (replay_accuracy(coarse, short_reference)["deflection_rms_percent"]
            > 2 * replay_accuracy(good, short_reference)["deflection_rms_percent"])


@pytest.mark.parametrize("name", list(PRESETS))
def test_solver_settings_come_from_the_preset(name):
    preset = PRESETS[name]
    model = FootModel("variflex", fidelity=name)
    # the realistic foot (the default) runs its own iterations where it names them
    assert model.iterations == (CONFIGURATIONS["realistic"].preset_iterations(name) or preset.iterations)
    assert FootModel("variflex", fidelity=name, configuration="ideal").iterations == preset.iterations
    assert model.contact_samples == preset.contact_samples
    assert model.physics_step_s == pytest.approx(
        min(preset.step_safety * model.stability.stable_step_limit_s, model.stability.damping_step_limit_s,
            model.sole_step_limit_s))
