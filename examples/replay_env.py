"""Step footenv/FootStance-v0 with the reference pylon angle and compare with replay().

The scripted policy (``env.unwrapped.reference_action()``) turns the pylon to
the reference stance's angle at the end of every step, which is what
``footenv.protocols.replay.replay(mode="contact")`` prescribes. With the same
physics settings the two must give the same GRF, COP and deflections; this
script runs both and prints the largest differences, the env's return and its
speed. ``--frames DIR`` also saves every 10th rendered frame as PNG.

Usage::

    python examples/replay_env.py [--inertia-scale 3] [--frames DIR]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import gymnasium as gym

from footenv.envs import FOOT_STANCE_ID, register_envs
from footenv.protocols.replay import replay

CHANNELS = {  # observation_si index -> (name, unit factor, unit)
    0: ("pylon angle", 1.0, "rad"),
    2: ("vertical GRF", 1.0, "N"),
    3: ("AP GRF", 1.0, "N"),
    4: ("COP (foot frame)", 1e3, "mm"),
    6: ("deflection back", 1e3, "mm"),
    7: ("deflection mid", 1e3, "mm"),
    8: ("deflection front", 1e3, "mm"),
}


def run_env(frames: Path | None = None, **env_kwargs):
    """One scripted episode; returns the SI observations (n_steps x 13), the return and the wall time."""
    register_envs()
    env = gym.make(FOOT_STANCE_ID, render_mode="rgb_array" if frames else None, **env_kwargs)
    env.reset(seed=0)
    rows, total, step = [], 0.0, 0
    start = time.perf_counter()
    while True:
        _, reward, terminated, truncated, info = env.step(env.unwrapped.reference_action())
        rows.append(info["observation_si"])
        total += reward
        step += 1
        if frames is not None and step % 10 == 0:
            import matplotlib.pyplot as plt
            frames.mkdir(parents=True, exist_ok=True)
            plt.imsave(frames / f"frame_{step:03d}.png", env.render())
        if terminated or truncated:
            break
    wall = time.perf_counter() - start
    settings = {"physics_step_s": env.unwrapped.model.physics_step_s,
                "inertia_scale": env.unwrapped.inertia_scale,
                "solver": {"iterations": env.unwrapped.model.iterations}}
    env.close()
    if terminated:
        raise RuntimeError(f"the scripted episode terminated: {info['termination_message']}")
    return np.array(rows), total, wall, settings


def replay_channels(result) -> dict[int, np.ndarray]:
    """The replay's record in the env's observation order."""
    cop = np.array([np.nan if c is None else c for c in result.cop_foot_m])
    return {0: np.array(result.pylon_angle_rad), 2: np.array(result.grf_vertical_N),
            3: np.array(result.grf_horizontal_N), 4: cop,
            6: np.array(result.deflection_m["back"]), 7: np.array(result.deflection_m["mid"]),
            8: np.array(result.deflection_m["front"])}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--inertia-scale", type=float, default=None, help="env and replay inertia_scale "
                   "(default: the env's default)")
    p.add_argument("--frames", type=Path, default=None, help="save every 10th frame as PNG here")
    args = p.parse_args(argv)
    kwargs = {} if args.inertia_scale is None else {"inertia_scale": args.inertia_scale}
    obs, total, wall, settings = run_env(args.frames, **kwargs)
    start = time.perf_counter()
    result = replay("contact", **settings)
    replay_wall = time.perf_counter() - start
    print(f"scripted env episode: {len(obs)} steps, return {total:.3f}, {len(obs) / wall:.1f} steps/s")
    print(f"replay(mode='contact'): {replay_wall:.2f} s wall; physics_step_s = "
          f"{settings['physics_step_s']:.3g} s, inertia_scale = {settings['inertia_scale']:g}")
    print(f"{'channel':<18} {'max |env - replay|':>20} {'range in replay':>24}")
    worst = 0.0
    for index, values in replay_channels(result).items():
        name, factor, unit = CHANNELS[index]
        diff = np.nanmax(np.abs(obs[:, index] - values)) * factor
        span = (np.nanmin(values) * factor, np.nanmax(values) * factor)
        print(f"{name:<18} {diff:>17.3g} {unit:<3}{span[0]:>12.4g} .. {span[1]:.4g} {unit}")
        worst = max(worst, diff / max(abs(span[0]), abs(span[1]), 1e-12))
    print(f"largest difference relative to the channel's range: {worst:.2e}")
    return 0 if worst < 1e-6 else 1


if __name__ == "__main__":
    raise SystemExit(main())
