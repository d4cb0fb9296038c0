"""The numerical defaults stay within the accuracy row of the benchmark: against
the most accurate configuration (a quarter of the stability limit, 40 solver
iterations, contacts read every substep), the contact replay's GRF is within 1 %
and the marker deflections within 2 % of their peaks. A future speed change that
trades accuracy away fails here."""

import pytest

from footenv.bench import REFERENCE, replay_error, truncated_stance
from footenv.model import FootModel
from footenv.protocols.replay import replay
from footenv.stance import load_stance


@pytest.mark.slow
def test_default_settings_are_within_the_accuracy_row():
    # the whole reference stance, as in the benchmark's accuracy row
    stance = load_stance()
    solver = {k: REFERENCE[k] for k in ("step_safety", "iterations", "contact_samples")}
    reference = replay("contact", stance, solver=solver)
    default = replay("contact", stance)
    assert default.physics_step_s > reference.physics_step_s      # they really differ
    err = replay_error(default, reference)
    assert err.grf_error_percent < 1.0
    assert err.deflection_error_percent < 2.0
    # and the error measure itself sees a coarser configuration
    coarse = replay("contact", truncated_stance(stance, 0.3), solver={"iterations": 2, "step_safety": 0.95})
    short_reference = replay("contact", truncated_stance(stance, 0.3), solver=solver)
    assert replay_error(coarse, short_reference).deflection_error_percent > err.deflection_error_percent


def test_solver_defaults_live_in_one_place():
    model = FootModel("variflex")
    assert model.iterations == FootModel.SOLVER_DEFAULTS["iterations"]
    assert model.contact_samples == FootModel.SOLVER_DEFAULTS["contact_samples"]
    assert model.physics_step_s == pytest.approx(
        FootModel.SOLVER_DEFAULTS["step_safety"] * model.stability.stable_step_limit_s)
