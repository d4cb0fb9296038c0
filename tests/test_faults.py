"""Fault suite: bad inputs and faults, one table per class (RELIABILITY.md counts them).

Each table row is a fault; the test says what handling it well means for its
class: refused before any work with a message naming the value, one line on the
command line, no data lost, a warning for the implausible, the same answer as a
fresh model. The physics of forces at any step length is in
``test_step_length.py``, copies in ``test_copies.py``.
"""

from __future__ import annotations

import json
import os
import re
import stat
import warnings

import numpy as np
import pytest

from footenv import cli
from footenv.physics.budget import MAX_SUBSTEPS_PER_STEP, SlowStepWarning, WorkRefused
from footenv.design import design_from_dict, load_design, resegmented
from footenv.envs.foot_stance import FootStanceEnv
from footenv.model import FootModel, SimulationDiverged
from footenv.protocols.quasistatic import run_quasistatic
from footenv.common.outputs import atomic_target, write_json
from footenv.common.plausibility import ImplausibleInputWarning
from footenv.protocols.quasistatic import QuasiStaticError
from footenv.protocols.replay import replay
from footenv.stance import StanceData, load_stance, stance_to_csv_text
from footenv.chain.statics import StaticSolverError


@pytest.fixture(scope="module")
def placed():
    model = FootModel("variflex", pylon="servo")
    model.place(0.0)
    return model


def _pose(model):
    return [(tuple(b.position), b.angle, tuple(b.velocity)) for b in model.bodies]


# ----------------------------------------------------------------- bounded work
STEP_TOO_LONG = {
    "step of 1e6 s": 1e6,
    "step of 1e300 s": 1e300,
    "step 1 % above the substep cap": None,      # 1.01 × cap × physics step
}


@pytest.mark.parametrize("case", STEP_TOO_LONG)
def test_work_a_step_above_the_cap_is_refused_before_any_work(placed, case):
    duration = STEP_TOO_LONG[case] or 1.01 * MAX_SUBSTEPS_PER_STEP * placed.physics_step_s
    before, t0 = _pose(placed), placed.time_s
    with pytest.raises(WorkRefused, match=r"would take .* substeps .*about .* of wall time"):
        placed.step(duration)
    assert _pose(placed) == before and placed.time_s == t0


def _resegmented(n_keel, n_heel):
    return resegmented(load_design("variflex"), {"keel": n_keel, "heel": n_heel})


SLOW_CONFIGURATIONS = {
    # configuration -> (model factory, refused?)
    "damping 10 N·m·s/rad, thesis chain (step 7 ns)": (
        lambda: FootModel("variflex", fidelity="thesis", damping_Nms_per_rad=10.0), True),
    "damping 10 N·m·s/rad, default preset (step 18 ns)": (
        lambda: FootModel("variflex", damping_Nms_per_rad=10.0), False),
    "200 segments (step 22 ns)": (lambda: FootModel(_resegmented(120, 80)), False),
    "physics_step_s = 5e-9 given": (lambda: FootModel("variflex", physics_step_s=5e-9), True),
}


@pytest.mark.parametrize("case", SLOW_CONFIGURATIONS)
def test_work_a_physics_step_below_the_floor_is_refused_and_a_short_one_warns(case):
    make, refused = SLOW_CONFIGURATIONS[case]
    if refused:
        with pytest.raises(WorkRefused, match=r"one second of simulated time is .* substeps, about .*"
                                              r"below the floor of 1e-08 s"):
            make()
    else:
        with pytest.warns(SlowStepWarning, match=r"one second of simulated time is .* substeps"):
            make()


def test_work_a_replay_estimated_over_a_minute_warns_before_it_starts():
    # damping 1 N·m·s/rad limits the step to 0.18 µs: 1.23 s of stance is 6.7e6 substeps (70 s measured)
    with warnings.catch_warnings():
        warnings.simplefilter("error", SlowStepWarning)    # the warning stops the run where it is given
        with pytest.raises(SlowStepWarning, match=r"replay: 1.23 s of simulated time at a physics step of "
                                                  r"1.84e-07 s, 6.69e\+06 substeps, about 88 s of wall time"):
            replay("contact", damping_Nms_per_rad=1.0)


def test_work_the_environment_refuses_a_control_step_of_100_ns():
    with pytest.raises(ValueError, match=r"control_step_s = 1e-07: must be >= 0.0001 s"):
        FootStanceEnv(control_step_s=1e-7)


def test_work_the_fmu_refuses_a_huge_communication_step_and_stays_usable():
    from footenv.fmu.slave import FootSlave
    slave = FootSlave()
    slave.setup_experiment(False, 0.0, 0.0, False, 0.0)
    slave.enter_initialization_mode()
    slave.exit_initialization_mode()
    with pytest.raises(Exception, match="substeps"):
        slave.do_step(0.0, 1e300)
    assert slave.time_s == 0.0
    slave.do_step(0.0, 0.001)          # the FMU goes on from where it was
    assert slave.time_s == pytest.approx(0.001)


