"""Copies continue like the original; a diverged model is rebuilt by place()."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

from footenv.envs.foot_stance import FootStanceEnv
from footenv.model import FootModel, SimulationDiverged

COPIES = {"deepcopy": copy.deepcopy, "pickle": lambda obj: pickle.loads(pickle.dumps(obj))}


def _loaded_model(pylon: str = "servo") -> FootModel:
    """Mid-motion: the servo pylon turning (or the free one rocking) under an AP and vertical
    load, feet in contact."""
    model = FootModel("variflex", pylon=pylon)
    servo = pylon == "servo"
    model.place(0.1 if servo else 0.0)
    model.set_pylon_force((-30.0 if servo else 0.0, -700.0))
    if servo:
        model.set_pylon_angle(0.05)
    for _ in range(20 if servo else 100):
        model.step(0.002)
    return model


def _continue(model: FootModel, steps: int = 30) -> np.ndarray:
    rows = []
    for i in range(steps):
        if model.pylon_mode == "servo":
            model.set_pylon_angle(0.05 - 0.001 * i)
        s = model.step(0.002)
        rows.append([s.grf_vertical_N, s.grf_horizontal_N, s.cop_x_m, s.pylon_moment_Nm, *s.ankle_m,
                     *s.joint_angles_rad, *s.deflection_m.values()])
    return np.array(rows)


@pytest.mark.parametrize("pylon", ["servo", "free"])
@pytest.mark.parametrize("how", COPIES)
def test_a_copied_model_continues_bit_identically(how, pylon):
    # a free pylon: both shell dashpots act on the dynamic base, so their order is in the bits
    original = _loaded_model(pylon)
    clone = COPIES[how](original)
    a, b = _continue(original), _continue(clone)
    assert a[:, 0].min() > 100.0          # in contact throughout: the contact state came along
    assert np.array_equal(a, b)


@pytest.mark.parametrize("how", COPIES)
def test_a_copied_environment_continues_bit_identically(how):
    env = FootStanceEnv()
    env.reset(seed=3)
    for _ in range(10):
        env.step(np.array([0.1]))
    clone = COPIES[how](env)
    for i in range(30):
        action = np.array([0.3 * np.sin(i)])
        oa, ra, *_ = env.step(action)
        ob, rb, *_ = clone.step(action)
        assert np.array_equal(oa, ob) and ra == rb, i


def test_place_rebuilds_a_diverged_model():
    model = FootModel("variflex", pylon="servo")
    model.place(0.0)
    model.set_pylon_force((0.0, -1e9))
    with pytest.raises(SimulationDiverged, match="likely cause: an applied load of 1e\\+09 N"):
        for _ in range(10):
            model.step(0.01)
    model.place(0.0)
    model.set_pylon_force((0.0, -800.0))
    fresh = FootModel("variflex", pylon="servo")
    fresh.place(0.0)
    fresh.set_pylon_force((0.0, -800.0))
    for _ in range(20):
        a, b = model.step(0.005), fresh.step(0.005)
        assert a.grf_vertical_N == b.grf_vertical_N
    assert model.joint_separation_max_m() == fresh.joint_separation_max_m() < 1e-4
