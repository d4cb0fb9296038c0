"""Tests for footenv.stance: the synthetic reference stance and stance CSV loading."""

from importlib import resources

import numpy as np
import pytest

from footenv.stance import (
    COLUMN_NAMES,
    StanceData,
    load_stance,
    save_stance,
    synthetic_reference_stance,
    validate_body_weight,
    write_reference_stance,
)

BODY_WEIGHT_80KG_N = 80.0 * 9.80665
STANCE_THRESHOLD_N = 20.0


CHANNELS = ("time_s", "pylon_angle_rad", "grf_vertical_bw", "grf_ap_bw", "cop_fraction")


@pytest.fixture(scope="module", params=["shipped", "generated"])
def reference(request):
    """The shipped reference file, and the generator's output it must equal."""
    return load_stance() if request.param == "shipped" else synthetic_reference_stance()


def _stance_fraction(stance):
    return stance.time_s / stance.duration_s


def _local_maxima(values):
    return [i for i in range(1, len(values) - 1) if values[i - 1] < values[i] >= values[i + 1]]


def _central_dip_depth_bw(s, vgrf):
    """Largest drop, between 25 % and 75 % stance, below the lower of the maxima
    before and after the sample (0 for a curve without a central valley)."""
    depth = 0.0
    for i in np.flatnonzero((s >= 0.25) & (s <= 0.75)):
        shoulder = min(vgrf[: i + 1].max(), vgrf[i:].max())
        depth = max(depth, shoulder - vgrf[i])
    return depth


# ------------------------------------------------------------ reference features


def test_reference_is_marked_synthetic_and_has_100_samples_over_1_23_s(reference):
    assert reference.synthetic is True
    assert reference.time_s.size == 100
    assert reference.time_s[0] == 0.0
    assert reference.duration_s == pytest.approx(1.23)


def test_shipped_csv_equals_generator_output(tmp_path):
    """The shipped CSV is the generator's output: the same header, and every value within a
    few units in the last place (libm's sin and cos may round differently from one numpy
    build to the next, and the CSV holds the shortest repr of each float)."""
    shipped = resources.files("footenv").joinpath("data/stance_reference.csv").read_text("utf-8")
    regenerated = write_reference_stance(tmp_path / "ref.csv").read_text("utf-8")
    comments = [line for line in shipped.splitlines() if line.startswith("#")]
    assert comments == [line for line in regenerated.splitlines() if line.startswith("#")]
    shipped_data, generated = load_stance(), synthetic_reference_stance()
    for field in CHANNELS:
        np.testing.assert_allclose(getattr(shipped_data, field), getattr(generated, field),
                                   rtol=1e-14, atol=1e-15, err_msg=field)


def test_embedded_reference_source():
    assert load_stance().source == "footenv/data/stance_reference.csv (embedded reference)"


def test_reference_header_comment_says_synthetic():
    text = resources.files("footenv").joinpath("data/stance_reference.csv").read_text("utf-8")
    comments = [line for line in text.splitlines() if line.startswith("#")]
    assert any("synthetic" in line.lower() and "not measured" in line.lower() for line in comments)


def test_vertical_grf_stays_below_body_weight_and_above_stance_threshold(reference):
    vgrf = reference.grf_vertical_bw
    assert 0.85 <= vgrf.max() <= 0.95
    assert vgrf.max() < 1.0
    forces_N = reference.grf_vertical_N(BODY_WEIGHT_80KG_N)
    assert np.all(forces_N > STANCE_THRESHOLD_N)
    assert forces_N[0] < 1.25 * STANCE_THRESHOLD_N
    assert forces_N[-1] < 1.25 * STANCE_THRESHOLD_N


def test_vertical_grf_has_no_central_dip(reference):
    s = _stance_fraction(reference)
    assert _central_dip_depth_bw(s, reference.grf_vertical_bw) < 0.03


def test_dip_check_detects_an_able_bodied_double_hump(reference):
    s = _stance_fraction(reference)
    double_hump = 1.1 * np.exp(-0.5 * ((s - 0.25) / 0.1) ** 2) + 1.1 * np.exp(
        -0.5 * ((s - 0.75) / 0.1) ** 2
    )
    assert _central_dip_depth_bw(s, double_hump) > 0.3