# ------------------------------------------------------------- strict types
STRICT = {
    # call on a placed model -> expected message
    "step('0.01')": (lambda m: m.step("0.01"), r"duration_s = '0.01': expected a finite number, not a string"),
    "step(True)": (lambda m: m.step(True), r"duration_s = True: .*not a boolean"),
    "step(0.01+0j)": (lambda m: m.step(0.01 + 0j), r"not a complex one"),
    "step(None)": (lambda m: m.step(None), r"duration_s = None: expected a finite number, not NoneType"),
    "step([0.01])": (lambda m: m.step([0.01]), r"not list"),
    "step(nan)": (lambda m: m.step(float("nan")), r"NaN and inf are not allowed"),
    "set_pylon_force((1.0,))": (lambda m: m.set_pylon_force((1.0,)), r"expected 2 numbers, got 1"),
    "set_pylon_force((1, 2, 3))": (lambda m: m.set_pylon_force((1.0, 2.0, 3.0)), r"expected 2 numbers, got 3"),
    "set_pylon_force('ab')": (lambda m: m.set_pylon_force("ab"), r"expected a sequence of 2 numbers"),
    "set_pylon_force((0, '-800'))": (lambda m: m.set_pylon_force((0.0, "-800")), r"force_N\[1\] .*not a string"),
    "set_pylon_force(2x2 array)": (lambda m: m.set_pylon_force(np.zeros((2, 2))), r"array of shape \(2, 2\)"),
    "set_pylon_angle('0.1')": (lambda m: m.set_pylon_angle("0.1"), r"angle_rad = '0.1'.*not a string"),
    "set_pylon_angle(True)": (lambda m: m.set_pylon_angle(True), r"not a boolean"),
    "set_pylon_angle(0.1j)": (lambda m: m.set_pylon_angle(0.1j), r"not a complex one"),
    "place('0')": (lambda m: m.place("0"), r"pylon_angle_rad = '0'.*not a string"),
    "set_load point of 1 number": (lambda m: m.set_load("x", "sr20", (0.0,), (0.0, 1.0)), r"expected a point"),
    "FootModel(young_modulus_Pa='55e9')": (lambda m: FootModel(young_modulus_Pa="55e9"), r"not a string"),
    "FootModel(damping_Nms_per_rad=True)": (lambda m: FootModel(damping_Nms_per_rad=True), r"not a boolean"),
}


@pytest.mark.parametrize("case", STRICT)
def test_strict_types_are_refused_with_the_field_and_value(placed, case):
    call, match = STRICT[case]
    before = _pose(placed)
    with pytest.raises(ValueError, match=match):
        call(placed)
    assert _pose(placed) == before


ACCEPTED_NUMBERS = {
    "np.float64 duration": lambda m: m.step(np.float64(1e-4)),
    "0-d array duration": lambda m: m.step(np.array(1e-4)),
    "int angle": lambda m: m.set_pylon_angle(0),
    "array force": lambda m: m.set_pylon_force(np.array([0.0, -10.0])),
}


@pytest.mark.parametrize("case", ACCEPTED_NUMBERS)
def test_strict_types_still_take_numpy_numbers(case):
    model = FootModel("variflex", pylon="servo")
    model.place(0.0)
    ACCEPTED_NUMBERS[case](model)


BAD_ACTIONS = {"'0.5'": "0.5", "True": True, "[True]": [True], "0.5+1j": 0.5 + 1j,
               "[0.5+1j]": [0.5 + 1j], "['0.5']": ["0.5"], "[None]": [None]}


@pytest.fixture(scope="module")
def env():
    e = FootStanceEnv()
    e.reset(seed=0)
    return e


@pytest.mark.parametrize("case", BAD_ACTIONS)
def test_strict_types_the_environment_refuses_non_real_actions(env, case):
    with pytest.raises(ValueError, match=r"expected an array of shape \(1,\) of real numbers"):
        env.step(BAD_ACTIONS[case])


# ------------------------------------------------------------- plausibility
def _stance_csv(tmp_path, name, **changes) -> str:
    ref = load_stance()
    fields = {f: getattr(ref, f) for f in ("time_s", "pylon_angle_rad", "grf_vertical_bw", "grf_ap_bw",
                                          "cop_fraction")}
    fields.update(changes)
    path = tmp_path / f"{name}.csv"
    path.write_text(stance_to_csv_text(StanceData(**fields)), encoding="utf-8")
    return str(path)


REF_TIME = load_stance().time_s
STANCES = {
    "COP as a 0-1 fraction": (dict(cop_fraction=load_stance().cop_fraction / 100.0),
                              r"never exceeds 1 % .*looks like a 0-1 fraction"),
    "time column in ms": (dict(time_s=REF_TIME * 1000.0), r"looks like milliseconds \(as seconds: 1.23 s\)"),
    "90 µs stance": (dict(time_s=REF_TIME * 90e-6 / REF_TIME[-1]), r"lasts 9e-05 s; a stance lasts 0.08-5 s"),
    "6 s stance": (dict(time_s=REF_TIME * 6.0 / REF_TIME[-1]), r"lasts 6 s"),
}


def test_plausibility_a_sprint_contact_is_a_stance(tmp_path):
    """A sprinter's ground contact (0.08-0.2 s) passes; the millisecond mistakes above do not."""
    path = _stance_csv(tmp_path, "sprint", time_s=REF_TIME * 0.12 / REF_TIME[-1])
    assert load_stance(path).duration_s == pytest.approx(0.12)


@pytest.mark.parametrize("case", STANCES)
def test_plausibility_stances_with_unit_mistakes_are_refused(tmp_path, case):
    changes, match = STANCES[case]
    path = _stance_csv(tmp_path, "bad", **changes)
    with pytest.raises(ValueError, match=match):
        load_stance(path)


