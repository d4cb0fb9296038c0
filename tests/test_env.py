"""Tests for footenv/FootStance-v0: API, action scaling, reward, episode end, replay agreement."""

import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from footenv.envs import FOOT_STANCE_ID, register_envs
from footenv.envs.foot_stance import OBSERVATION_NAMES, FootStanceEnv, accepted_arguments
from footenv.model import SimulationDiverged
from footenv.protocols.replay import DEFAULT_BODY_WEIGHT_N, replay
from footenv.stance import load_stance, synthetic_reference_stance

register_envs()
IDX = {name: i for i, name in enumerate(OBSERVATION_NAMES)}
REWARD_TERMS = ("reward_healthy", "reward_cop_tracking", "reward_grf_tracking", "reward_ctrl",
                "reward_grf_smoothness")


def make(**kwargs):
    return gym.make(FOOT_STANCE_ID, **kwargs)


def run_episode(env, policy, seed=0):
    """Step until the episode ends; returns the list of (obs, reward, terminated, truncated, info)."""
    obs, _ = env.reset(seed=seed)
    steps = []
    while True:
        out = env.step(policy(env, obs))
        steps.append(out)
        if out[2] or out[3]:
            return steps


def scripted(env, obs):
    return env.unwrapped.reference_action()


def zero(env, obs):
    return np.zeros(env.action_space.shape)


@pytest.fixture(scope="module")
def scripted_episode():
    env = make()
    steps = run_episode(env, scripted)
    return env, steps


# ------------------------------------------------------------------ registration, API


def test_import_of_footenv_registers_the_environment():
    code = ("import gymnasium, footenv; env = gymnasium.make('footenv/FootStance-v0'); "
            "print(env.action_space.shape)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "(1,)"


def test_check_env_passes_without_warnings():
    env = make(render_mode="rgb_array")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


def test_spaces_and_metadata():
    env = make()
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
    assert env.observation_space.shape == (len(OBSERVATION_NAMES),) == (13,)
    assert env.observation_space.dtype == np.float32
    assert np.all(np.isfinite(env.observation_space.low)) and np.all(np.isfinite(env.observation_space.high))
    assert env.metadata["render_fps"] == 100
    assert make(load_scale_action=True).action_space.shape == (2,)


def test_unknown_keyword_argument_lists_the_accepted_ones():
    with pytest.raises(TypeError, match="unknown keyword argument.*stifness.*accepted: .*inertia_scale"):
        make(stifness=3)
    assert "physics_step_s" in accepted_arguments() and "render_mode" in accepted_arguments()


@pytest.mark.parametrize("kwargs, match", [
    ({"design": "beam"}, "pylon base"),
    ({"physics_step_safety": 1.0}, "physics_step_safety"),
    ({"inertia_scale": 0}, "inertia_scale"),
    ({"body_weight_N": -5}, "body_weight_N"),
    ({"load_scale_range": (1.5, 0.5)}, "low must be <= high"),
    ({"render_mode": "video"}, "render_mode"),
    ({"damping_range_Nms_per_rad": (0.0, 0.01)}, r"damping_range_Nms_per_rad\[0\]"),
])
def test_bad_constructor_arguments_name_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        FootStanceEnv(**kwargs)


def _custom_objects():
    """Constructor arguments given as objects of one's own, each unlike the shipped one of its name."""
    import dataclasses
    from footenv.chain.fidelity import PRESETS
    from footenv.chain.sole import resolve as sole_layer
    from footenv.design import load_design
    variflex = load_design("variflex")
    return {
        "fidelity": (dataclasses.replace(PRESETS["standard"], iterations=3), lambda m: m.fidelity),
        "sole_layer": (dataclasses.replace(sole_layer("shoe"), thickness_m=0.015), lambda m: m.sole_layer),
        "design": (dataclasses.replace(variflex, material=dataclasses.replace(variflex.material,
                                                                              young_modulus_Pa=70e9)),
                   lambda m: m.design),
    }


@pytest.mark.parametrize("argument", ["fidelity", "sole_layer", "design"])
def test_an_object_given_to_the_environment_reaches_every_episodes_model_unchanged(argument):
    value, read = _custom_objects()[argument]
    env = make(**{argument: value})
    for seed in (0, 1):
        env.reset(seed=seed)
        assert read(env.unwrapped.model) == value
    env.close()


def test_step_before_reset_and_after_the_end_is_refused():
    env = FootStanceEnv()
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(1))


# ------------------------------------------------------------------ actions


