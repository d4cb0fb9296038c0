"""The stance task: the body load is the stance's GRF reversed, the foot frame spans the sole."""

from __future__ import annotations

import numpy as np
import pytest

from footenv.model import FootModel
from footenv.protocols.stance_task import FootFrame, StanceTask, pylon_load_N, sole_ends_x_m
from footenv.stance import load_stance

BW = 800.0


@pytest.fixture(scope="module")
def stance():
    return load_stance()


def test_body_load_is_the_stance_grf_reversed_and_the_scale_acts_on_its_vertical_part_only(stance):
    task = StanceTask(stance, BW)
    ref = stance.interpolate(0.4)
    assert task.body_load_N(0.4) == pytest.approx((-ref["grf_ap_bw"] * BW, -ref["grf_vertical_bw"] * BW))
    assert task.body_load_N(0.4) == pylon_load_N(stance, 0.4, BW)
    fx, fy = task.body_load_N(0.4, vertical_scale=1.5)
    assert (fx, fy) == pytest.approx((-ref["grf_ap_bw"] * BW, -1.5 * ref["grf_vertical_bw"] * BW))
    assert StanceTask(stance, BW, include_ap_load=False).body_load_N(0.4)[0] == 0.0


def test_control_steps_cover_the_stance_in_equal_parts(stance):
    task = StanceTask(stance, BW, control_step_s=0.01)
    assert task.n_steps == round(stance.duration_s / 0.01)
    assert task.times_s[0] == 0.0 and task.times_s[-1] == stance.duration_s
    assert np.allclose(np.diff(task.times_s), stance.duration_s / task.n_steps)
    assert task.step_middle_s(3) == pytest.approx(3.5 * stance.duration_s / task.n_steps)


def test_foot_frame_runs_from_the_heel_end_to_the_toe_end_of_the_sole(stance):
    model = FootModel("variflex", pylon="servo")
    task = StanceTask(stance, BW)
    with pytest.raises(RuntimeError, match="initialize_episode"):
        task.reference(0.1)
    task.initialize_episode(model)
    heel, toe = sole_ends_x_m(model)
    assert task.foot_frame == FootFrame(heel, toe) and toe - heel > 0.2    # the variflex sole: 26.5 cm
    assert task.foot_frame.x_at(0.0) == heel and task.foot_frame.x_at(1.0) == pytest.approx(toe)
    ref = stance.interpolate(0.6)
    assert task.reference(0.6) == pytest.approx((heel + ref["cop_fraction"] * (toe - heel),
                                                 ref["grf_vertical_bw"] * BW))
    assert model.sensors().pylon_angle_rad == pytest.approx(float(stance.pylon_angle_rad[0]))   # placed at the start


def test_limits_are_off_unless_given_and_a_start_outside_them_is_refused(stance):
    model = FootModel("variflex", pylon="servo")
    task = StanceTask(stance, BW, pylon_angle_range_rad=(0.5, 0.8))
    with pytest.raises(ValueError, match="outside pylon_angle_range_rad"):
        task.initialize_episode(model)
    free = StanceTask(stance, BW)
    free.initialize_episode(model)
    s = model.sensors()
    s.in_contact = False
    assert free.termination(s, (0.0, -BW)) == (None, None)
    limited = StanceTask(stance, BW, liftoff_load_threshold_bw=0.1)
    assert limited.termination(s, (0.0, -BW))[0] == "liftoff"