def _design(change) -> dict:
    raw = load_design("variflex").to_dict()
    change(raw)
    return raw


def _loop(raw):            # a curl: 80° turns, the sixth edge crosses the first
    x0, y0 = raw["laminas"][0]["polyline_m"][0]
    angles = np.radians(np.arange(0, 560, 80))
    pts = [[x0 + 0.03 * (np.cos(a) - 1), y0 + 0.03 * np.sin(a)] for a in angles]
    raw["laminas"][0]["polyline_m"] = pts + raw["laminas"][0]["polyline_m"][1:]


def _double_back(raw):
    line = raw["laminas"][0]["polyline_m"]
    (xa, ya), (xb, yb) = line[-2], line[-1]
    line.append([xb + 0.5 * (xa - xb), yb + 0.5 * (ya - yb)])


DESIGNS = {
    "keel mid-line crosses itself": (_loop, r"laminas\[keel\].polyline_m: the mid-line crosses itself"),
    "keel mid-line doubles back": (_double_back, r"the mid-line doubles back at point .* \(turns 180°"),
    "ankle 5 m off the pylon": (lambda r: r["base"].__setitem__("ankle_m", [5.0, 0.1]),
                                r"base.ankle_m = \[5.0, 0.1\] is \d+ mm from the pylon axis"),
    "load point 20 cm off the pylon": (lambda r: r["base"].__setitem__("load_point_m", [0.2, 0.4]),
                                       r"base.load_point_m .* from the pylon axis"),
    "sole segment listed twice": (lambda r: r["sole_segments"].append(r["sole_segments"][0]),
                                  r"sole_segments lists 'sr25' twice"),
    "Young's modulus 10 MPa": (lambda r: r["material"].__setitem__("young_modulus_Pa", 1e7),
                               r"young_modulus_Pa = 1e\+07 Pa: outside 0.1 GPa-10 TPa"),
    "Young's modulus 100 TPa": (lambda r: r["material"].__setitem__("young_modulus_Pa", 1e14),
                                r"cannot be valid"),
    "Young's modulus as a string": (lambda r: r["material"].__setitem__("young_modulus_Pa", "55e9"),
                                    r"not a string"),
    "keel point at 1e300 m (an overflow)": (lambda r: r["laminas"][0]["polyline_m"].__setitem__(1, [1e300, 1e300]),
                                            r"laminas\[keel\].polyline_m\[1\] = 1e\+300 m: beyond 2 m"),
    "keel 1e300 m thick (a hang)": (lambda r: r["laminas"][0].__setitem__("thickness_m", 1e300),
                                    r"laminas\[keel\].thickness_m\[0\] = 1e\+300 m: above 0.5 m"),
    "keel 66 m wide (mm as m)": (lambda r: r["laminas"][0].__setitem__("width_m", 66.0),
                                 r"laminas\[keel\].width_m\[0\] = 66 m: above 0.5 m, .*metres \(not millimetres\)"),
    "pylon top at 400 m (mm as m)": (lambda r: r["base"].__setitem__("axis_top_m", [-0.012, 400.0]),
                                     r"base.axis_top_m = 400 m: beyond 2 m"),
    "laminas 11 times too thick": (lambda r: [lam.__setitem__("thickness_m", [11 * h for h in lam["thickness_m"]])
                                              for lam in r["laminas"]],
                                   r"junction: no heel placement keeps the clearance .* too thick for their bends"),
}


@pytest.mark.parametrize("case", DESIGNS)
def test_plausibility_broken_designs_are_refused(case):
    """Refused when loaded or, for geometry found only when the chain is built, when built."""
    change, match = DESIGNS[case]
    with pytest.raises(ValueError, match=match):
        FootModel(design_from_dict(_design(change), source="test design"))


@pytest.mark.parametrize("scale", [0.1, 4.5, 11.0])
def test_plausibility_a_thickness_scale_outside_0_25_to_4_is_refused(scale):
    with pytest.raises(ValueError, match=r"thickness_scale = .*: outside 0.25-4"):
        load_design("variflex").with_changes(thickness_scale=scale)


WARNED = {
    "E = 0.5 GPa": (lambda: FootModel(young_modulus_Pa=0.5e9), r"outside 1 GPa-1 TPa"),
    "E = 2 TPa": (lambda: FootModel(young_modulus_Pa=2e12), r"check the unit \(Pa, not GPa\)"),
    "body weight 5000 N": (lambda: FootStanceEnv(body_weight_N=5000.0), r"above 3000 N"),
    "body weight 80 N": (lambda: FootStanceEnv(body_weight_N=80.0), r"80 looks like kilograms: 80 kg is 785 N"),
    "body-weight range 60-100 (kg)": (lambda: FootStanceEnv(body_weight_range_N=(60.0, 100.0)),
                                      r"body_weight_range_N\[0\] = 60 N .*60 kg is 589 N"),
}


@pytest.mark.parametrize("case", WARNED)
def test_plausibility_absurd_values_warn(case):
    make, match = WARNED[case]
    with pytest.warns(ImplausibleInputWarning, match=match):
        make()


BODY_WEIGHTS_REFUSED = {
    "1e-9 N": (1e-9, r"body_weight_N = 1e-09 N: below 10 N \(a 1 kg subject\)"),
    "5 N": (5.0, r"below 10 N"),
    "'800' (a string)": ("800", r"positive finite number of newtons, got '800'"),
}