def test_vertical_grf_has_a_small_peak_near_55_percent(reference):
    s = _stance_fraction(reference)
    vgrf = reference.grf_vertical_bw
    peaks = [i for i in _local_maxima(vgrf) if 0.35 <= s[i] <= 0.75]
    assert len(peaks) == 1
    peak = peaks[0]
    assert 0.50 <= s[peak] <= 0.60
    shoulders = vgrf[((s > 0.40) & (s < 0.45)) | ((s > 0.65) & (s < 0.70))]
    prominence_bw = vgrf[peak] - shoulders.max()
    assert 0.02 <= prominence_bw <= 0.10


def test_vertical_grf_rises_and_falls_smoothly(reference):
    s = _stance_fraction(reference)
    vgrf = reference.grf_vertical_bw
    assert np.all(np.diff(vgrf[s <= 0.2]) > 0)
    assert np.all(np.diff(vgrf[s >= 0.8]) < 0)


def test_ap_grf_braking_and_propulsive_peaks(reference):
    s = _stance_fraction(reference)
    ap = reference.grf_ap_bw
    assert 0.15 <= s[np.argmin(ap)] <= 0.25
    assert ap.min() == pytest.approx(-0.10, abs=0.02)
    assert 0.80 <= s[np.argmax(ap)] <= 0.90
    assert ap.max() == pytest.approx(0.12, abs=0.02)
    assert abs(ap[0]) < 0.005 and abs(ap[-1]) < 0.005


def test_ap_grf_has_small_anomalous_peak_near_50_percent(reference):
    s = _stance_fraction(reference)
    ap = reference.grf_ap_bw
    peaks = [i for i in _local_maxima(ap) if 0.40 <= s[i] <= 0.60]
    assert len(peaks) == 1
    height_bw = ap[peaks[0]]
    assert 0.45 <= s[peaks[0]] <= 0.55
    assert 0.01 <= height_bw < 0.5 * ap.max()


def test_cop_progresses_from_heel_to_forefoot(reference):
    s = _stance_fraction(reference)
    cop_percent = 100.0 * reference.cop_fraction
    assert np.all(np.diff(cop_percent) >= 0)
    assert np.all((cop_percent >= 0) & (cop_percent <= 100))
    assert np.all(cop_percent[s <= 0.5] < 35)
    assert np.all(cop_percent[s <= 0.5] >= 10)
    assert np.all(cop_percent[s >= 0.8] > 70)
    assert np.all(cop_percent[s >= 0.8] <= 90)
    # Most of the heel-to-forefoot travel happens between 50 % and 80 % stance.
    travel = np.interp(0.8, s, cop_percent) - np.interp(0.5, s, cop_percent)
    assert travel > 0.7 * (cop_percent[-1] - cop_percent[0])


def test_pylon_angle_goes_from_foot_ahead_to_foot_behind(reference):
    angle = reference.pylon_angle_rad
    assert np.all(np.diff(angle) < 0)
    assert angle[0] == pytest.approx(0.35)
    assert angle[-1] == pytest.approx(-0.35)
    assert np.degrees(angle[0]) > 15.0  # larger strike inclination than ISO 22675


def test_generator_rejects_bad_arguments():
    with pytest.raises(ValueError, match="n must be an integer >= 10"):
        synthetic_reference_stance(n=5)
    with pytest.raises(ValueError, match="duration_s must be a positive"):
        synthetic_reference_stance(duration_s=0.0)


# ------------------------------------------------------------ StanceData methods


def test_forces_in_newtons(reference):
    np.testing.assert_allclose(reference.grf_vertical_N(700.0), 700.0 * reference.grf_vertical_bw)
    np.testing.assert_allclose(reference.grf_ap_N(700.0), 700.0 * reference.grf_ap_bw)
    with pytest.raises(ValueError, match="body_weight_N"):
        reference.grf_vertical_N(-700.0)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), "heavy", None, True])
def test_validate_body_weight_rejects(bad):
    with pytest.raises(ValueError, match="body_weight_N must be a positive finite"):
        validate_body_weight(bad)


def test_validate_body_weight_accepts():
    assert validate_body_weight(784) == 784.0


def test_interpolate_is_linear_between_samples(reference):
    t0, t1 = reference.time_s[40], reference.time_s[41]
    values = reference.interpolate(0.25 * t0 + 0.75 * t1)
    expected = 0.25 * reference.grf_vertical_bw[40] + 0.75 * reference.grf_vertical_bw[41]
    assert values["grf_vertical_bw"] == pytest.approx(expected, rel=1e-12)
    assert set(values) == set(CHANNELS)
    end = reference.interpolate(reference.duration_s)
    assert end["cop_fraction"] == pytest.approx(reference.cop_fraction[-1])


