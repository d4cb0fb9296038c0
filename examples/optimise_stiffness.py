"""Find the keel and heel stiffness factors that give a target roll-over radius and heel stiffness.

An optimisation on the sweep's API: each evaluation is one sweep case
(``footenv.sweep.evaluate_case``: the heel10 bench test and a contact stance
replay), scipy's ``least_squares`` moves the two factors, and the result is
checked by a fresh stance replay and bench test run directly on the protocols.

    python examples/optimise_stiffness.py [--ros-radius-m 0.44] [--heel10-n-per-mm 14] [--fidelity fast]
                                          [--max-evaluations 25] [--require-targets]

Targets: a roll-over radius (contact replay of the reference stance, 80 kg)
and the secant stiffness of the heel10 bench test (fixed-point, §3.2.1).
Within the factors' bounds (0.3 to 3) the shipped foot need not reach both: the
default 44 cm came out at 37.4 cm. A target missed by more than 2 % is reported,
and fails the script (exit code 1) only with ``--require-targets``.

``FOOTENV_EXAMPLE_QUICK=1`` (the test suite's short run): the fast preset and
one least-squares step, a smoke test of the loop rather than an optimum.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from scipy.optimize import least_squares

from footenv.protocols.quasistatic import run_quasistatic
from footenv.protocols.replay import replay
from footenv.sweep import evaluate_case, spec_from_dict
from footenv.chain.fidelity import FIDELITY_NAMES

BENCH = {"tests": ["heel10"], "method": "fixed-point", "points": 4}
MISS_PERCENT = 2.0      # a target missed by more than this is reported
QUICK = os.environ.get("FOOTENV_EXAMPLE_QUICK", "") not in ("", "0")


def evaluate(keel: float, heel: float, fidelity: str | None) -> dict:
    parameters = {"keel_stiffness_scale": keel, "heel_stiffness_scale": heel}
    if fidelity:
        parameters["fidelity"] = fidelity
    spec = spec_from_dict({"parameters": parameters,
                           "protocols": {"bench": BENCH, "replay": {"mode": "contact"}}})
    row = evaluate_case(spec.cases()[0])
    if row["status"] != "ok":
        raise RuntimeError(f"keel {keel:.4f}, heel {heel:.4f}: {row['error']}")
    return row


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ros-radius-m", type=float, default=0.44, help="target roll-over radius [m]")
    p.add_argument("--heel10-n-per-mm", type=float, default=14.0,
                   help="target heel10 secant stiffness [N/mm]")
    p.add_argument("--fidelity", choices=FIDELITY_NAMES, default="fast" if QUICK else None,
                   help="fidelity preset of the evaluations (default: the model's; fast with "
                        "FOOTENV_EXAMPLE_QUICK=1)")
    p.add_argument("--max-evaluations", type=int, default=1 if QUICK else 25,
                   help="least-squares evaluations at most (default 25; 1 with FOOTENV_EXAMPLE_QUICK=1)")
    p.add_argument("--require-targets", action="store_true",
                   help=f"exit with code 1 when the optimum misses a target by more than {MISS_PERCENT:g} %% "
                        "(default: report the miss, exit 0)")
    args = p.parse_args()
    target = np.array([args.ros_radius_m, args.heel10_n_per_mm * 1e3])
    log = []

    def residuals(x):
        row = evaluate(x[0], x[1], args.fidelity)
        got = np.array([row["ros_radius_m"], row["bench_heel10_secant_stiffness_N_per_m"]])
        log.append((*x, *got))
        print(f"  keel {x[0]:.4f}  heel {x[1]:.4f}  ->  ROS {got[0] * 100:.2f} cm, "
              f"heel10 {got[1] / 1e3:.3f} N/mm", flush=True)
        return (got - target) / target

    start = time.perf_counter()
    print(f"target: ROS radius {target[0] * 100:.1f} cm, heel10 secant stiffness {target[1] / 1e3:.2f} N/mm")
    # finite differences over 5 % steps: the contact replay is not smooth on a finer scale
    fit = least_squares(residuals, x0=[1.0, 1.0], bounds=([0.3, 0.3], [3.0, 3.0]), diff_step=0.05,
                        xtol=5e-3, ftol=1e-3, max_nfev=args.max_evaluations)
    keel, heel = fit.x
    print(f"{len(log)} evaluations in {time.perf_counter() - start:.0f} s: keel {keel:.4f}, heel {heel:.4f} "
          f"({fit.message})")

    # the check: the protocols themselves, outside the sweep machinery
    scale = {"keel": keel, "heel": heel}
    extra = {"fidelity": args.fidelity} if args.fidelity else {}
    r = replay("contact", stiffness_scale=scale, **extra)
    b = run_quasistatic("heel10", method="fixed-point", points=BENCH["points"], stiffness_scale=scale, **extra)
    got = np.array([r.ros["radius_m"], b.secant_stiffness_N_per_m])
    err = 100 * (got - target) / target
    print(f"check replay: ROS radius {got[0] * 100:.2f} cm ({err[0]:+.2f} %), "
          f"heel10 {got[1] / 1e3:.3f} N/mm ({err[1]:+.2f} %)")
    missed = [name for name, e in zip(("ROS radius", "heel10 stiffness"), err) if abs(e) > MISS_PERCENT]
    if missed:
        why = ("the search stopped at --max-evaluations" if fit.status == 0 else
               "within the factors' bounds the foot does not reach it")
        message = f"the optimum misses {' and '.join(missed)} by more than {MISS_PERCENT:g} %: {why}"
        if args.require_targets:
            raise SystemExit(message)
        print(f"note: {message}")


if __name__ == "__main__":
    main()