@pytest.mark.parametrize("case", BODY_WEIGHTS_REFUSED)
def test_plausibility_no_body_weight_of_a_person_is_refused_by_replay_and_env(case):
    value, match = BODY_WEIGHTS_REFUSED[case]
    with pytest.raises(ValueError, match=match):
        replay("contact", body_weight_N=value)
    with pytest.raises(ValueError, match=match):
        FootStanceEnv(body_weight_N=value)


def test_plausibility_a_segment_count_below_the_thesis_law_s_convergence_warns():
    from footenv.common.plausibility import thesis_law_min_segments, thesis_law_ratio
    # 3·c(N)/N = (N+1)(2N+1)/(2N²): the thesis law over the local E·J/l, within 20 % of 1 from N = 8
    assert thesis_law_ratio(7) > 1.2 >= thesis_law_ratio(8) and thesis_law_min_segments() == 8
    with pytest.warns(ImplausibleInputWarning, match=r"laminas\[heel\].segments = 7: below 8"):
        _resegmented(16, 7)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _resegmented(8, 8)                             # converged
        resegmented(load_design("beam"), {"beam": 2})  # uniform: the law is exact at any N


def test_plausibility_a_body_weight_of_1e9_n_is_refused_before_the_run():
    with pytest.raises(ValueError, match=r"body_weight_N = 1e\+09 N: above 30000 N"):
        replay("contact", body_weight_N=1e9)


def test_plausibility_the_shipped_inputs_pass_without_a_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for name in ("variflex", "lowprofile", "beam"):
            load_design(name)
        load_stance()
        FootModel("variflex", young_modulus_Pa=55e9)
        FootStanceEnv(body_weight_N=784.8)


RESET_OPTIONS_REFUSED = {
    "body weight as a string": ({"body_weight_N": "800"}, r"got '800'"),
    "body weight 1e-9 N": ({"body_weight_N": 1e-9}, r"options\['body_weight_N'\] = 1e-09 N: below 10 N"),
    "body weight 1e9 N": ({"body_weight_N": 1e9}, r"above 30000 N"),
    "unknown option": ({"mass": 80.0}, r"unknown"),
    "body-weight range down to 1 N": ({"body_weight_range_N": (1.0, 900.0)},
                                      r"options\['body_weight_range_N'\]\[0\] = 1 N: below 10 N"),
    "options not a dict": ("heavy", r"expected a dict or None"),
}


@pytest.mark.parametrize("case", RESET_OPTIONS_REFUSED)
def test_reuse_a_failed_reset_applies_the_constructor_s_checks_and_leaves_no_episode(case):
    options, match = RESET_OPTIONS_REFUSED[case]
    env = FootStanceEnv()
    env.reset(seed=0)
    env.step(np.array([0.0]))
    with pytest.raises(ValueError, match=match):
        env.reset(seed=0, options=options)
    with pytest.raises(RuntimeError, match=r"the last reset\(\) failed .*call reset\(\) with valid options"):
        env.step(np.array([0.0]))
    env.reset(seed=0)                                 # a good reset starts afresh
    env.step(np.array([0.0]))


def test_reuse_reset_options_warn_for_a_body_weight_in_kilograms():
    env = FootStanceEnv()
    with pytest.warns(ImplausibleInputWarning, match=r"options\['body_weight_N'\] = 78 N .* looks like kilograms"):
        env.reset(seed=0, options={"body_weight_N": 78.0})
    assert env.body_weight_N == 78.0


def _fifo(tmp_path, name="pipe.csv"):
    os.mkfifo(tmp_path / name)
    return str(tmp_path / name)


API_FAULTS = {
    # name -> (call given a tmp_path, expected ValueError text); refused before any work, never a hang
    "load_stance of a FIFO (a read would block)": (lambda d: load_stance(_fifo(d)),
                                                   r"stance file .*pipe.csv: is not a regular file"),
    "environment with a FIFO stance": (lambda d: FootStanceEnv(stance=_fifo(d)), r"is not a regular file"),
    "load_design('')": (lambda d: load_design(""), r"design = '': empty; give a design name"),
    "replay at a 10 s control step": (lambda d: replay("contact", control_step_s=10.0),
                                      r"control_step_s = 10.0: at most 0.1 s \(10 Hz\)"),
    "environment at a 100 s control step": (lambda d: FootStanceEnv(control_step_s=100.0), r"at most 0.1 s"),
    "pylon-angle range in degrees": (lambda d: FootStanceEnv(pylon_angle_range_rad=(-10.0, 10.0)),
                                     r"pylon_angle_range_rad = \(-10.0, 10.0\): expected angles within ±1.5708 rad"),
    "replay solver settings not a dict": (lambda d: replay("contact", solver="fast"),
                                          r"solver = 'fast': expected a dict of numerical settings"),
    "frame of 1e9 px": (lambda d: FootStanceEnv(render_mode="rgb_array", height=10 ** 9),
                        r"height = 1000000000: at most 4096 px"),
    "place at 10 rad (degrees for radians)": (lambda d: FootModel(pylon="servo").place(10.0),
                                              r"pylon_angle_rad = 10.0: expected an angle within ±1.571 rad .*degrees"),
    "inertia scale of 1e12": (lambda d: FootModel(inertia_scale=1e12), r"inertia_scale = 1000000000000.0: at most 1000"),
    "bench settling of 1e9 s in the library": (lambda d: run_quasistatic("heel20", settle_time_s=1e9),
                                               r"settle_time_s = 1000000000.0: at most 60 s"),
}