def test_action_sets_the_pylon_rate_to_a0_times_the_maximum():
    env = make(max_pylon_rate_rad_s=1.5)
    obs, info = env.reset(seed=0)
    angle0 = info["observation_si"][IDX["pylon_angle"]]
    _, _, _, _, info = env.step(np.array([-0.4], dtype=np.float32))
    si = info["observation_si"]
    # the servo turns the pylon by a0 · ω_max · Δt; its constraint lags by well under 1 %
    assert si[IDX["pylon_angle"]] - angle0 == pytest.approx(-0.4 * 1.5 * 0.01, rel=0.01)
    assert info["pylon_angle_command_rad"] - angle0 == pytest.approx(-0.4 * 1.5 * 0.01, abs=1e-9)  # float32 action
    assert si[IDX["pylon_angular_rate"]] == pytest.approx(-0.6, rel=0.01)


def test_out_of_range_action_is_clipped_to_one():
    env = make()
    _, info = env.reset(seed=0)
    angle0 = info["observation_si"][IDX["pylon_angle"]]
    _, _, _, _, info = env.step(np.array([5.0]))
    np.testing.assert_array_equal(info["action_applied"], [1.0])
    assert info["pylon_angle_command_rad"] - angle0 == pytest.approx(2.0 * 0.01, abs=1e-12)
    assert info["observation_si"][IDX["pylon_angle"]] - angle0 == pytest.approx(2.0 * 0.01, rel=0.01)
    assert info["reward_ctrl"] == pytest.approx(-0.05 * 1.0)


@pytest.mark.parametrize("action, match", [
    (np.array([np.nan]), "NaN and inf"),
    (np.array([np.inf]), "NaN and inf"),
    (np.array([0.1, 0.2]), r"shape \(2,\)"),
    (np.float32(0.1), r"shape \(\)"),
    (np.zeros((1, 1)), r"shape \(1, 1\)"),
    ("fast", "expected an array"),
])
def test_bad_actions_raise_a_clear_error(action, match):
    env = make()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=match):
        env.step(action)


def test_load_scale_channel_scales_the_vertical_body_load_only():
    env = make(load_scale_action=True, load_scale_range=(0.5, 1.5))
    env.reset(seed=0)
    _, _, _, _, ref = env.step(np.array([0.0, 0.0]))
    env.reset(seed=0)
    _, _, _, _, scaled = env.step(np.array([0.0, 1.0]))
    assert scaled["load_scale"] == 1.5
    assert scaled["pylon_load_N"][1] == pytest.approx(1.5 * ref["pylon_load_N"][1])
    assert scaled["pylon_load_N"][0] == pytest.approx(ref["pylon_load_N"][0])


# ------------------------------------------------------------------ observation


def test_observation_is_normalised_and_raw_si_values_are_in_info():
    env = make()
    env.reset(seed=0)
    for _ in range(30):
        obs, _, _, _, info = env.step(np.array([-0.25]))
    si, u = info["observation_si"], env.unwrapped
    assert env.observation_space.contains(obs)
    assert obs[IDX["grf_vertical"]] == pytest.approx(si[IDX["grf_vertical"]] / DEFAULT_BODY_WEIGHT_N, rel=1e-5)
    cop_fraction = (si[IDX["cop"]] - u.heel_x_m) / u.foot_length_m
    assert obs[IDX["cop"]] == pytest.approx(cop_fraction, rel=1e-5)
    assert obs[IDX["deflection_front"]] == pytest.approx(si[IDX["deflection_front"]] / 0.02, rel=1e-5)
    assert obs[IDX["stance_phase"]] == pytest.approx(30 / 123)
    # under 30 % stance load the foot is on the ground and carries (roughly) the body load
    assert si[IDX["in_contact"]] == 1.0
    assert si[IDX["grf_vertical"]] == pytest.approx(-info["pylon_load_N"][1], rel=0.25)


def test_si_observation_mode_returns_the_si_values():
    env = make(normalize_observation=False)
    env.reset(seed=0)
    obs, _, _, _, info = env.step(np.array([0.0]))
    np.testing.assert_allclose(obs, info["observation_si"].astype(np.float32), rtol=1e-6)


def test_reference_channels_are_the_next_steps_reference():
    stance = load_stance()
    env = make(body_weight_N=700.0, normalize_observation=False)
    obs, _ = env.reset(seed=0)
    ref = stance.interpolate(0.005)   # middle of the first step
    assert obs[IDX["reference_grf_vertical"]] == pytest.approx(700.0 * ref["grf_vertical_bw"], rel=1e-6)
    u = env.unwrapped
    assert obs[IDX["reference_cop"]] == pytest.approx(u.heel_x_m + ref["cop_fraction"] * u.foot_length_m,
                                                      rel=1e-6)


