"""Train Stable-Baselines3 PPO on footenv/FootStance-v0 with several seeds; evaluate on randomised episodes.

Needs the optional extra: ``pip install "footenv[rl]"`` (Stable-Baselines3 and
PyTorch). On 2 CPU cores one training seed (20 000 steps, 2 environments in
subprocesses) takes a few minutes.

For each training seed it trains PPO with domain randomisation on (Young's
modulus, joint damping and body weight drawn at every reset), prints and saves
the learning curve, then evaluates on the same set of randomised episodes
(seeds 1000, 1001, ...: each episode its own E, damping and body weight) four
policies:

* the trained PPO policy (deterministic: the mean action),
* the scripted reference policy (``reference_action()``: the reference pylon angle),
* the zero-action policy (the pylon held at its initial angle),
* the random policy (uniform actions from the action space).

It reports, per policy, the mean episode return of each training seed and the
mean ± standard deviation of those means across seeds (the baselines do not
depend on the training seed except through the random policy's generator).

Usage::

    python examples/train_ppo.py [--timesteps 20000] [--n-envs 2] [--seeds 0 1 2] [--eval-episodes 10] [--out ppo_footstance]

``FOOTENV_EXAMPLE_QUICK=1`` (the test suite's short run): 512 steps, one environment, one
seed, one evaluation episode; there, without Stable-Baselines3 installed, the script says
so and evaluates only the baselines (reference, zero, random) instead of failing.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import time
from pathlib import Path

import numpy as np

import gymnasium as gym

from footenv.envs import FOOT_STANCE_ID, register_envs

QUICK = os.environ.get("FOOTENV_EXAMPLE_QUICK", "") not in ("", "0")
try:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv
    MISSING_RL = None
except ImportError as exc:  # pragma: no cover - depends on the optional extra
    MISSING_RL = f"train_ppo.py needs Stable-Baselines3: pip install 'footenv[rl]' ({exc})"
    if not QUICK:
        raise SystemExit(MISSING_RL)
    BaseCallback = object


class LearningCurve(BaseCallback):
    """Mean return of the episodes that finished in each rollout, with the step count."""

    def __init__(self):
        super().__init__()
        self.rows: list[tuple[int, float, int, float]] = []   # steps, mean return, episodes, wall s
        self._returns: list[float] = []
        self._start = time.perf_counter()

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            if "episode" in info:   # added by the Monitor wrapper at the end of an episode
                self._returns.append(float(info["episode"]["r"]))
        return True

    def _on_rollout_end(self) -> None:
        if not self._returns:
            return
        row = (self.num_timesteps, float(np.mean(self._returns)), len(self._returns),
               time.perf_counter() - self._start)
        self.rows.append(row)
        print(f"  steps {row[0]:>7d}   mean return {row[1]:8.2f}   ({row[2]} episodes, {row[3]:5.0f} s)",
              flush=True)
        self._returns = []


# Faster physics for training: the "fast" fidelity preset (a reduced chain, see
# footenv.chain.fidelity and BENCHMARKS.md for its accuracy), for training and evaluation.
TRAINING_SETTINGS = {"fidelity": "fast"}


def make_env() -> gym.Env:
    """One randomised training environment; registers first, so it also works in a worker process."""
    register_envs()
    return gym.make(FOOT_STANCE_ID, domain_randomization=True, **TRAINING_SETTINGS)


def evaluate(env: gym.Env, policy, episodes: int, seed: int) -> list[float]:
    """Episode returns of ``policy(obs, env) -> action`` over episodes reset with seeds seed, seed+1, ..."""
    returns = []
    for i in range(episodes):
        obs, _ = env.reset(seed=seed + i)
        total, done = 0.0, False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(policy(obs, env))
            total += reward
            done = terminated or truncated
        returns.append(total)
    return returns


def save_curves(curves: dict, out: Path) -> None:
    """Learning curves of every seed as CSV and one PNG."""
    with open(out / "learning_curve.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["seed", "timesteps", "mean_episode_return", "episodes", "wall_time_s"])
        for seed, rows in curves.items():
            w.writerows([(seed, *row) for row in rows])
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for seed, rows in curves.items():
        ax.plot([r[0] for r in rows], [r[1] for r in rows], marker=".", label=f"seed {seed}")
    ax.set_xlabel("environment steps")
    ax.set_ylabel("mean return of the rollout's episodes")
    ax.set_title(f"PPO on {FOOT_STANCE_ID}, domain randomisation on\n(SYNTHETIC reference stance)",
                 fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "learning_curve.png", dpi=120)
    plt.close(fig)


def train(seed: int, args) -> tuple:
    """PPO trained with ``seed``; returns (model, learning-curve rows, wall time [s])."""
    vec_env = make_vec_env(make_env, n_envs=args.n_envs, seed=seed,
                           vec_env_cls=SubprocVecEnv if args.n_envs > 1 else None)
    model = PPO("MlpPolicy", vec_env, n_steps=256, batch_size=64, n_epochs=10, learning_rate=3e-4,
                gamma=0.99, gae_lambda=0.95, clip_range=0.2,
                policy_kwargs=dict(net_arch=[64, 64], log_std_init=-1.0), seed=seed, verbose=0)
    curve = LearningCurve()
    print(f"seed {seed}: training PPO for {args.timesteps} steps on {args.n_envs} environment(s)", flush=True)
    start = time.perf_counter()
    model.learn(total_timesteps=args.timesteps, callback=curve)
    wall = time.perf_counter() - start
    vec_env.close()
    return model, curve.rows, wall


def _stats(values) -> dict:
    return {"mean": float(np.mean(values)), "std": float(np.std(values)), "values": [float(v) for v in values]}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    quick = " (FOOTENV_EXAMPLE_QUICK=1: {})" if QUICK else ""
    p.add_argument("--timesteps", type=int, default=512 if QUICK else 20_000,
                   help="PPO training steps per seed (default 20000)" + quick.format(512))
    p.add_argument("--n-envs", type=int, default=1 if QUICK else 2,
                   help="parallel environments, one process each (default 2)" + quick.format(1))
    p.add_argument("--seeds", type=int, nargs="+", default=[0] if QUICK else [0, 1, 2],
                   help="training seeds (default 0 1 2)" + quick.format(0))
    p.add_argument("--eval-episodes", type=int, default=1 if QUICK else 10,
                   help="randomised evaluation episodes per policy (default 10)" + quick.format(1))
    p.add_argument("--out", type=Path, default=Path("ppo_footstance"), help="output folder")
    args = p.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    register_envs()
    if MISSING_RL:
        return baselines_only(args)
    torch.set_num_threads(1)   # the physics is the bottleneck; leave the cores to the env processes
    settings = dict(TRAINING_SETTINGS)
    env = gym.make(FOOT_STANCE_ID, domain_randomization=True, **settings)
    low, high = env.action_space.low, env.action_space.high
    eval_seed = 1000

    def fixed(name):
        return {"reference": lambda obs, e: e.unwrapped.reference_action().astype(np.float32),
                "zero": lambda obs, e: np.zeros(e.action_space.shape, dtype=np.float32)}[name]

    # Deterministic baselines: the same randomised episodes for every training seed.
    baseline = {name: evaluate(env, fixed(name), args.eval_episodes, eval_seed) for name in ("reference", "zero")}
    per_seed, curves = [], {}
    for seed in args.seeds:
        model, rows, wall = train(seed, args)
        model.save(args.out / f"ppo_seed{seed}")
        curves[seed] = rows
        rng = np.random.default_rng(seed)
        returns = {
            "ppo": evaluate(env, lambda obs, e: model.predict(obs, deterministic=True)[0],
                            args.eval_episodes, eval_seed),
            "random": evaluate(env, lambda obs, e: rng.uniform(low, high).astype(np.float32),
                               args.eval_episodes, eval_seed),
            **baseline,
        }
        per_seed.append({"seed": seed, "train_wall_time_s": wall, "steps_per_s": args.timesteps / wall,
                         "returns": {k: [float(x) for x in v] for k, v in returns.items()},
                         "mean_return": {k: float(np.mean(v)) for k, v in returns.items()}})
        print(f"seed {seed}: trained in {wall:.0f} s ({args.timesteps / wall:.0f} steps/s); mean return over "
              f"{args.eval_episodes} randomised episodes: " +
              ", ".join(f"{k} {np.mean(v):.1f}" for k, v in returns.items()), flush=True)
    env.close()
    save_curves(curves, args.out)
    policies = ("ppo", "reference", "zero", "random")
    across = {k: _stats([s["mean_return"][k] for s in per_seed]) for k in policies}
    summary = {"timesteps_per_seed": args.timesteps, "n_envs": args.n_envs, "seeds": args.seeds,
               "env_settings": settings, "domain_randomization": True,
               "evaluation_episodes": args.eval_episodes, "evaluation_seeds": [eval_seed, eval_seed + args.eval_episodes - 1],
               "mean_return_across_seeds": across, "per_seed": per_seed,
               "ppo_beats_zero_every_seed": all(s["mean_return"]["ppo"] > s["mean_return"]["zero"] for s in per_seed),
               "ppo_beats_random_every_seed": all(s["mean_return"]["ppo"] > s["mean_return"]["random"] for s in per_seed)}
    (args.out / "evaluation.json").write_text(json.dumps(summary, indent=2))
    print(f"\nmean episode return on {args.eval_episodes} randomised episodes, mean ± std across "
          f"{len(args.seeds)} training seed(s):")
    for name in policies:
        print(f"  {name:<9} {across[name]['mean']:8.2f} ± {across[name]['std']:.2f}")
    print(f"PPO beats zero-action for every seed: {summary['ppo_beats_zero_every_seed']}, "
          f"beats random: {summary['ppo_beats_random_every_seed']}")
    print(f"saved {args.out}/learning_curve.csv, learning_curve.png, evaluation.json, ppo_seed*.zip")
    return 0


def baselines_only(args) -> int:
    """Without Stable-Baselines3 (quick runs only): the baselines on the evaluation episodes."""
    print(f"{MISSING_RL}\ntraining skipped; the baselines only:", flush=True)
    env = gym.make(FOOT_STANCE_ID, domain_randomization=True, **TRAINING_SETTINGS)
    low, high = env.action_space.low, env.action_space.high
    rng = np.random.default_rng(0)
    policies = {"reference": lambda obs, e: e.unwrapped.reference_action().astype(np.float32),
                "zero": lambda obs, e: np.zeros(e.action_space.shape, dtype=np.float32),
                "random": lambda obs, e: rng.uniform(low, high).astype(np.float32)}
    for name, policy in policies.items():
        returns = evaluate(env, policy, args.eval_episodes, 1000)
        print(f"  {name:<9} mean return {np.mean(returns):8.2f} over {args.eval_episodes} randomised episode(s)")
    env.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