@pytest.mark.parametrize("case", API_FAULTS)
def test_cli_the_library_refuses_what_the_command_line_refuses(tmp_path, case):
    call, match = API_FAULTS[case]
    with pytest.raises(ValueError, match=match):
        call(tmp_path)


# ------------------------------------------------------- reuse after divergence
def test_reuse_env_reset_after_divergence_is_a_fresh_episode():
    env, fresh = FootStanceEnv(), FootStanceEnv()
    env.reset(seed=1)
    seg = env.model.geometry.segment("sr20")
    env.model.set_load("fault", "sr20", tuple(seg.a), (0.0, 1e9))   # a fault injected into the model
    _, _, terminated, _, info = env.step(np.array([0.0]))
    assert terminated and info["termination_reason"] == "diverged"
    a, _ = env.reset(seed=1)
    b, _ = fresh.reset(seed=1)
    assert np.array_equal(a, b)
    for _ in range(5):
        assert np.array_equal(env.step(np.array([0.2]))[0], fresh.step(np.array([0.2]))[0])


# ------------------------------------------------------------- command line
def _run(argv, capsys):
    rc = cli.main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    return rc, err


@pytest.fixture
def files(tmp_path):
    """A stance, a design, a curves file, a folder; plus a symlink and a hard link to the stance."""
    stance = tmp_path / "stance.csv"
    stance.write_text(stance_to_csv_text(load_stance()), encoding="utf-8")
    design = tmp_path / "foot.json"
    design.write_text(json.dumps(load_design("variflex").to_dict()), encoding="utf-8")
    curves = tmp_path / "curves.csv"
    curves.write_text("test,force_N,deflection_m\nheel10,0.0,0.0\nheel10,100.0,0.001\n", encoding="utf-8")
    broken = tmp_path / "broken.json"
    broken.write_text("{not json", encoding="utf-8")
    (tmp_path / "folder").mkdir()
    os.symlink(stance, tmp_path / "link.json")
    os.link(stance, tmp_path / "hard.json")
    big = load_design("variflex").to_dict()
    big["laminas"][0]["segments"] = 1000            # a 1016-segment foot (keel 1000, heel 16)
    big["laminas"][1]["segments"] = 16
    (tmp_path / "big.json").write_text(json.dumps(big), encoding="utf-8")
    (tmp_path / "binary.csv").write_bytes(bytes(range(256)) * 4)
    (tmp_path / "binary.json").write_bytes(bytes(range(256)) * 4)
    unloaded = load_stance()
    (tmp_path / "unloaded.csv").write_text(stance_to_csv_text(StanceData(
        unloaded.time_s, unloaded.pylon_angle_rad, 0.0 * unloaded.grf_vertical_bw, 0.0 * unloaded.grf_ap_bw,
        unloaded.cop_fraction)), encoding="utf-8")
    (tmp_path / "curves_mm.csv").write_text("test,force_N,deflection_m\nheel10,0.0,0.0\nheel10,100.0,1.0\n",
                                            encoding="utf-8")
    os.mkfifo(tmp_path / "pipe.json")
    os.mkfifo(tmp_path / "pipe.csv")
    os.symlink(tmp_path / "pipe.json", tmp_path / "pipelink.json")
    from footenv.commands._options import design_input, stance_input
    shipped = dict(shipped_design=design_input("variflex"), shipped_stance=stance_input(None))
    return shipped | {k: str(v) for k, v in dict(stance=stance, design=design, curves=curves, broken=broken,
                                        folder=tmp_path / "folder", link=tmp_path / "link.json",
                                        hard=tmp_path / "hard.json", big=tmp_path / "big.json",
                                        fifo=tmp_path / "pipe.json", fifolink=tmp_path / "pipelink.json",
                                        fifocsv=tmp_path / "pipe.csv", binary=tmp_path / "binary.csv", binaryjson=tmp_path / "binary.json",
                                        unloaded=tmp_path / "unloaded.csv", curves_mm=tmp_path / "curves_mm.csv",
                                        dir=tmp_path).items()}


