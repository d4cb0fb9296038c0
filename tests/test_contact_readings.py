"""The contact-impulse readings against the momentum balance, measured: the bound that
``Sensors`` documents for ``in_contact``, the COP and the pylon moment, which still come from
the substeps' contact impulses (``footenv.physics.sensing.IMPULSE_READING_BOUND``)."""

import numpy as np
import pytest

from footenv.model import FootModel
from footenv.physics.sensing import IMPULSE_READING_BOUND
from footenv.protocols.stance_task import StanceTask


def _deviations(fidelity: str, control_step_s: float, **model_kw) -> np.ndarray:
    """Per loaded step of the shipped stance (GRF above 20 % BW): |impulse reading − balance| / |GRF|."""
    task = StanceTask(control_step_s=control_step_s)
    model = FootModel("variflex", pylon="servo", contact_samples=None, fidelity=fidelity, **model_kw)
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
@pytest.mark.parametrize("configuration", ["realistic", "ideal"])
def test_the_impulse_reading_agrees_with_the_momentum_balance(fidelity, configuration):
    """Every substep read (contact_samples=None), 10 ms steps: every loaded step agrees with the
    momentum balance to IMPULSE_READING_BOUND (1e-6) of the force, re-touching arbiters included."""
    d = _deviations(fidelity, 0.01, configuration=configuration)
    assert d.size > 80
    assert d.max() <= IMPULSE_READING_BOUND, f"{d.max():.3g} of the force"


def test_short_steps_agree_as_well():
    """1 ms steps hold ten times fewer substeps, so an arbiter's stale start impulse (which the
    reader takes off) would weigh ten times more in a step's mean: they agree as closely."""
    d = _deviations("fast", 0.001)
    assert d.size > 800
    assert d.max() <= IMPULSE_READING_BOUND, f"{d.max():.3g} of the force"


def test_without_the_correction_a_retouching_arbiter_reads_its_stale_impulse(monkeypatch):
    """The check can fail: with the stale start impulses left in, some steps read off by more
    than the bound (Chipmunk's cached arbiters, the Sensors doc)."""
    from footenv.physics.sensing import ContactReader
    monkeypatch.setattr(ContactReader, "_on_begin", lambda self, arbiter, space, data: None)
    d = _deviations("fast", 0.01)
    assert d.max() > 100 * IMPULSE_READING_BOUND