# ------------------------------------------------------------------ reward


def test_reward_is_the_sum_of_its_terms_with_the_documented_weights():
    weights = dict(healthy_reward=2.0, cop_tracking_weight=3.0, grf_tracking_weight=4.0,
                   ctrl_cost_weight=0.5, grf_smoothness_weight=7.0)
    env = make(**weights)
    env.reset(seed=0)
    for k in range(20):
        a = np.array([-0.3 + 0.02 * k])
        _, reward, _, _, info = env.step(a)
        assert reward == pytest.approx(sum(info[t] for t in REWARD_TERMS))
        assert info["reward_healthy"] == 2.0
        assert info["reward_cop_tracking"] == pytest.approx(-3.0 * info["cop_error_foot_length"] ** 2)
        assert info["reward_grf_tracking"] == pytest.approx(-4.0 * info["grf_vertical_error_bw"] ** 2)
        assert info["reward_ctrl"] == pytest.approx(-0.5 * a[0] ** 2)
        assert info["reward_grf_smoothness"] == pytest.approx(-7.0 * info["grf_smoothness_error_bw"] ** 2)


def test_zero_weights_leave_only_the_healthy_reward():
    env = make(cop_tracking_weight=0, grf_tracking_weight=0, ctrl_cost_weight=0, grf_smoothness_weight=0)
    env.reset(seed=0)
    rewards = [env.step(env.action_space.sample())[1] for _ in range(5)]
    assert rewards == [1.0] * 5


def test_scripted_roll_over_tracks_the_reference_cop_better_than_holding_the_pylon(scripted_episode):
    env, steps = scripted_episode
    zero_steps = run_episode(make(), zero)
    cop_rms = lambda s: np.sqrt(np.mean([i["cop_error_foot_length"] ** 2 for *_, i in s]))
    # turning the pylon as the reference does rolls the COP to the forefoot; holding it at heel
    # strike keeps the COP under the heel, far behind the reference in the second half of stance
    assert cop_rms(steps) < 0.15
    assert cop_rms(zero_steps) > 0.4
    assert sum(s[1] for s in steps) > sum(s[1] for s in zero_steps) + 10


# ------------------------------------------------------------------ episode end


def test_episode_is_one_stance_at_100_hz_and_truncates(scripted_episode):
    env, steps = scripted_episode
    assert len(steps) == 123   # 1.23 s at 100 Hz
    assert [s[3] for s in steps] == [False] * 122 + [True]
    assert not any(s[2] for s in steps)
    assert steps[-1][4]["time_s"] == pytest.approx(1.23)
    assert steps[-1][0][IDX["stance_phase"]] == pytest.approx(1.0)
    with pytest.raises(RuntimeError, match="ended"):
        env.step(np.zeros(1))


def test_pylon_leaving_its_range_terminates():
    env = make(pylon_angle_range_rad=(-0.8, 0.8))
    steps = run_episode(env, lambda e, o: np.ones(1))   # +2 rad/s from 0.35 rad
    obs, reward, terminated, truncated, info = steps[-1]
    assert terminated and not truncated
    assert info["termination_reason"] == "pylon_angle_out_of_range"
    assert info["observation_si"][IDX["pylon_angle"]] > 0.8
    assert len(steps) == 23     # 0.35 + 23 · 0.02 rad > 0.8 rad
    assert info["reward_healthy"] == 0.0
    assert np.all(np.isfinite(obs))


def test_divergence_terminates_with_the_last_valid_observation(monkeypatch):
    env = make()
    env.reset(seed=0)
    for _ in range(5):
        obs, *_ = env.step(np.zeros(1))
    model = env.unwrapped.model

    def diverge(duration_s):
        raise SimulationDiverged("t = 0.06 s: joint j24 drifted 1 mm apart")

    monkeypatch.setattr(model, "step", diverge)
    obs2, reward, terminated, truncated, info = env.step(np.zeros(1))
    assert terminated and not truncated and reward == 0.0
    assert info["termination_reason"] == "diverged" and "j24" in info["termination_message"]
    assert np.all(np.isfinite(obs2))
    assert obs2[IDX["grf_vertical"]] == obs[IDX["grf_vertical"]]   # the last valid sensors


