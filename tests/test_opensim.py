"""OpenSim gait files in (footenv.stance.opensim): recordings made here with known answers,
written as OpenSim writes them (.trc markers, _grf.mot force sets, IK .mot, ExternalLoads .xml),
and the shared OpenSim example trial where it is present.

The known-answer recordings are those of tests/test_gait.py (closed-form stance curves
through the lab's physics), turned into OpenSim's ground frame: x forward, y up, z right.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from footenv.stance import load_stance
from footenv.stance.gait import GaitDataError, fill_gaps, find_stances, import_stance, read_trial
from footenv.stance.opensim import force_sets, read_mot, read_trc, shank_angle_from_ik

from test_gait import (BW_N, FORWARD, UP, apgrf_bw, assert_recovers, cop_fraction, make_recording,
                       pylon_angle, vgrf_bw)

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "opensim-gait2354"
RIGHT = np.cross(FORWARD, UP)                   # lab -> OpenSim: (forward, up, right)
MARKER_NAMES = {"knee": "R.Knee", "ankle": "R.Ankle", "heel": "R.Heel", "toe": "R.Toe.Tip"}
ROLE_TEXT = ",".join(f"{r}={n}" for r, n in MARKER_NAMES.items())


def to_opensim(v):
    return np.column_stack([v @ FORWARD, v @ UP, v @ RIGHT])


def write_trc(rec, path, unit="mm", start_s=0.0, gaps=None):
    """A .trc of the recording's markers (OpenSim frame), with NaN rows written as empty cells."""
    scale = {"mm": 1e3, "m": 1.0}[unit]
    names = {k: MARKER_NAMES.get(k, k) for k in rec["markers"]}
    n = len(rec["tm"])
    lines = [f"PathFileType\t4\t(X/Y/Z)\t{path.name}",
             "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames",
             f"{rec['marker_hz']:.2f}\t{rec['marker_hz']:.2f}\t{n}\t{len(names)}\t{unit}\t{rec['marker_hz']:.2f}\t1\t{n}",
             "Frame#\tTime\t" + "\t".join(f"{names[k]}\t\t" for k in rec["markers"]),
             "\t\t" + "\t".join(f"X{i + 1}\tY{i + 1}\tZ{i + 1}" for i in range(len(names))),
             ""]
    data = {k: to_opensim(v) * scale for k, v in rec["markers"].items()}
    for k, frames in (gaps or {}).items():
        data[k][frames] = np.nan
    for i in range(n):
        cells = [str(i + 1), f"{start_s + rec['tm'][i]:.6f}"]
        for k in rec["markers"]:
            cells += ["" if not np.isfinite(x) else f"{x:.6f}" for x in data[k][i]]
        lines.append("\t".join(cells))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def grf_columns(rec):
    """GRF on the foot, point of application and free torque (none: a planar stance), OpenSim frame."""
    force = to_opensim(rec["grf_lab"])
    point = to_opensim(rec["cop_lab"])
    return force, point, np.zeros_like(point)