@pytest.mark.parametrize("t", [-0.001, 1.2301, float("nan")])
def test_interpolate_rejects_times_outside_stance(reference, t):
    with pytest.raises(ValueError, match="outside the stance"):
        reference.interpolate(t)


def test_to_dict(reference):
    data = reference.to_dict()
    assert data["synthetic"] is True
    assert len(data["time_s"]) == 100
    assert data["cop_fraction"][0] == pytest.approx(0.12)


def test_stance_data_arrays_are_read_only(reference):
    with pytest.raises(ValueError):
        reference.grf_vertical_bw[0] = 2.0


def test_stance_data_validates_fields():
    good = synthetic_reference_stance(n=12).to_dict()
    channels = {k: v for k, v in good.items() if k not in ("synthetic", "source")}
    with pytest.raises(ValueError, match=r"cop_fraction\[3\] = 1.5 is outside"):
        StanceData(**{**channels, "cop_fraction": [0.1] * 3 + [1.5] + [0.9] * 8})
    with pytest.raises(ValueError, match="same length"):
        StanceData(**{**channels, "grf_ap_bw": [0.0] * 11})
    with pytest.raises(ValueError, match="must start at 0"):
        StanceData(**{**channels, "time_s": np.array(channels["time_s"]) + 1.0})


# ------------------------------------------------------------ user files