def test_non_finite_sensor_counts_as_divergence(monkeypatch):
    env = make()
    env.reset(seed=0)
    model = env.unwrapped.model
    real_step = model.step

    def nan_step(duration_s):
        s = real_step(duration_s)
        s.grf_vertical_N = float("nan")
        return s

    monkeypatch.setattr(model, "step", nan_step)
    obs, _, terminated, _, info = env.step(np.zeros(1))
    assert terminated and info["termination_reason"] == "diverged"
    assert np.all(np.isfinite(obs))


def test_losing_contact_under_load_terminates(monkeypatch):
    env = make()
    env.reset(seed=0)
    for _ in range(20):   # the body load is now about 0.5 BW
        env.step(np.zeros(1))
    model = env.unwrapped.model
    real_step = model.step

    def airborne(duration_s):
        s = real_step(duration_s)
        s.in_contact, s.cop_x_m, s.grf_vertical_N, s.grf_horizontal_N = False, None, 0.0, 0.0
        return s

    monkeypatch.setattr(model, "step", airborne)
    obs, _, terminated, _, info = env.step(np.zeros(1))
    assert terminated and info["termination_reason"] == "liftoff"
    assert info["cop_error_foot_length"] == 1.0
    assert obs[IDX["in_contact"]] == 0.0 and np.all(np.isfinite(obs))


@pytest.mark.slow
@pytest.mark.parametrize("kwargs", [{}, {"domain_randomization": True},
                                    {"domain_randomization": True, "load_scale_action": True}])
def test_random_actions_never_diverge(kwargs):
    env = make(**kwargs)
    env.action_space.seed(2)
    reasons = []
    for episode in range(3):
        policy = ((lambda e, o: e.action_space.sample()) if episode < 2 else
                  (lambda e, o: np.sign(e.action_space.sample())))   # bang-bang: the harshest
        steps = run_episode(env, policy, seed=episode)
        assert all(env.observation_space.contains(s[0]) for s in steps)
        reasons.append(steps[-1][4]["termination_reason"])
    # a wild policy may bounce the light foot off the ground ("liftoff", documented), never diverge
    assert "diverged" not in reasons


# ------------------------------------------------------------------ reset, randomisation


def test_defaults_do_not_randomise():
    env = make()
    infos = [env.reset(seed=s)[1] for s in range(3)]
    assert {i["young_modulus_Pa"] for i in infos} == {55e9}
    assert {i["body_weight_N"] for i in infos} == {DEFAULT_BODY_WEIGHT_N}


def test_randomisation_draws_within_the_ranges_and_a_seed_fixes_the_episode():
    env = make(domain_randomization=True)
    draws = [env.reset(seed=s)[1] for s in range(20)]
    young = [d["young_modulus_Pa"] for d in draws]
    damping = [d["damping_Nms_per_rad"] for d in draws]
    weight = [d["body_weight_N"] for d in draws]
    assert 55e9 <= min(young) < max(young) <= 75e9
    assert 0.002 <= min(damping) < max(damping) <= 0.02
    assert 60 * 9.81 <= min(weight) < max(weight) <= 100 * 9.81
    other = make(domain_randomization=True)
    runs = []
    for e in (env, other):
        obs, info = e.reset(seed=7)
        for _ in range(5):
            obs, *_ = e.step(np.array([-0.3]))
        runs.append((info["young_modulus_Pa"], obs))
    assert runs[0][0] == runs[1][0]
    np.testing.assert_array_equal(runs[0][1], runs[1][1])


def test_reset_options_select_parameters_for_one_episode():
    env = make()
    short = synthetic_reference_stance(duration_s=0.5)
    _, info = env.reset(seed=0, options={"young_modulus_Pa": 70e9, "damping_Nms_per_rad": 0.02,
                                         "body_weight_N": 700.0, "stance": short})
    assert (info["young_modulus_Pa"], info["damping_Nms_per_rad"], info["body_weight_N"]) == (70e9, 0.02, 700.0)
    assert info["n_steps"] == 50
    _, info = env.reset(seed=0)
    assert (info["young_modulus_Pa"], info["body_weight_N"], info["n_steps"]) == (55e9, DEFAULT_BODY_WEIGHT_N, 123)
    _, info = env.reset(seed=0, options={"domain_randomization": True, "body_weight_N": 650.0})
    assert info["body_weight_N"] == 650.0 and 55e9 <= info["young_modulus_Pa"] <= 75e9


def test_unknown_reset_option_lists_the_allowed_ones():
    env = make()
    with pytest.raises(ValueError, match="unknown; allowed: design, young_modulus_Pa"):
        env.reset(options={"youngs_modulus": 1e9})