def write_grf_mot(rec, path, prefixes=("",), other=None, start_s=0.0):
    """A _grf.mot with the recording's force set under each prefix (``other``: a second, far set)."""
    force, point, torque = grf_columns(rec)
    header = ["time"]
    cols = [start_s + rec["ta"]]
    sets = [(p, force, point, torque) for p in prefixes]
    if other is not None:
        shifted = np.roll(force, len(force) // 3, axis=0)
        sets.append((other, shifted, point + [0.5, 0.0, -0.2], torque))
    for prefix, f, p, t in sets:
        for q, values in (("v", f), ("p", p)):
            for j, a in enumerate("xyz"):
                header.append(_name(prefix, "force", q + a)), cols.append(values[:, j])
    for prefix, f, p, t in sets:
        for j, a in enumerate("xyz"):
            header.append(_name(prefix, "torque", a)), cols.append(t[:, j])
    lines = [path.name, "version=1", f"nRows={len(cols[0])}", f"nColumns={len(header)}", "inDegrees=yes",
             "endheader", "\t".join(header)]
    lines += ["\t".join(f"{v:.8g}" for v in row) for row in np.column_stack(cols)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def _name(prefix, kind, tail):
    """OpenSim's column names: a prefix ('1_', 'R_') or an infix ('ground_force_r_vx')."""
    if prefix.startswith("~"):                         # infix
        return f"ground_{kind}_{prefix[1:]}{tail}"
    return f"{prefix}ground_{kind}_{tail}"


def write_ik_mot(rec, path, in_degrees=True, knee_flexion=-1.0, knee_scale=1.0):
    """An IK .mot whose pelvis tilt + hip flexion - (flexion sign) x knee flexion is the
    recording's shank angle; knee_flexion=-1 writes gait2354's convention (knee angle negative
    in flexion), +1 Rajagopal's."""
    t = rec["tm"]
    s = _phase_m(rec)
    shank = pylon_angle(np.clip(s, -0.5, 1.5))
    pelvis = 0.05 * np.sin(2 * np.pi * t)
    hip = 0.4 + 0.2 * np.cos(2 * np.pi * t)
    knee = -knee_flexion * (shank - pelvis - hip) * knee_scale
    scale = 180.0 / np.pi if in_degrees else 1.0
    header = ["time", "pelvis_tilt", "hip_flexion_r", "knee_angle_r", "ankle_angle_r"]
    lines = ["Coordinates", "version=1", f"nRows={len(t)}", f"nColumns={len(header)}",
             f"inDegrees={'yes' if in_degrees else 'no'}", "", "endheader", "\t".join(header)]
    lines += ["\t".join(f"{v:.10g}" for v in row)
              for row in np.column_stack([t, pelvis * scale, hip * scale, knee * scale, 0 * t])]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def _phase_m(rec):
    t0, dur = rec["stance"]
    return (rec["tm"] - t0) / dur


def recording(**kw):
    rec = make_recording(**kw)
    rec["stance"] = (1.0, 0.8)
    rec["heel0"] = -0.10
    return rec


def test_trc_and_grf_mot_give_back_the_curves(tmp_path):
    rec = recording()
    trc = write_trc(rec, tmp_path / "walk.trc")
    mot = write_grf_mot(rec, tmp_path / "walk_grf.mot")
    imported = import_stance(read_trial(trc, mot), markers=ROLE_TEXT, body_weight_N=BW_N)
    assert_recovers(imported)


def test_markers_in_metres_and_a_time_axis_that_starts_late(tmp_path):
    rec = recording()
    trc = write_trc(rec, tmp_path / "walk.trc", unit="m", start_s=0.5)
    mot = write_grf_mot(rec, tmp_path / "walk_grf.mot", start_s=0.5)
    imported = import_stance(read_trial(trc, mot), markers=ROLE_TEXT, body_weight_N=BW_N)
    assert imported.info["start_s"] == pytest.approx(1.5, abs=0.01)
    assert_recovers(imported, t0=1.5)
    rate, start, markers = read_trc(trc)
    assert (rate, start) == (100.0, 0.5)
    np.testing.assert_allclose(markers["R.Heel"][:, 1], rec["markers"]["heel"] @ UP, atol=1e-6)


@pytest.mark.parametrize("prefix", ["", "1_", "R_", "r_", "~r_", "~right_"])
def test_any_opensim_column_naming_is_read(tmp_path, prefix):
    rec = recording()
    mot = write_grf_mot(rec, tmp_path / "walk_grf.mot", prefixes=(prefix,))
    sets = force_sets(read_mot(mot))
    assert len(sets) == 1 and sets[0].torque is not None
    expected_side = {"R_": "r", "r_": "r", "~r_": "r", "~right_": "r"}.get(prefix)
    assert sets[0].side == expected_side
    trc = write_trc(rec, tmp_path / "walk.trc")
    assert_recovers(import_stance(read_trial(trc, mot), markers=ROLE_TEXT, body_weight_N=BW_N))


def test_the_foot_of_each_force_set_comes_from_the_data_when_the_names_do_not_say(tmp_path):
    """The right foot's forces in the second set ('1_'), another foot's first: the point of
    application under the right heel and toe decides."""
    rec = recording()
    force, point, torque = grf_columns(rec)
    mot = write_grf_mot(rec, tmp_path / "walk_grf.mot", prefixes=("1_",), other="")
    trial = read_trial(write_trc(rec, tmp_path / "walk.trc"), mot)
    assert trial.plate_names == ["1_ground_force", "ground_force"] and not any(trial.plate_sides)
    imported = import_stance(trial, markers=ROLE_TEXT, body_weight_N=BW_N)
    assert imported.info["plate"] == 1 and imported.info["side"] == "r"
    assert_recovers(imported)


def test_external_loads_name_the_foot_of_each_force_set(tmp_path):
    rec = recording()
    mot = write_grf_mot(rec, tmp_path / "walk_grf.mot", prefixes=("",), other="1_")
    xml = tmp_path / "walk_grf.xml"
    xml.write_text("""<?xml version="1.0" encoding="UTF-8"?>
<OpenSimDocument Version="20302"><ExternalLoads name="x"><objects>
<ExternalForce name="right"><applied_to_body>calcn_r</applied_to_body><force_identifier>ground_force_v</force_identifier></ExternalForce>
<ExternalForce name="left"><applied_to_body>calcn_l</applied_to_body><force_identifier>1_ground_force_v</force_identifier></ExternalForce>
</objects></ExternalLoads></OpenSimDocument>""", encoding="utf-8")
    trial = read_trial(write_trc(rec, tmp_path / "walk.trc"), mot, xml)
    assert trial.plate_sides == ["r", "l"]
    assert_recovers(import_stance(trial, markers=ROLE_TEXT, body_weight_N=BW_N))
    with pytest.raises(GaitDataError, match="no complete stance"):
        import_stance(trial, markers=ROLE_TEXT, body_weight_N=BW_N, side="l", plate=1)


def test_the_shank_angle_from_inverse_kinematics_needs_only_heel_and_toe(tmp_path):
    rec = recording()
    trc = write_trc(rec, tmp_path / "walk.trc")
    mot = write_grf_mot(rec, tmp_path / "walk_grf.mot", prefixes=("R_",))
    for degrees in (True, False):
        ik = write_ik_mot(rec, tmp_path / f"ik{degrees}.mot", in_degrees=degrees)
        imported = import_stance(read_trial(trc, mot), markers="heel=R.Heel,toe=R.Toe.Tip", ik=ik,
                                 body_weight_N=BW_N)
        assert "inverse kinematics" in imported.info["angle_source"]
        assert "negative in flexion" in imported.info["angle_source"]
        assert_recovers(imported)


def test_a_knee_angle_positive_in_flexion_gives_the_same_shank(tmp_path):
    """Rajagopal-type models write knee flexion positive: the importer reads the sign from the
    data (the knee's larger excursion is flexion) and subtracts the knee angle."""
    rec = recording()
    trc = write_trc(rec, tmp_path / "walk.trc")
    mot = write_grf_mot(rec, tmp_path / "walk_grf.mot", prefixes=("R_",))
    ik = write_ik_mot(rec, tmp_path / "ik_rajagopal.mot", knee_flexion=+1.0)
    imported = import_stance(read_trial(trc, mot), markers="heel=R.Heel,toe=R.Toe.Tip", ik=ik,
                             body_weight_N=BW_N)
    assert "- knee_angle_r (knee positive in flexion)" in imported.info["angle_source"]
    assert_recovers(imported)


def test_a_knee_angle_too_small_to_tell_its_sign_is_refused(tmp_path):
    rec = recording()
    ik = write_ik_mot(rec, tmp_path / "ik_straight.mot", knee_scale=0.1)
    with pytest.raises(GaitDataError, match=r"knee_angle_r.*cannot be told"):
        shank_angle_from_ik(ik)


@pytest.mark.parametrize("length", [1, 5, 10])
def test_marker_gaps_up_to_the_default_are_filled_and_give_back_the_curves(tmp_path, length):
    rec = recording()
    stance_frames = np.flatnonzero((rec["tm"] > 1.1) & (rec["tm"] < 1.7))
    gaps = {"knee": stance_frames[5:5 + length], "ankle": stance_frames[30:30 + length],
            "toe": stance_frames[44:44 + min(length, 3)]}
    trc = write_trc(rec, tmp_path / "walk.trc", gaps=gaps)
    mot = write_grf_mot(rec, tmp_path / "walk_grf.mot")
    imported = import_stance(read_trial(trc, mot), markers=ROLE_TEXT, body_weight_N=BW_N)
    assert imported.info["filled_frames"]["R.Knee"] == length
    assert imported.info["filled_frames"]["R.Ankle"] == length
    assert any(f"R.Knee {length}" in line for line in imported.comments)
    assert_recovers(imported)


def test_a_longer_gap_in_the_stance_is_refused_naming_the_marker_time_and_length(tmp_path):
    rec = recording()
    frames = np.flatnonzero(rec["tm"] >= 1.3)[:15]
    trc = write_trc(rec, tmp_path / "walk.trc", gaps={"ankle": frames})
    mot = write_grf_mot(rec, tmp_path / "walk_grf.mot")
    with pytest.raises(GaitDataError, match=r"marker R\.Ankle \(ankle\) is missing for 15 frame\(s\) "
                                            r"\(0\.150 s\) from t = 1\.300 s"):
        import_stance(read_trial(trc, mot), markers=ROLE_TEXT, body_weight_N=BW_N)
    # allowed with a larger bound
    assert_recovers(import_stance(read_trial(trc, mot), markers=ROLE_TEXT, body_weight_N=BW_N,
                                  max_gap_frames=15), tolerance_deg=0.5)


def test_fill_gaps_follows_a_smooth_path_and_leaves_the_ends_alone():
    t = np.arange(200) / 100.0
    path = np.column_stack([np.sin(3 * t), t ** 2, np.cos(t)])
    holed = path.copy()
    holed[50:58] = np.nan
    holed[:3] = np.nan
    filled, n = fill_gaps(holed, 10)
    assert n == 8
    assert np.abs(filled[50:58] - path[50:58]).max() < 1e-4     # 0.1 mm on a 1 m swing
    assert np.isnan(filled[:3]).all()
    again, n = fill_gaps(holed, 7)
    assert n == 0 and np.isnan(again[50:58]).all()


@pytest.mark.parametrize("text, pattern", [
    ("Frame#\tTime\nnothing", r"not a \.trc marker file"),
    ("PathFileType\t4\t(X/Y/Z)\tx.trc\nDataRate\tUnits\n100\tinch\nFrame#\tTime\n\n", r"Units 'inch'"),
])
def test_bad_trc_files_are_refused(tmp_path, text, pattern):
    path = tmp_path / "bad.trc"
    path.write_text(text + "\n" * 5, encoding="utf-8")
    with pytest.raises(GaitDataError, match=pattern):
        read_trc(path)


def test_a_trc_without_forces_and_a_mot_without_force_sets_are_refused(tmp_path):
    rec = recording()
    trc = write_trc(rec, tmp_path / "walk.trc")
    with pytest.raises(GaitDataError, match=r"--grf"):
        read_trial(trc)
    ik = write_ik_mot(rec, tmp_path / "ik.mot")
    with pytest.raises(GaitDataError, match="no force set"):
        read_trial(trc, ik)


# ------------------------------------------------------------------ the shared OpenSim trial

needs_shared = pytest.mark.skipif(not SHARED.is_dir(), reason=f"{SHARED} is not here (the shared test data)")


@needs_shared
def test_shared_opensim_trial_imports_its_complete_right_stance_as_a_hand_calculation_says(tmp_path):
    """Hand calculation from the same files: the stance is where the right force set's
    vertical force exceeds 20 N; the body weight is the mean of both sets' vertical force
    over the right stride; the shank angle is the IK sum at mid-stance."""
    trc, grf, ik = (SHARED / f"subject01_walk1{s}" for s in (".trc", "_grf.mot", "_ik.mot"))
    table = read_mot(grf)
    t = table.column("time")
    vy = table.column("ground_force_vy")
    loaded = np.flatnonzero(vy > 20.0)
    runs = np.split(loaded, np.flatnonzero(np.diff(loaded) > 1) + 1)
    complete = [r for r in runs if r[0] > 0 and r[-1] < len(t) - 1]
    assert len(complete) == 1
    start, end = t[complete[0][0]], t[complete[0][-1]]
    stride = (t >= start) & (t < t[runs[-1][0]])
    weight = float(np.mean(vy[stride] + table.column("1_ground_force_vy")[stride]))
    ikt = read_mot(ik)
    mid = np.argmin(np.abs(ikt.column("time") - 0.5 * (start + end)))
    shank_mid = np.radians(sum(ikt.column(c)[mid] for c in ("pelvis_tilt", "hip_flexion_r", "knee_angle_r")))

    imported = import_stance(read_trial(trc, grf), markers="heel=R.Heel,toe=R.Toe.Tip", ik=ik)
    s, info = imported.stance, imported.info
    assert info["side"] == "r" and info["plate"] == 1
    assert s.duration_s == pytest.approx(end - start, abs=0.02)
    assert info["body_weight_N"] == pytest.approx(weight, rel=0.01)
    assert s.grf_vertical_bw.max() == pytest.approx(vy[complete[0]].max() / weight, rel=0.02)
    i = np.argmin(np.abs(s.time_s - 0.5 * s.duration_s))
    assert np.degrees(abs(s.pylon_angle_rad[i] - shank_mid)) < 2.0


@needs_shared
def test_shared_trial_imports_and_replays_from_the_command_line(tmp_path):
    trc, grf, ik, xml = (SHARED / f"subject01_walk1{s}" for s in (".trc", "_grf.mot", "_ik.mot", "_grf.xml"))
    out = tmp_path / "stances"
    run = subprocess.run([sys.executable, "-m", "footenv", "stance", "import", str(trc), "--grf", str(grf),
                          "--external-loads", str(xml), "--ik", str(ik), "--markers", "heel=R.Heel,toe=R.Toe.Tip",
                          "--all", "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    files = sorted(out.glob("*.csv"))
    assert [f.name for f in files] == ["subject01_walk1_r_s1.csv"]
    stance = load_stance(files[0])
    assert not stance.synthetic and 0.7 < stance.duration_s < 0.9
    listed = subprocess.run([sys.executable, "-m", "footenv", "stance", "list", str(trc), "--grf", str(grf),
                             "--external-loads", str(xml)], capture_output=True, text=True, timeout=300)
    assert listed.returncode == 0 and "side" in listed.stdout


def test_a_toe_marker_short_of_the_toe_tip_warns_and_the_foot_length_fixes_the_cop(tmp_path):
    """The 'toe' marker on the 5th metatarsal head (70 mm short of the tip): the COP passes it
    in late stance; the warning names the cause, and the sole length from the heel gives
    the curves back."""
    from test_gait import FOOT_M
    from footenv.stance.gait import GaitDataWarning
    rec = recording()
    rec["markers"]["toe"] = rec["markers"]["toe"] - 0.07 * FORWARD
    trc = write_trc(rec, tmp_path / "walk.trc")
    mot = write_grf_mot(rec, tmp_path / "walk_grf.mot")
    with pytest.warns(GaitDataWarning, match=r"pass the toe end: the toe marker \(R\.Toe\.Tip\) is not at the "
                                             r"toe tip"):
        import_stance(read_trial(trc, mot), markers=ROLE_TEXT, body_weight_N=BW_N)
    imported = import_stance(read_trial(trc, mot), markers=ROLE_TEXT, body_weight_N=BW_N, foot_length_m=FOOT_M)
    assert imported.info["cop_samples_clamped"] == 0
    assert_recovers(imported)
    with pytest.raises(GaitDataError, match=r"foot length 260 m: .* \(is it in mm\?\)"):
        import_stance(read_trial(trc, mot), markers=ROLE_TEXT, body_weight_N=BW_N, foot_length_m=260)


def test_replay_writes_an_opensim_force_set_that_reads_back(tmp_path):
    """``footenv replay --mot``: the simulated GRF and COP in OpenSim's layout, with its
    ExternalLoads; footenv's own reader (and OpenSim's, where the peer extra is installed)
    reads back the replay's numbers."""
    import json
    out, mot = tmp_path / "r.json", tmp_path / "sim_grf.mot"
    run = subprocess.run([sys.executable, "-m", "footenv", "replay", "--fidelity", "fast", "--json", str(out),
                          "--mot", str(mot), "--mot-body", "calcn_l"], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    assert f"wrote {mot}" in run.stdout
    result = json.loads(out.read_text())
    table = read_mot(mot)
    (s,) = force_sets(table)
    np.testing.assert_allclose(table.column("time"), result["time_s"], rtol=0, atol=0)
    np.testing.assert_allclose(table.column(s.force[1]), result["grf_vertical_N"], rtol=1e-15)
    cop = [c if c is not None else 0.0 for c in result["cop_m"]]
    np.testing.assert_allclose(table.column(s.point[0]), cop, rtol=1e-15)
    from footenv.stance.opensim import read_external_loads
    assert read_external_loads(mot.with_suffix(".xml")) == {"": "l"}
    opensim = pytest.importorskip("opensim")
    t = opensim.TimeSeriesTable(str(mot))
    assert t.getNumRows() == len(result["time_s"])
    vy = t.getDependentColumn("ground_force_vy").to_numpy()
    np.testing.assert_allclose(vy, result["grf_vertical_N"], rtol=1e-12)


def _ik_degrees_marked_radians(rec, folder):
    path = write_ik_mot(rec, folder / "ik.mot")
    path.write_text(path.read_text(encoding="utf-8").replace("inDegrees=yes", "inDegrees=no"), encoding="utf-8")
    return ["--ik", str(path), "--markers", "heel=R.Heel,toe=R.Toe.Tip"]


def _out_link_to_grf(rec, folder):
    import os
    os.symlink(folder / "walk_grf.mot", folder / "link.csv")
    return ["--markers", ROLE_TEXT, "--out", str(folder / "link.csv")]


OPENSIM_CLI_FAULTS = {
    # name -> (import or list, extra argv from (recording, folder), gaps in the .trc, expected error text);
    # one line, exit 2, every file as it was
    "--out is the --grf file (a .csv symlink to it)": ("import", _out_link_to_grf, None,
                                                       r"--out .*link.csv: is the input --grf .*walk_grf.mot"),
    "--out without .csv": ("import", lambda r, d: ["--markers", ROLE_TEXT, "--out", str(d / "s.json")], None,
                           r"--out .*s.json: expected a file ending in .csv"),
    "--threshold nan": ("list", lambda r, d: ["--threshold", "nan"], None,
                        r"threshold nan N: expected a force above 0 and at most 3000 N"),
    "--threshold -20": ("list", lambda r, d: ["--threshold", "-20"], None, r"threshold -20.0 N: expected"),
    "--threshold 1e9 (no stance could pass it)": ("list", lambda r, d: ["--threshold", "1e9"], None,
                                                  r"at most 3000 N"),
    "IK in degrees marked inDegrees=no": ("import", _ik_degrees_marked_radians, None,
                                          r"ik.mot: column 'hip_flexion_r' reaches 34.38, more than a turn in radians, "
                                          r"but the header says inDegrees=no"),
    "heel marker empty in every frame": ("import", lambda r, d: ["--markers", ROLE_TEXT], {"heel": slice(None)},
                                         r"marker R.Heel has no sample \(every frame empty or NaN\)"),
}


@pytest.mark.parametrize("case", OPENSIM_CLI_FAULTS)
def test_bad_opensim_inputs_are_one_line_and_exit_2_on_the_command_line(tmp_path, capsys, case):
    import os
    import re
    from footenv import cli
    action, extra, gaps, match = OPENSIM_CLI_FAULTS[case]
    rec = recording()
    trc = write_trc(rec, tmp_path / "walk.trc", gaps=gaps)
    mot = write_grf_mot(rec, tmp_path / "walk_grf.mot", prefixes=("", "1_"))
    argv = ["stance", action, str(trc), "--grf", str(mot)] + extra(rec, tmp_path)
    if action == "import":
        argv += ["--body-weight", str(BW_N)] + ([] if "--out" in argv else ["--out", str(tmp_path / "s.csv")])
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
    rc = cli.main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and err[0].startswith("footenv stance: error: "), err
    assert re.search(match, err[0]), err[0]
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()} == before
    assert not os.path.exists(tmp_path / "s.csv")


@needs_shared
def test_the_shell_dashpots_damp_the_chatter_of_the_measured_walk():
    """The shared trial's right stance at the subject's body weight, default foot at
    ``standard``: the residual of (GRF − load) above 30 Hz is under 0.25 % BW RMS and 1.3 % BW
    peak, and below 0.65× (RMS) and 0.85× (peak) the mounts' alone at the same 7 iterations
    (measured 0.182 / 1.12 against 0.367 / 1.50); below 20 Hz the GRF follows the
    load as near as without them (1.400 against 1.397 % BW RMS), and the two GRFs differ there by
    less than 1 % BW (most of it as the toe leaves the ground)."""
    from footenv.benchmarks.gait import highpass_residual
    from footenv.protocols.replay import replay
    trc, grf, ik = (SHARED / f"subject01_walk1{s}" for s in (".trc", "_grf.mot", "_ik.mot"))
    stance = import_stance(read_trial(trc, grf), markers="heel=R.Heel,toe=R.Toe.Tip", ik=ik).stance
    default = replay("contact", stance)
    without = replay("contact", stance, sole_layer="mounts-only", solver={"iterations": 7})
    assert default.body_weight_N == pytest.approx(without.body_weight_N) and 600.0 < default.body_weight_N < 800.0
    d, w = highpass_residual(default), highpass_residual(without)
    assert d["rms_percent_bw"] < 0.25 and d["peak_percent_bw"] < 1.3
    assert d["rms_percent_bw"] < 0.65 * w["rms_percent_bw"]
    assert d["peak_percent_bw"] < 0.85 * w["peak_percent_bw"]
    from scipy.signal import butter, sosfiltfilt
    sos = butter(4, 20.0, "lowpass", fs=1.0 / default.control_step_s, output="sos")

    def gait_band_rms(signal) -> float:
        return float(np.sqrt(np.mean(sosfiltfilt(sos, signal) ** 2))) / default.body_weight_N

    off = {name: gait_band_rms(np.asarray(r.grf_vertical_N) + np.asarray(r.applied_vertical_N))
           for name, r in (("default", default), ("without", without))}
    assert off["default"] < 1.05 * off["without"], off
    assert gait_band_rms(np.asarray(default.grf_vertical_N) - np.asarray(without.grf_vertical_N)) < 0.01