def _write_stance_csv(path, rows, header=COLUMN_NAMES, comments=("user data",)):
    lines = [f"# {c}" for c in comments] + [",".join(header)]
    lines += [",".join(str(v) for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def _good_rows(n=12):
    s = np.linspace(0.0, 1.0, n)
    return [
        [repr(float(value)) for value in (
            0.5 + 0.8 * x, 0.3 - 0.6 * x, 0.05 + 0.8 * np.sin(np.pi * x),
            0.1 * np.sin(2 * np.pi * x), 10 + 80 * x)]
        for x in s
    ]


def test_round_trip_write_read(tmp_path):
    original = synthetic_reference_stance(n=37, duration_s=0.9)
    path = save_stance(original, tmp_path / "mine.csv", comments=["trial 3"])
    loaded = load_stance(path)
    for field in ("time_s", "pylon_angle_rad", "grf_vertical_bw", "grf_ap_bw"):
        np.testing.assert_array_equal(getattr(loaded, field), getattr(original, field))
    np.testing.assert_allclose(loaded.cop_fraction, original.cop_fraction, rtol=1e-15)
    assert loaded.synthetic is True
    assert loaded.source == str(path)


def test_user_file_time_is_shifted_to_zero_and_not_synthetic(tmp_path):
    path = _write_stance_csv(tmp_path / "lab.csv", _good_rows())
    loaded = load_stance(path)
    assert loaded.synthetic is False
    assert loaded.time_s[0] == 0.0
    assert loaded.duration_s == pytest.approx(0.8)
    assert loaded.cop_fraction[-1] == pytest.approx(0.9)


def test_columns_in_any_order_with_spaces(tmp_path):
    rows = [list(reversed(r)) for r in _good_rows()]
    header = [f" {name} " for name in reversed(COLUMN_NAMES)]
    loaded = load_stance(_write_stance_csv(tmp_path / "rev.csv", rows, header=header))
    assert loaded.pylon_angle_rad[0] == pytest.approx(0.3)


def _with_value(rows, row_index, column, text):
    rows = [list(r) for r in rows]
    rows[row_index][COLUMN_NAMES.index(column)] = text
    return rows


@pytest.mark.parametrize(
    "column, row_index, text, expected",
    [
        ("grf_ap_bw", 4, "abc", r"column 'grf_ap_bw', row 5: 'abc' is not a number"),
        ("grf_vertical_bw", 2, "nan", r"column 'grf_vertical_bw', row 3: value 'nan' is not finite"),
        ("pylon_angle_rad", 6, "inf", r"column 'pylon_angle_rad', row 7: value 'inf' is not finite"),
        ("grf_vertical_bw", 8, "-0.01",
         r"column 'grf_vertical_bw', row 9: .* outside the allowed range 0\.\.5"),
        ("cop_percent_foot", 10, "101",
         r"column 'cop_percent_foot', row 11: .* outside the allowed range 0\.\.100"),
        ("cop_percent_foot", 0, "-2", r"column 'cop_percent_foot', row 1: .* outside"),
        ("pylon_angle_rad", 3, "20", r"column 'pylon_angle_rad', row 4: .*radians, not degrees"),
        ("time_s", 5, "0.6",
         r"column 'time_s', row 6: .* not greater than .* row 5; time must be strictly increasing"),
        ("time_s", 0, "-0.1", r"column 'time_s', row 1: first time -0.1 s must be >= 0"),
    ],
)
def test_bad_values_name_file_column_and_row(tmp_path, column, row_index, text, expected):
    rows = _with_value(_good_rows(), row_index, column, text)
    path = _write_stance_csv(tmp_path / "bad.csv", rows)
    with pytest.raises(ValueError, match=expected) as info:
        load_stance(path)
    assert str(path) in str(info.value)


def test_missing_column_lists_required_columns(tmp_path):
    header = [name for name in COLUMN_NAMES if name != "grf_ap_bw"]
    rows = [r[:3] + r[4:] for r in _good_rows()]
    path = _write_stance_csv(tmp_path / "missing.csv", rows, header=header)
    expected = r"missing column\(s\) \['grf_ap_bw'\]; required columns"
    with pytest.raises(ValueError, match=expected) as info:
        load_stance(path)
    assert str(path) in str(info.value)
    assert all(name in str(info.value) for name in COLUMN_NAMES)


def test_unknown_column_lists_allowed_columns(tmp_path):
    header = list(COLUMN_NAMES) + ["knee_angle_deg"]
    rows = [r + ["5"] for r in _good_rows()]
    path = _write_stance_csv(tmp_path / "extra.csv", rows, header=header)
    expected = r"unknown column\(s\) \['knee_angle_deg'\]; allowed columns"
    with pytest.raises(ValueError, match=expected) as info:
        load_stance(path)
    assert "cop_percent_foot" in str(info.value)


def test_too_few_samples(tmp_path):
    path = _write_stance_csv(tmp_path / "short.csv", _good_rows()[:9])
    with pytest.raises(ValueError, match=r"short.csv: 9 data rows; at least 10 samples"):
        load_stance(path)


def test_wrong_number_of_values_in_a_row(tmp_path):
    rows = _good_rows()
    rows[2] = rows[2][:4]
    path = _write_stance_csv(tmp_path / "ragged.csv", rows)
    with pytest.raises(ValueError, match=r"row 3 has 4 values, expected 5"):
        load_stance(path)


def test_file_without_header(tmp_path):
    path = tmp_path / "empty.csv"
    path.write_text("# nothing here\n\n", encoding="utf-8")
    with pytest.raises(ValueError, match="empty.csv: no header row"):
        load_stance(path)


def test_the_body_weight_travels_in_the_header(tmp_path):
    """A stance written with its subject's body weight reads back with it and its source;
    a file without one reads as None; a bad value is refused naming the header line."""
    from footenv.stance import StanceData
    ref = synthetic_reference_stance()
    fields = {f: getattr(ref, f) for f in ("time_s", "pylon_angle_rad", "grf_vertical_bw", "grf_ap_bw",
                                           "cop_fraction")}
    measured = StanceData(**fields, source="lab", body_weight_N=735.75, body_weight_source="given")
    path = save_stance(measured, tmp_path / "s.csv")
    assert "# body_weight_N: 735.75 (given)" in path.read_text(encoding="utf-8")
    back = load_stance(path)
    assert back.body_weight_N == 735.75 and back.body_weight_source == "given"
    assert load_stance().body_weight_N is None
    text = path.read_text(encoding="utf-8").replace("735.75 (given)", "78 (kg?)")
    (tmp_path / "bad.csv").write_text(text, encoding="utf-8")
    with pytest.raises(ValueError, match=r"bad\.csv: header 'body_weight_N: 78'"):
        load_stance(tmp_path / "bad.csv")


def test_the_synthetic_running_stance_peaks_at_its_load_and_refuses_bad_sizes():
    from footenv.stance import synthetic_running_stance

    stance = synthetic_running_stance(peak_bw=2.0)
    assert stance.synthetic and stance.duration_s == pytest.approx(0.23)
    assert max(stance.grf_vertical_bw) == pytest.approx(2.0, rel=0.03)
    assert stance.pylon_angle_rad[0] > 0 > stance.pylon_angle_rad[-1]      # heel first, toe last
    for bad in ({"n": 3}, {"duration_s": -0.2}, {"peak_bw": float("nan")}, {"peak_bw": 9.0}):
        with pytest.raises(ValueError, match="n must be|duration_s|peak_bw"):
            synthetic_running_stance(**bad)