def test_stiffer_foot_deflects_less():
    deflection = {}
    for young in (55e9, 75e9):
        env = make()
        env.reset(seed=0, options={"young_modulus_Pa": young})
        for _ in range(25):
            _, _, _, _, info = env.step(env.unwrapped.reference_action())
        deflection[young] = abs(info["observation_si"][IDX["deflection_back"]])
    # statics: deflection ∝ 1/E; dynamics and contact keep the ratio only roughly
    assert deflection[75e9] / deflection[55e9] == pytest.approx(55 / 75, rel=0.15)


# ------------------------------------------------------------------ replay agreement


def test_scripted_policy_reproduces_replay_in_contact_mode(scripted_episode):
    env, steps = scripted_episode
    u = env.unwrapped
    result = replay("contact", physics_step_s=u.model.physics_step_s, inertia_scale=u.inertia_scale,
                    solver={"iterations": u.model.iterations})   # a given step keeps the preset's otherwise
    si = np.array([s[4]["observation_si"] for s in steps])
    np.testing.assert_allclose(si[:, IDX["pylon_angle"]], result.pylon_angle_rad, atol=1e-12)
    np.testing.assert_allclose(si[:, IDX["grf_vertical"]], result.grf_vertical_N, atol=1e-6)
    np.testing.assert_allclose(si[:, IDX["grf_ap"]], result.grf_horizontal_N, atol=1e-6)
    np.testing.assert_allclose(si[:, IDX["cop"]], np.array(result.cop_foot_m, dtype=float), atol=1e-9)
    for key in ("back", "mid", "front"):
        np.testing.assert_allclose(si[:, IDX[f"deflection_{key}"]], result.deflection_m[key], atol=1e-9)


# ------------------------------------------------------------------ vectorised use, rendering


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_make_vec(mode):
    envs = gym.make_vec(FOOT_STANCE_ID, num_envs=2, vectorization_mode=mode)
    try:
        obs, info = envs.reset(seed=[0, 1])
        assert obs.shape == (2, 13) and obs.dtype == np.float32
        for _ in range(3):
            obs, reward, terminated, truncated, info = envs.step(np.full((2, 1), -0.3, dtype=np.float32))
        assert np.all(np.isfinite(obs)) and reward.shape == (2,)
        np.testing.assert_array_equal(obs[0], obs[1])   # no randomisation: both envs are identical
        assert np.all(info["observation_si"][:, IDX["in_contact"]] == 1.0)
    finally:
        envs.close()


def test_rgb_array_frame_shows_foot_ground_and_grf():
    env = make(render_mode="rgb_array", width=320, height=240)
    env.reset(seed=0)
    for _ in range(40):
        env.step(env.unwrapped.reference_action())
    frame = env.render()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    colours = {tuple(int(x) for x in c) for c in frame.reshape(-1, 3)[::7]}
    assert (204, 204, 204) in colours                      # ground
    assert any(abs(r - 31) < 10 and abs(g - 78) < 10 and abs(b - 121) < 10 for r, g, b in colours)  # keel
    assert any(r > 240 and 110 < g < 140 and b < 30 for r, g, b in colours)   # GRF arrow / COP
    env.close()


def test_render_without_mode_warns_and_returns_none():
    env = FootStanceEnv()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


def test_a_folder_of_stances_draws_one_per_reset_seeded_and_carries_its_body_weight(tmp_path):
    """``stance=FOLDER``: each reset draws one of its stances from the environment's seeded
    generator (the same seed, the same sequence), and each episode takes that stance's own
    body weight unless one is given."""
    import dataclasses
    import gymnasium as gym
    from footenv.stance import load_stance, save_stance
    ref = load_stance()
    for name, weight in (("a", 650.0), ("b", 750.0), ("c", 850.0)):
        save_stance(dataclasses.replace(ref, synthetic=False, source=name, body_weight_N=weight),
                    tmp_path / f"{name}.csv")

    def weights(seed, **kwargs):
        env = gym.make("footenv/FootStance-v0", fidelity="fast", stance=tmp_path, **kwargs)
        env.reset(seed=seed)
        out = [env.unwrapped.body_weight_N]
        for _ in range(7):
            env.reset()
            out.append(env.unwrapped.body_weight_N)
        env.close()
        return out
    first = weights(3)
    assert first == weights(3)
    assert set(first) == {650.0, 750.0, 850.0}
    assert set(weights(3, body_weight_N=700.0)) == {700.0}