CLI_FAULTS = {
    # name -> (argv with {placeholders}, expected error text)
    "missing stance file": ("replay --data {dir}/nope.csv", r"nope\.csv: no such file or folder"),
    "stance folder without stances": ("replay --data {folder}", r"a folder with no stance CSV"),
    "stance file with garbage": ("replay --data {broken}", r"broken.json"),
    "missing curves file": ("fit --curves {dir}/nope.csv", r"nope.csv"),
    "unknown design": ("replay --design {dir}/nope.json", r"unknown design"),
    "design not JSON": ("replay --design {broken}", r"not valid JSON"),
    "body weight 1e9 N": ("replay --body-weight 1e9", r"body_weight_N = 1e\+09 N: above 30000 N"),
    "negative body weight": ("replay --body-weight -5", r"positive finite number"),
    "--json is the --data input": ("replay --data {stance} --json {stance}", r"is the input --data"),
    "--json is a symlink to the input": ("replay --data {stance} --json {link}", r"is the input --data"),
    "--json is a hard link to the input": ("replay --data {stance} --json {hard}", r"is the input --data"),
    "--json is the --design file": ("replay --design {design} --json {design}", r"is the input --design"),
    "--json equals --plot": ("replay --json {dir}/a.svg --plot {dir}/a.svg", r"--plot .*is also the --json output"),
    "--gif with a .png name": ("replay --gif {dir}/a.png", r"expected a file ending in .gif"),
    "quasistatic --json equals --csv": ("quasistatic --json {dir}/c.csv --csv {dir}/c.csv",
                                        r"--csv .*is also the --json output"),
    "fit --json is the --curves input": ("fit --curves {curves} --json {curves}", r"is the input --curves"),
    "design segment --out is the design": ("design segment {design} --segments keel=10 "
                                           "--out {design}", r"is the input DESIGN"),
    "stance import --out is the recording": ("stance import {curves} --out {curves}", r"is the input FILE"),
    "--json in a missing folder": ("beam --json {dir}/nodir/a.json", r"folder .*nodir does not exist"),
    "--json is a folder": ("beam --json {folder}", r"is a directory"),
    # body weights that are no weight of a person
    "body weight 1e-9 N": ("replay --body-weight 1e-9", r"body_weight_N = 1e-09 N: below 10 N"),
    # segment counts bounded before any work, with the cap and the estimated cost
    "beam --segments 1000": ("beam --segments 1000", r"segments = 1000: at most 200 segments per lamina "
                             r".*one simulated second .* substeps, about .* of wall time"),
    "beam --segments 1000000": ("beam --segments 5 1000000", r"segments = 1000000: at most 200"),
    "design segment keel=1000000": ("design segment variflex --segments keel=1000000 --out {dir}/x.json",
                                    r"segments\[keel\] = 1000000: at most 200 segments per lamina"),
    "a 1016-segment foot": ("replay --design {big}", r"laminas\[0\].segments = 1000: at most 200"),
    # bench tests bounded before any work
    "quasistatic --max-force 1e5": ("quasistatic --max-force 1e5", r"max_force_N = 100000 N: above 5000 N"),
    "quasistatic --points 1000000": ("quasistatic --points 1000000",
                                     r"points = 1000000: at most 1000 points per curve .*about 2.8 h"),
    # outputs only over regular files
    "--json is a FIFO": ("replay --json {fifo}", r"--json .*pipe.json: is a FIFO \(named pipe\); outputs are "
                                                  r"written only to regular files"),
    "--json is a symlink to a FIFO": ("beam --json {fifolink}", r"is a FIFO \(named pipe\) \(through the "
                                                                r"symlink to .*pipe.json\)"),
    "fmu build --out a FIFO": ("fmu build --out {fifo}", r"--out .*pipe.json: is a FIFO"),
    "stance import --out a FIFO": ("stance import {curves} --out {fifocsv}", r"is a FIFO"),
    # inputs that are folders, said so
    "stance import a folder": ("stance import {folder} --out {dir}/s.csv", r"FILE .*folder: is a directory"),
    "stance list a folder": ("stance list {folder}", r"is a directory"),
    "fit --curves a folder": ("fit --curves {folder}", r"curves file .*folder: is a directory"),
    "--design a folder": ("replay --design {folder}", r"design = .*folder': is a directory"),
    # files that are not UTF-8 text, named with what they should be
    "stance file not UTF-8": ("replay --data {binary}", r"binary.csv: not UTF-8 text \(byte 0x80 at offset 128\); "
                                                        r"expected a stance CSV \(time_s,"),
    "design file not UTF-8": ("design validate {binaryjson}", r"binary.json: not UTF-8 text .*expected a design JSON"),
    "curves file not UTF-8": ("fit --curves {binary}", r"binary.csv: not UTF-8 text .*expected a curves CSV"),
    # numbers in the wrong unit or out of any use
    "stance that never loads the foot": ("replay --data {unloaded}", r"grf_vertical_bw peaks at 0 BW, below 0.1 BW: "
                                                                     r"the stance never loads the foot"),
    "curve deflections in mm": ("fit --curves {curves_mm}", r"line 3, column 'deflection_m': 1 m is beyond 0.2 m"),
    "fit --max-iterations 1e9": ("fit --curves {curves} --max-iterations 1000000000",
                                 r"max_iterations = 1000000000: at most 1000"),
    "quasistatic --friction nan": ("quasistatic --friction nan", r"--friction = nan: expected a finite number"),
    "quasistatic --friction -1": ("quasistatic --friction -1", r"--friction = -1.0: must be >= 0"),
    "friction with the fixed point": ("quasistatic --method fixed-point --friction 0.5",
                                      r"--friction 0.5: only the contact method has a plate"),
    "quasistatic --settle-time-s 1e9": ("quasistatic --settle-time-s 1e9", r"--settle-time-s 1e\+09: at most 60 s"),
    "fmu bench --steps 1e9": ("fmu bench --steps 1000000000", r"3,000,000,000 doSteps, above the cap of 3,000"),
    "replay --mot-body not a body name": ("replay --mot {dir}/a.mot --mot-body calcn<r",
                                          r"body = 'calcn<r': expected an OpenSim body name"),
    # repeated or malformed lists
    "design segment keel given twice": ("design segment variflex --segments keel=10 keel=12 --out {dir}/k.json",
                                        r"lamina 'keel' given twice \(keel=10 and keel=12\)"),
    "sweep bench --workers 100000": ("sweep bench {design} --executors local --workers 100000",
                                     r"--workers 100000: at most 256 processes of the local pool"),
    "bench --fidelity fast fast": ("bench --quick --fidelity fast fast", r"each preset once \(repeated: fast\)"),
    "quasistatic --hysteresis nan": ("quasistatic --hysteresis nan", r"hysteresis = nan: must be in \[0, 0.5\]"),
    # outputs with the wrong suffix for their format
    "--json is the --design, several stances": ("replay --data {dir} --design {design} --json {design}",
                                                r"--json .*foot.json: is the input --design"),
    "--json is one of several stances": ("replay --data {dir} --json {stance}",
                                         r"--json .*stance.csv: is the input --data file \d+ "),
    "--out over the shipped design": ("design segment variflex --segments keel=10 --out {shipped_design}",
                                      r"variflex.json: is the input DESIGN"),
    "--json over the embedded reference stance": ("replay --json {shipped_stance}",
                                                  r"stance_reference.csv: is the input --data"),
    "quasistatic --csv not .csv": ("quasistatic --csv {dir}/c.json", r"--csv .*c.json: expected a file ending in .csv"),
    "stance import --out not .csv": ("stance import {curves} --out {dir}/s.json", r"expected a file ending in .csv"),
}


