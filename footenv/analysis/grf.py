"""Smoothness of a simulated ground reaction force: its high-pass residual.

A force plate under a real foot (damped laminate, foam shell) shows no content
above a few tens of hertz during loaded stance; an undamped chain of rigid
segments striking the ground one after the other does. The measure: the
vertical GRF filtered by a 4th-order Butterworth high-pass above 30 Hz, run
forwards and backwards (zero phase, ``scipy.signal.filtfilt``) over the whole
record, then its RMS and peak over the loaded samples (applied load above 20 %
of body weight), in percent of body weight.

With ``subtract_load`` the filtered signal is the GRF minus the applied load: on a
measured stance the load itself has content above 30 Hz (a force plate's heel-strike
transient, low-passed at 20 Hz, still passes some), which is the data's and not the
contact's; the difference keeps only what the simulation adds. The replay's own metric
(``grf_highpass_*``) filters the GRF alone; the measured-stance benchmark
(:mod:`footenv.benchmarks.gait`) the difference.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

CUTOFF_HZ = 30.0
ORDER = 4
LOAD_THRESHOLD_BW = 0.2


@dataclass(frozen=True)
class GrfHighpass:
    rms_percent_bw: float
    peak_percent_bw: float
    samples: int
    cutoff_hz: float
    sample_rate_hz: float

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def grf_highpass(time_s, grf_vertical_N, applied_load_N, body_weight_N: float, *,
                 cutoff_hz: float = CUTOFF_HZ, order: int = ORDER,
                 load_threshold_bw: float = LOAD_THRESHOLD_BW, subtract_load: bool = False) -> GrfHighpass:
    """High-pass residual of the vertical GRF during loaded stance (see the module doc).

    ``time_s`` must be evenly sampled; ``applied_load_N`` is the load the foot
    carries (positive down on the foot), which selects the loaded samples and, with
    ``subtract_load``, is taken from the GRF before filtering.
    """
    from scipy.signal import butter, filtfilt

    t = np.asarray(time_s, dtype=float)
    f = np.asarray(grf_vertical_N, dtype=float)
    load = np.asarray(applied_load_N, dtype=float)
    if not (t.shape == f.shape == load.shape) or t.ndim != 1:
        raise ValueError(f"time_s, grf_vertical_N and applied_load_N must be 1-D of one length, got "
                         f"{t.shape}, {f.shape}, {load.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(f)) and np.all(np.isfinite(load))):
        raise ValueError("time_s, grf_vertical_N, applied_load_N: NaN or inf values are not allowed")
    if not body_weight_N > 0:
        raise ValueError(f"body_weight_N = {body_weight_N!r}: must be > 0")
    dt = np.diff(t)
    if dt.size < 1 or np.any(dt <= 0) or np.ptp(dt) > 1e-6 * np.mean(dt):
        raise ValueError("time_s: must be increasing and evenly sampled")
    fs = 1.0 / float(np.mean(dt))
    if not 0.0 < cutoff_hz < 0.5 * fs:
        raise ValueError(f"cutoff_hz = {cutoff_hz}: must lie below the Nyquist frequency {0.5 * fs:g} Hz")
    b, a = butter(order, cutoff_hz, btype="highpass", fs=fs)
    if f.size <= 3 * max(len(a), len(b)):
        raise ValueError(f"only {f.size} samples: the zero-phase filter needs more than {3 * max(len(a), len(b))}")
    residual = filtfilt(b, a, f - load if subtract_load else f)
    loaded = load > load_threshold_bw * body_weight_N
    if not loaded.any():
        raise ValueError(f"no sample has an applied load above {load_threshold_bw:g} BW")
    r = residual[loaded] / body_weight_N * 100.0
    return GrfHighpass(float(np.sqrt(np.mean(r**2))), float(np.max(np.abs(r))), int(loaded.sum()),
                       float(cutoff_hz), fs)
