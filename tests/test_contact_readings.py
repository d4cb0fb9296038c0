"""The contact-impulse readings against the momentum balance, measured: the bound that
``Sensors`` documents for ``in_contact``, the COP and the pylon moment, which still come from
the substeps' contact impulses (``footenv.physics.sensing.IMPULSE_READING_BOUND``)."""

import numpy as np
import pytest

from footenv.model import FootModel
from footenv.physics.sensing import IMPULSE_READING_BOUND
from footenv.protocols.stance_task import StanceTask


def _deviations(fidelity: str, control_step_s: float) -> np.ndarray:
    """Per loaded step of the shipped stance (GRF above 20 % BW): |impulse reading − balance| / |GRF|."""
    task = StanceTask(control_step_s=control_step_s)
    model = FootModel("variflex", pylon="servo", contact_samples=None, fidelity=fidelity)
    task.initialize_episode(model)
    out = []
    for k in range(task.n_steps):
        task.before_step(model, k, task.reference_pylon_angle_rad(task.step_middle_s(k)))
        s = model.step(control_step_s)
        acc = model.assembly.contacts.last
        force = np.hypot(s.grf_horizontal_N, s.grf_vertical_N)
        if acc.contact_dt > 0.0 and force > 0.2 * task.body_weight_N:
            reading = -acc.ground[:2] / acc.contact_dt
            out.append(np.abs(reading - (s.grf_horizontal_N, s.grf_vertical_N)).max() / force)
    return np.array(out)


@pytest.mark.parametrize("fidelity", ["standard", "fast"])
def test_the_impulse_reading_stays_within_its_documented_bound(fidelity):
    """Every substep read (contact_samples=None), 10 ms steps: the median step agrees with the
    momentum balance to 1e-6 of the force, the worst within IMPULSE_READING_BOUND's figure."""
    d = _deviations(fidelity, 0.01)
    assert d.size > 80
    assert np.median(d) < 1e-6
    assert d.max() <= IMPULSE_READING_BOUND["10 ms"], f"{100 * d.max():.3f} % of the force"


def test_short_steps_have_a_larger_worst_case_which_is_documented():
    """1 ms steps hold ~10 times fewer substeps, so one arbiter's stale impulse weighs more in
    the step's mean: a few single steps reach several per cent, the bound says so."""
    d = _deviations("fast", 0.001)
    assert np.median(d) < 1e-6
    assert np.percentile(d, 99) < 0.03         # documented: 99 % of the 1 ms steps within 2.3 %
    assert d.max() <= IMPULSE_READING_BOUND["1 ms"], f"{100 * d.max():.3f} % of the force"