@pytest.mark.parametrize("case", CLI_FAULTS)
def test_cli_an_expected_failure_is_one_line_and_exit_2(files, capsys, case):
    argv, match = CLI_FAULTS[case]
    rc, err = _run(argv.format(**files).split(), capsys)
    command = argv.split()[0]
    assert rc == 2
    assert len(err) == 1 and err[0].startswith(f"footenv {command}: error: "), err
    assert re.search(match, err[0]), err[0]
    assert os.path.getsize(files["stance"]) > 1000 and os.path.getsize(files["design"]) > 1000   # inputs intact
    assert stat.S_ISFIFO(os.stat(files["fifo"]).st_mode) and os.path.islink(files["fifolink"])   # nodes intact


def test_cli_fmu_build_refuses_an_empty_out(capsys):
    rc, err = _run(["fmu", "build", "--out", ""], capsys)
    assert rc == 2 and len(err) == 1 and re.search(r"--out '': empty file name", err[0]), err


CLI_WARNINGS = {
    # name -> (argv, warning text); the run goes on and exits 0
    "body weight 78, in kg": ("replay --body-weight 78", r"body_weight_N = 78 N is below 200 N \(a 20 kg "
                              r"subject\): 78 looks like kilograms: 78 kg is 765 N"),
    "keel cut into 3 segments": ("design segment variflex --segments keel=3 --out {dir}/k3.json",
                                 r"laminas\[keel\].segments = 3: below 8, where the thesis law"),
}


@pytest.mark.parametrize("case", CLI_WARNINGS)
def test_cli_an_implausible_input_warns_in_one_line_and_runs(files, capsys, case):
    argv, match = CLI_WARNINGS[case]
    rc = cli.main(argv.format(**files).split())
    err = capsys.readouterr().err.strip().splitlines()
    command = argv.split()[0]
    assert rc == 0, err
    warned = [line for line in err if line.startswith(f"footenv {command}: warning: ")]
    assert len(warned) == 1 and re.search(match, warned[0]), err
    assert len(err) == 1, err      # one line: no source line of the warning


def test_cli_a_resegmented_design_is_named_for_its_counts(files, capsys):
    out = os.path.join(files["dir"], "k12h9.json")
    assert cli.main(["design", "segment", "variflex", "--segments", "keel=12", "--out", out]) == 0
    assert "variflex-k12h9 with keel 12, heel 9 segments" in capsys.readouterr().out
    again = resegmented(load_design(out), {"heel": 8})
    assert load_design(out).name == "variflex-k12h9" and again.name == "variflex-k12h8"
    assert resegmented(load_design("variflex"), {"keel": 16}).name == "variflex"   # no change, no new name
    assert load_design("beam").with_changes(segments={"beam": 5}).name == "beam-b5"


RAISED = {
    # name -> (exception raised inside the command, expected text)
    "simulation diverged": (SimulationDiverged("t = 0.01 s: joint j4 drifted 10 mm apart"),
                            r"error: the simulation diverged: t = 0.01 s: joint j4"),
    "quasi-static test failed": (QuasiStaticError("toe20: no rest after 2 s"), r"error: toe20: no rest"),
    "static solver failed": (StaticSolverError("no convergence in 50 iterations"), r"error: no convergence"),
    "permission denied": (PermissionError(13, "Permission denied", "/data/stance.csv"),
                          r"error: Permission denied: /data/stance.csv"),
    "folder not writable": (None, r"error: --json .*: folder .* is not writable \(permission denied\)"),
}


@pytest.mark.parametrize("case", RAISED)
def test_cli_solver_and_system_failures_are_one_line_and_exit_2(tmp_path, monkeypatch, capsys, case):
    exc, match = RAISED[case]
    import footenv.commands.beam as beam
    if exc is None:     # tests run as root, who may write anywhere: the check asks os.access
        monkeypatch.setattr("footenv.common.outputs.os.access", lambda path, mode: False)
    else:
        def fail(*args, **kwargs):
            raise exc
        monkeypatch.setattr(beam, "run_beam", fail)
    rc, err = _run(["beam", "--json", str(tmp_path / "out.json")], capsys)
    assert rc == 2 and len(err) == 1 and err[0].startswith("footenv beam: error: ")
    assert re.search(match, err[0]), err[0]
    assert not (tmp_path / "out.json").exists()


