"""Every script in examples/ runs on its defaults and exits 0 (shortened where it trains,
optimises or co-simulates: FOOTENV_EXAMPLE_QUICK=1 or a shorter duration).

Each runs in a subprocess from a temporary folder, bounded in time; about 40 s for all
of them on 2 cores, so they are in the ``slow`` set (``python -m pytest -m slow``, run by CI). train_ppo.py trains only where Stable-Baselines3 (``footenv[rl]``,
PyTorch) is installed; without it the quick run evaluates the baselines and says so.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES_DIR = Path(__file__).resolve().parents[1] / "examples"
TIMEOUT_S = 180

# script (relative to examples/) -> (arguments, text its output must contain)
RUNS = {
    "replay_env.py": ([], "largest difference"),
    "optimise_stiffness.py": ([], "check replay: ROS radius"),
    "train_ppo.py": (["--out", "ppo"], "mean return" if importlib.util.find_spec("stable_baselines3") is None
                     else "saved ppo/learning_curve.csv"),
    "cosim_fmpy.py": (["--duration", "0.3", "--plot", "cosim.png"], "co-simulated 0.3 s"),
    "lowerlimb/lowerlimb.py": (["--duration", "0.15", "--plot", "lowerlimb.png"], "plot: lowerlimb.png"),
    "measured_stance.py": (["--fidelity", "fast", "--plot", "stance.png"], "wrote stance.png"),
    "heel_strike.py": (["--fidelity", "fast"], "fast: largest pivot gap"),
    # needs recordings downloaded by hand (its doc): here only its command line
    "public_stances.py": (["--help"], "two public recordings"),
}


def test_every_example_script_is_run_here():
    scripts = {p.relative_to(EXAMPLES_DIR).as_posix() for p in EXAMPLES_DIR.rglob("*.py")}
    assert scripts == set(RUNS), f"examples not run by this test: {sorted(scripts - set(RUNS))}"


@pytest.mark.slow
@pytest.mark.parametrize("script", sorted(RUNS))
def test_example_runs_and_exits_0(script, tmp_path):
    args, expected = RUNS[script]
    env = {**os.environ, "FOOTENV_EXAMPLE_QUICK": "1", "MPLBACKEND": "Agg"}
    done = subprocess.run([sys.executable, str(EXAMPLES_DIR / script), *args], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=TIMEOUT_S)
    assert done.returncode == 0, f"{script} exited {done.returncode}:\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}"
    assert expected in done.stdout, f"{script}: {expected!r} not in its output:\n{done.stdout[-2000:]}"
