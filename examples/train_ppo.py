"""Train Stable-Baselines3 PPO on footenv/FootStance-v0 and compare it with two baselines.

Needs the optional extra: ``pip install "footenv[rl]"`` (Stable-Baselines3 and
PyTorch). On 2 CPU cores the default run (20 000 steps, 2 environments in
subprocesses) takes a few minutes.

It prints the learning curve (mean return of the episodes finished in each
rollout), saves it as CSV and PNG, then evaluates three policies on the same
environment (default settings, no domain randomisation) and prints their mean
episode return:

* the trained PPO policy (deterministic: the mean action),
* the zero-action policy (the pylon held at its initial angle),
* the random policy (uniform actions from the action space).

Usage::

    python examples/train_ppo.py [--timesteps 20000] [--n-envs 2] [--seed 0] [--out ppo_footstance]
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path

import numpy as np

import gymnasium as gym

from footenv.envs import FOOT_STANCE_ID, register_envs

try:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv
except ImportError as exc:  # pragma: no cover - depends on the optional extra
    raise SystemExit(f"train_ppo.py needs Stable-Baselines3: pip install 'footenv[rl]' ({exc})")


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


# Faster physics for training: inertia scaling (x3) and a longer step (0.8 of the
# stability limit) run about 2.5 times faster than the env's accurate defaults,
# at a measured cost in dynamic accuracy (see the env docstring, BENCHMARKS.md).
TRAINING_SETTINGS = {"inertia_scale": 3.0, "physics_step_safety": 0.8}


def make_env() -> gym.Env:
    """One environment; registers first, so that it also works in a fresh worker process."""
    register_envs()
    return gym.make(FOOT_STANCE_ID, **TRAINING_SETTINGS)


def evaluate(env: gym.Env, policy, episodes: int, seed: int) -> list[float]:
    """Episode returns of ``policy(obs) -> action`` over ``episodes`` episodes."""
    returns = []
    for i in range(episodes):
        obs, _ = env.reset(seed=seed + i)
        total, done = 0.0, False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(policy(obs))
            total += reward
            done = terminated or truncated
        returns.append(total)
    return returns


def save_curve(rows, out: Path) -> None:
    with open(out / "learning_curve.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["timesteps", "mean_episode_return", "episodes", "wall_time_s"])
        w.writerows(rows)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot([r[0] for r in rows], [r[1] for r in rows], marker=".")
    ax.set_xlabel("environment steps")
    ax.set_ylabel("mean episode return")
    ax.set_title(f"PPO on {FOOT_STANCE_ID}")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "learning_curve.png", dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--timesteps", type=int, default=20_000, help="PPO training steps (default 20000)")
    p.add_argument("--n-envs", type=int, default=2, help="parallel environments, one process each (default 2)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--eval-episodes", type=int, default=5,
                   help="episodes per policy in the evaluation (default 5)")
    p.add_argument("--out", type=Path, default=Path("ppo_footstance"), help="output folder")
    args = p.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    register_envs()
    torch.set_num_threads(1)   # the physics is the bottleneck; leave the cores to the env processes

    vec_env = make_vec_env(make_env, n_envs=args.n_envs, seed=args.seed,
                           vec_env_cls=SubprocVecEnv if args.n_envs > 1 else None)
    model = PPO("MlpPolicy", vec_env, n_steps=256, batch_size=64, n_epochs=10, learning_rate=3e-4,
                gamma=0.99, gae_lambda=0.95, clip_range=0.2,
                policy_kwargs=dict(net_arch=[64, 64], log_std_init=-1.0), seed=args.seed, verbose=0)
    curve = LearningCurve()
    print(f"training PPO for {args.timesteps} steps on {args.n_envs} environment(s)")
    start = time.perf_counter()
    model.learn(total_timesteps=args.timesteps, callback=curve)
    train_s = time.perf_counter() - start
    vec_env.close()
    model.save(args.out / "ppo_footstance")
    save_curve(curve.rows, args.out)

    env = gym.make(FOOT_STANCE_ID, **TRAINING_SETTINGS)
    rng = np.random.default_rng(args.seed)
    low, high = env.action_space.low, env.action_space.high
    policies = {
        "ppo": lambda obs: model.predict(obs, deterministic=True)[0],
        "zero": lambda obs: np.zeros(env.action_space.shape, dtype=np.float32),
        "random": lambda obs: rng.uniform(low, high).astype(np.float32),
    }
    results = {}
    for name, policy in policies.items():
        returns = evaluate(env, policy, args.eval_episodes, seed=1000 + args.seed)
        results[name] = {"mean_return": float(np.mean(returns)), "std_return": float(np.std(returns)),
                         "returns": [float(r) for r in returns]}
    env.close()
    summary = {"timesteps": args.timesteps, "n_envs": args.n_envs, "train_wall_time_s": train_s,
               "steps_per_s": args.timesteps / train_s, "policies": results,
               "ppo_beats_zero": results["ppo"]["mean_return"] > results["zero"]["mean_return"],
               "ppo_beats_random": results["ppo"]["mean_return"] > results["random"]["mean_return"]}
    (args.out / "evaluation.json").write_text(json.dumps(summary, indent=2))
    print(f"\ntrained in {train_s:.0f} s ({summary['steps_per_s']:.0f} steps/s); "
          f"mean episode return over {args.eval_episodes} episodes:")
    for name, r in results.items():
        print(f"  {name:<7} {r['mean_return']:8.2f}  ± {r['std_return']:.2f}")
    print(f"PPO beats zero-action: {summary['ppo_beats_zero']}, beats random: {summary['ppo_beats_random']}")
    print(f"saved {args.out}/learning_curve.csv, learning_curve.png, evaluation.json, ppo_footstance.zip")
    return 0 if summary["ppo_beats_zero"] and summary["ppo_beats_random"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