def test_cli_ctrl_c_exits_130_with_one_line(monkeypatch, capsys):
    import footenv.commands.beam as beam

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt
    monkeypatch.setattr(beam, "run_beam", interrupted)
    rc, err = _run(["beam"], capsys)
    assert rc == 130 and err == ["footenv beam: interrupted (files written before stay as they were)"]


def test_cli_an_unexpected_exception_keeps_its_traceback(monkeypatch):
    import footenv.commands.beam as beam
    monkeypatch.setattr(beam, "run_beam", lambda *a, **k: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        cli.main(["beam"])


ARGPARSE_FAULTS = {
    # argv -> the one line (no usage block), named by the command
    "replay --body-weight heavy": r"^footenv replay: error: argument --body-weight: invalid float value: 'heavy' "
                                  r"\(see footenv replay --help\)$",
    "design list banana": r"^footenv design: error: unrecognized arguments: banana",
    "replay --bogus 1": r"^footenv replay: error: unrecognized arguments: --bogus 1",
    "stance import": r"^footenv stance import: error: the following arguments are required: FILE, --out",
    "frobnicate": r"^footenv: error: argument COMMAND: invalid choice: 'frobnicate'",
    "replay --configuration thesis": r"^footenv replay: error: argument --configuration: invalid choice: 'thesis' "
                                     r"\(choose from '?realistic'?, '?ideal'?\)",
}


@pytest.mark.parametrize("argv", ARGPARSE_FAULTS)
def test_cli_a_bad_option_value_is_argparse_s_one_line(capsys, argv):
    with pytest.raises(SystemExit) as exit_info:
        cli.main(argv.split())
    err = capsys.readouterr().err.strip().splitlines()
    assert exit_info.value.code == 2 and len(err) == 1, err
    assert re.search(ARGPARSE_FAULTS[argv], err[0]), err[0]


# ------------------------------------------------------------- output files
def _beam_json(path, capsys):
    rc, err = _run(["beam", "--segments", "1", "--json", str(path)], capsys)
    assert rc == 0, err
    return json.loads(path.read_text(encoding="utf-8"))


@pytest.mark.parametrize("mode", [0o644, 0o600, 0o664])
def test_outputs_an_existing_file_keeps_its_mode(tmp_path, capsys, mode):
    path = tmp_path / "out.json"
    path.write_text("old", encoding="utf-8")
    os.chmod(path, mode)
    assert _beam_json(path, capsys)["results"]
    assert stat.S_IMODE(os.stat(path).st_mode) == mode


def test_outputs_a_new_file_follows_the_umask(tmp_path, capsys):
    old = os.umask(0o027)
    try:
        _beam_json(tmp_path / "new.json", capsys)
    finally:
        os.umask(old)
    assert stat.S_IMODE(os.stat(tmp_path / "new.json").st_mode) == 0o640


def test_outputs_a_symlink_keeps_pointing_at_its_replaced_target(tmp_path, capsys):
    target, link = tmp_path / "target.json", tmp_path / "link.json"
    target.write_text("old", encoding="utf-8")
    os.symlink(target, link)
    _beam_json(link, capsys)
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert json.loads(target.read_text(encoding="utf-8"))["results"]


@pytest.mark.parametrize("fault", [KeyboardInterrupt, OSError])
def test_outputs_an_interrupted_write_leaves_the_old_file(tmp_path, fault):
    path = tmp_path / "out.json"
    path.write_text("old", encoding="utf-8")
    with pytest.raises(fault):
        with atomic_target(path) as tmp:
            tmp.write_text("half", encoding="utf-8")
            raise fault()
    assert path.read_text(encoding="utf-8") == "old" and os.listdir(tmp_path) == ["out.json"]


def test_outputs_a_fifo_is_never_replaced_nor_written(tmp_path):
    fifo, link = tmp_path / "pipe.json", tmp_path / "link.json"
    os.mkfifo(fifo)
    os.symlink(fifo, link)
    for path in (fifo, link):
        with pytest.raises(ValueError, match=r"is a FIFO \(named pipe\)"):
            write_json(path, {"x": 1})
    assert stat.S_ISFIFO(os.stat(fifo).st_mode) and os.readlink(link) == str(fifo)
    assert sorted(os.listdir(tmp_path)) == ["link.json", "pipe.json"]      # no temporary left


def test_outputs_fmu_build_writes_through_a_symlink_to_its_target(tmp_path, capsys):
    import shutil
    if not (os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")):
        pytest.skip("building the FMU needs a C compiler")
    target, link = tmp_path / "real.fmu", tmp_path / "link.fmu"
    target.write_text("old", encoding="utf-8")
    os.symlink(target, link)
    rc, err = _run(["fmu", "build", "--out", str(link)], capsys)
    assert rc == 0, err
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert target.read_bytes()[:2] == b"PK"                  # the FMU (a zip) is in the target


def test_outputs_json_with_nan_is_refused_and_the_old_file_stays(tmp_path):
    path = tmp_path / "out.json"
    path.write_text("old", encoding="utf-8")
    with pytest.raises(ValueError, match="non-finite number"):
        write_json(path, {"x": float("nan")})
    assert path.read_text(encoding="utf-8") == "old"
