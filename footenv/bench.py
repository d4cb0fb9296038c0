"""Benchmarks: wall time of every face against the thesis' figures, and the
accuracy of the default settings against the reference configuration.

Timings are medians of repeated runs on one process (one core). Accuracy is
measured, not assumed: the default settings are compared with the slowest,
most accurate configuration the model offers (``REFERENCE``: a quarter of the
stability limit as step, 40 solver iterations, contacts read on every substep,
unscaled inertia), over the stance replay in contact mode.
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from dataclasses import dataclass

import numpy as np

from .protocols.replay import replay
from . import validation as v

# the most accurate configuration of the model (see the module doc)
REFERENCE = {"step_safety": 0.25, "iterations": 40, "contact_samples": None, "inertia_scale": 1.0}


def machine_info() -> dict:
    """CPU, Python and pymunk versions of this machine."""
    import pymunk
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(),
            "pymunk": pymunk.version, "chipmunk": pymunk.chipmunk_version.split("-")[0],
            "numpy": np.__version__, "platform": platform.platform()}


def timed(fn, repeats: int) -> dict:
    """Median, min and max wall time [s] of ``fn()`` over ``repeats`` runs."""
    times = []
    for _ in range(v.positive_int("repeats", repeats)):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return {"median_s": statistics.median(times), "min_s": min(times), "max_s": max(times),
            "repeats": len(times)}


@dataclass
class SignalError:
    grf_error_percent: float          # max |ΔGRF| over loaded samples / peak GRF
    deflection_error_percent: float   # max over markers of max |Δdeflection| / peak |deflection|
    cop_error_mm: float

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def replay_error(result, reference) -> SignalError:
    """Errors of one contact replay against another run of the same stance."""
    applied = -np.array(reference.applied_vertical_N)
    loaded = applied > 0.2 * reference.body_weight_N
    g, g0 = np.array(result.grf_vertical_N), np.array(reference.grf_vertical_N)
    grf = float(np.max(np.abs(g - g0)[loaded]) / np.max(np.abs(g0)) * 100)
    defl = 0.0
    for key in ("back", "mid", "front"):
        d, d0 = np.array(result.deflection_m[key]), np.array(reference.deflection_m[key])
        defl = max(defl, float(np.max(np.abs(d - d0)) / np.max(np.abs(d0)) * 100))
    c = np.array([np.nan if x is None else x for x in result.cop_foot_m])
    c0 = np.array([np.nan if x is None else x for x in reference.cop_foot_m])
    cop = float(np.nanmax(np.abs(c - c0)[loaded]) * 1e3)
    return SignalError(grf, defl, cop)
