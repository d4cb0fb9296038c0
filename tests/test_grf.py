"""GRF smoothness: the high-pass residual of the vertical GRF during loaded stance."""

import numpy as np
import pytest

from footenv.analysis.grf import grf_highpass

BW = 800.0


def _stance(fs=1000.0, duration=1.0):
    t = np.arange(0.0, duration, 1.0 / fs)
    load = BW * np.sin(np.pi * t / duration) ** 2            # smooth: nothing above a few hertz
    return t, load


def test_a_smooth_grf_has_no_residual_and_a_40_hz_ripple_is_measured():
    t, load = _stance()
    smooth = grf_highpass(t, load, load, BW)
    assert smooth.rms_percent_bw < 0.01 and smooth.peak_percent_bw < 0.05
    ripple = 0.01 * BW * np.sin(2 * np.pi * 40.0 * t)            # 1 % BW at 40 Hz, above the cut-off
    r = grf_highpass(t, load + ripple, load, BW)
    # zero phase: the Butterworth magnitude squared, (f/fc)^8 / (1 + (f/fc)^8) at 40 Hz
    gain = (40 / 30) ** 8 / (1 + (40 / 30) ** 8)
    assert r.rms_percent_bw == pytest.approx(gain / np.sqrt(2), rel=0.02)   # RMS of a sine: A/√2
    assert r.peak_percent_bw == pytest.approx(gain, rel=0.03)
    slow = 0.01 * BW * np.sin(2 * np.pi * 8.0 * t)               # below it: filtered out
    assert grf_highpass(t, load + slow, load, BW).rms_percent_bw < 0.05


def test_only_loaded_samples_count():
    t, load = _stance()
    spike = np.zeros_like(t)
    spike[10] = 0.05 * BW                                        # at 0.01 s the load is < 20 % BW
    assert grf_highpass(t, load + spike, load, BW).peak_percent_bw < 0.05


@pytest.mark.parametrize("kwargs, match", [
    (dict(cutoff_hz=600.0), "Nyquist"),
    (dict(body_weight_N=0.0), "body_weight_N"),
])
def test_bad_input_is_refused(kwargs, match):
    t, load = _stance()
    args = dict(body_weight_N=BW)
    args.update(kwargs)
    bw = args.pop("body_weight_N")
    with pytest.raises(ValueError, match=match):
        grf_highpass(t, load, load, bw, **args)
