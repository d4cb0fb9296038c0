"""Measured gait data in: C3D files and plain marker/force-plate tables to stance CSVs.

A gait lab records marker trajectories (3D, lab frame) and force-plate channels.
:func:`import_stance` turns one stance phase of such a recording into footenv's
stance data (:mod:`footenv.stance`): pylon angle, GRF in body weights and COP in
% of foot length, with the provenance in the CSV header.

Inputs
    * **C3D** (read with ezc3d, ``pip install "footenv[gait]"``): markers from
      ``POINT`` (``POINT:UNITS`` mm or m), plates from ``FORCE_PLATFORM`` of TYPE 2
      (six channels Fx Fy Fz Mx My Mz) or TYPE 4 (the same through ``CAL_MATRIX``),
      with ``CORNERS`` (plate axes and surface centre in the lab) and ``ORIGIN``
      (the vector from the transducer origin to the centre of the working surface,
      in plate axes; stored with either sign of z, the surface lies above the
      transducer origin). Channel units from ``ANALOG:UNITS``: N for forces,
      N·mm or N·m for moments. Body mass from ``PROCESSING:Bodymass`` [kg] if present.
    * **A table** (CSV, format ``footenv-gait-table/1``): one header row and one
      row per sample at one rate, lab axes with z up. Columns ``time_s``; a marker
      ``NAME`` as ``NAME_x_mm, NAME_y_mm, NAME_z_mm`` (or ``_m``); plate ``k``
      (1, 2, ...) as ``plate{k}_fx_N, plate{k}_fy_N, plate{k}_fz_N`` and
      ``plate{k}_mx_Nmm, ..._my_Nmm, ..._mz_Nmm`` (or ``_Nm``), the moments about
      the plate's transducer origin. Comment lines ``# plate{k}_centre_m: x y z``
      (centre of the working surface, lab) and ``# plate{k}_origin_m: a b c``
      (transducer origin to surface centre, lab axes) are required per plate;
      ``# body_mass_kg: M`` is optional.

What is computed (see the README's "Measured gait data" for the conventions)
    * **Filters**: markers low-pass 6 Hz, forces and moments 20 Hz, each a
      2nd-order Butterworth run forward and backward (``scipy.signal.filtfilt``:
      zero lag, effective 4th order, -6 dB at the cut-off), as gait labs do
      (Winter, *Biomechanics and Motor Control of Human Movement*).
    * **COP** from the plate: the moment is moved from the transducer origin to
      the surface centre Q (``M_Q = M + F x origin``) and ``COP = Q + (n x M_Q) /
      (n . F)`` with n the plate normal: the point on the surface about which
      the horizontal moments vanish.
    * **Stance**: the plate's normal force above a load threshold (20 N) for at
      least 0.1 s; stances that touch the start or end of the recording are
      incomplete and not offered. Several stances are listed and selectable.
    * **Sagittal plane**: vertical = the plate normal, oriented so the knee is
      above the ankle; forward = the horizontal part of heel -> toe over the stance.
    * **Pylon angle** from the knee and ankle markers: the shank's tilt from
      vertical, ``atan2(ankle_fwd - knee_fwd, knee_up - ankle_up)``, positive when
      the foot is ahead of the knee (footenv's convention).
    * **GRF** on the foot (the sign is taken so that the vertical GRF is upward),
      vertical and antero-posterior (positive forward), in body weights.
    * **COP %** in the foot frame from the heel and toe markers: origin at the heel
      marker, axis along heel -> toe (sagittal), ``100 * ((COP - heel) . e) /
      |toe - heel|``. The frame moves with the foot, so treadmill belt motion drops
      out. Place the markers at the heel end and the toe end of the sole; values
      outside 0..100 (markers not exactly at the ends) are clamped to the range and
      the header says how many samples were clamped.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .stances import HEADER_BODY_WEIGHT_RANGE_N, MIN_SAMPLES, StanceData, save_stance
from ..common.outputs import atomic_target, check_output
from ..common.validation import read_text_file

MARKER_CUTOFF_HZ = 6.0
FORCE_CUTOFF_HZ = 20.0
BUTTERWORTH_ORDER = 2             # per pass; filtfilt doubles it
LOAD_THRESHOLD_N = 20.0
MIN_STANCE_S = 0.08    # a sprint's contact (footenv.common.plausibility)
FILTER_PADDING_S = 0.5            # filtered window around a stance
GRAVITY_M_S2 = 9.81
ROLES = ("knee", "ankle", "heel", "toe")
FOOT_ROLES = ("heel", "toe")      # the roles needed when the shank angle comes from inverse kinematics
MAX_GAP_FRAMES = 10               # marker gaps up to this many frames are filled (cubic spline)
MARKER_SETS = (                   # tried in order when --markers is not given
    {"knee": "KNEE", "ankle": "ANKLE", "heel": "HEEL", "toe": "TOE"},
    {"knee": "RKNE", "ankle": "RANK", "heel": "RHEE", "toe": "RTOE"},   # Plug-in Gait, right
    {"knee": "LKNE", "ankle": "LANK", "heel": "LHEE", "toe": "LTOE"},   # Plug-in Gait, left
)
SHANK_LENGTH_RANGE_M = (0.15, 0.8)
FOOT_LENGTH_RANGE_M = (0.08, 0.45)
BODY_WEIGHT_RANGE_N = HEADER_BODY_WEIGHT_RANGE_N
CLAMPED_WARN_SHARE = 0.10         # warn when more COP samples than this share lie outside the foot
LENGTH_UNITS = {"mm": 1e-3, "m": 1.0}
MOMENT_UNITS = {"Nmm": 1e-3, "N.mm": 1e-3, "N*mm": 1e-3, "Nm": 1.0, "N.m": 1.0, "N*m": 1.0}
TABLE_FORMAT = "footenv-gait-table/1"


class GaitDataError(ValueError):
    """A gait recording that cannot give a stance: missing markers or channels, units, no stance."""


class GaitDataWarning(UserWarning):
    """A stance imported with a doubt: e.g. many COP samples outside the foot."""


def v_foot_length(value) -> float:
    """A sole length [m] within :data:`FOOT_LENGTH_RANGE_M`, or :class:`GaitDataError`."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise GaitDataError(f"foot length {value!r}: expected a number of metres") from None
    if not (math.isfinite(x) and FOOT_LENGTH_RANGE_M[0] <= x <= FOOT_LENGTH_RANGE_M[1]):
        raise GaitDataError(f"foot length {value!r} m: expected {FOOT_LENGTH_RANGE_M[0]:g}.."
                            f"{FOOT_LENGTH_RANGE_M[1]:g} m (is it in mm?)")
    return x


@dataclass
class Plate:
    """One force plate in lab axes [N, N·m, m]: force and moment about the surface centre."""

    force_N: np.ndarray            # (n, 3) force the subject applies on the plate
    moment_centre_Nm: np.ndarray   # (n, 3) about the centre of the working surface
    centre_m: np.ndarray           # (3,)
    normal: np.ndarray             # (3,) unit


@dataclass
class GaitTrial:
    """A recording: markers at their rate, plates at theirs, lab frame, SI."""

    source: str
    file_format: str
    marker_rate_hz: float
    markers: dict                  # label -> (n, 3) [m], NaN where missing
    analog_rate_hz: float
    plates: list                   # [Plate]
    body_weight_N: float | None = None
    body_weight_source: str = ""
    marker_start_s: float = 0.0    # time of the first marker frame
    analog_start_s: float = 0.0    # time of the first force sample
    plate_sides: list = field(default_factory=list)          # per plate: "r", "l" or None (unknown)
    plate_side_sources: list = field(default_factory=list)   # per plate: where the side came from
    plate_names: list = field(default_factory=list)          # per plate: its name in the file, if any

    @property
    def marker_time_s(self) -> np.ndarray:
        n = len(next(iter(self.markers.values()))) if self.markers else 0
        return np.arange(n) / self.marker_rate_hz + self.marker_start_s

    @property
    def analog_time_s(self) -> np.ndarray:
        n = len(self.plates[0].force_N) if self.plates else 0
        return np.arange(n) / self.analog_rate_hz + self.analog_start_s


@dataclass(frozen=True)
class Stance:
    """One loaded interval of one plate (times in the recording)."""

    index: int                     # 1-based, over all plates, in time order
    plate: int                     # 1-based
    start_s: float
    end_s: float
    peak_force_N: float

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s


@dataclass
class ImportedStance:
    stance: StanceData
    comments: list = field(default_factory=list)
    info: dict = field(default_factory=dict)


# --------------------------------------------------------------------------- readers


def read_trial(path, grf=None, external_loads=None) -> GaitTrial:
    """Read a C3D file (``.c3d``), OpenSim markers (``.trc``, with ``grf``, its ``_grf.mot``, and
    optionally the ExternalLoads ``.xml``) or a gait table (anything else, CSV)."""
    path = Path(path)
    if not path.exists():
        raise GaitDataError(f"{path}: no such file")
    if not path.is_file():
        raise GaitDataError(f"{path}: not a regular file (a folder?); give a recording file")
    if path.suffix.lower() == ".trc":
        if grf is None:
            raise GaitDataError(f"{path}: an OpenSim marker file holds no forces; give its force file "
                                "(--grf FORCES_grf.mot)")
        from .opensim import read_opensim_trial
        return read_opensim_trial(path, grf, external_loads)
    if grf is not None or external_loads is not None:
        raise GaitDataError(f"{path}: --grf and --external-loads go with an OpenSim .trc marker file")
    if path.suffix.lower() == ".c3d":
        return read_c3d(path)
    return read_table(path)


def _unit_scale(where: str, unit: str, allowed: dict) -> float:
    key = unit.strip().replace(" ", "").replace("·", ".")
    if key not in allowed:
        raise GaitDataError(f"{where}: unit {unit!r} is not supported; allowed: {', '.join(allowed)}")
    return allowed[key]


def read_c3d(path) -> GaitTrial:
    """Markers and TYPE 2/4 force plates of a C3D file, through ezc3d."""
    try:
        import ezc3d
    except ImportError:
        raise GaitDataError('reading C3D files needs ezc3d: pip install "footenv[gait]"') from None
    path = Path(path)
    try:
        c3d = ezc3d.c3d(str(path))
    except Exception as exc:  # ezc3d raises plain RuntimeErrors for unreadable files
        raise GaitDataError(f"{path}: not a readable C3D file ({exc})") from None
    params = c3d["parameters"]
    where = str(path)
    length_unit = _first_string(params, "POINT", "UNITS", "mm")
    to_m = _unit_scale(f"{where}: POINT:UNITS", length_unit, LENGTH_UNITS)
    labels = [str(s).strip() for s in params["POINT"]["LABELS"]["value"]]
    points = np.asarray(c3d["data"]["points"], dtype=float)          # (4, n_markers, n_frames)
    markers = {label: points[:3, i, :].T * to_m for i, label in enumerate(labels)}
    marker_rate = float(c3d["header"]["points"]["frame_rate"])
    analog_rate = float(c3d["header"]["analogs"]["frame_rate"])
    analogs = np.asarray(c3d["data"]["analogs"], dtype=float)[0]      # (n_channels, n_samples)
    units = [str(u).strip() for u in params["ANALOG"]["UNITS"]["value"]] if "UNITS" in params["ANALOG"] else []
    _check_c3d_complete(path, points.shape[2])
    plates = []
    if "FORCE_PLATFORM" in params and "USED" in params["FORCE_PLATFORM"]:
        fp = params["FORCE_PLATFORM"]
        used = int(np.asarray(fp["USED"]["value"]).ravel()[0]) if np.asarray(fp["USED"]["value"]).size else 0
        described = _c3d_plates_described(where, fp) if used > 0 else 0
        if used > described:
            raise GaitDataError(f"{where}: FORCE_PLATFORM:USED = {used}, but FORCE_PLATFORM:TYPE, CORNERS, "
                                f"ORIGIN and CHANNEL describe {described} plate(s); the file is inconsistent")
        for k in range(used):
            plates.append(_c3d_plate(where, fp, k, analogs, units, to_m, analog_rate))
    body_weight, source = None, ""
    if "PROCESSING" in params and "Bodymass" in params["PROCESSING"]:
        mass = float(np.asarray(params["PROCESSING"]["Bodymass"]["value"]).ravel()[0])
        if mass > 0:
            body_weight, source = mass * GRAVITY_M_S2, f"PROCESSING:Bodymass = {mass:g} kg"
    return GaitTrial(where, "C3D", marker_rate, markers, analog_rate, plates, body_weight, source)


def _first_string(params, group, name, default):
    try:
        values = params[group][name]["value"]
        return str(values[0]).strip() if len(values) else default
    except (KeyError, IndexError):
        return default


def _c3d_plate(where, fp, k, analogs, units, to_m, rate_hz) -> Plate:
    label = f"{where}: FORCE_PLATFORM plate {k + 1}"
    plate_type = int(np.asarray(fp["TYPE"]["value"]).ravel()[k])
    if plate_type not in (2, 4):
        raise GaitDataError(f"{label}: TYPE {plate_type} is not supported; allowed: 2 (Fx Fy Fz Mx My Mz) "
                            "or 4 (the same with CAL_MATRIX)")
    corners = np.asarray(fp["CORNERS"]["value"], dtype=float)[:, :, k].T * to_m   # (4, 3)
    origin = np.asarray(fp["ORIGIN"]["value"], dtype=float).reshape(3, -1, order="F")[:, k] * to_m
    channels = np.asarray(fp["CHANNEL"]["value"], dtype=float).reshape(6, -1, order="F")[:, k].astype(int) - 1
    if np.any(channels < 0) or np.any(channels >= analogs.shape[0]):
        raise GaitDataError(f"{label}: CHANNEL {list(channels + 1)} names analog channels that do not exist "
                            f"(the file has {analogs.shape[0]})")
    raw = analogs[channels].T.copy()                                           # (n, 6)
    bad = ~np.isfinite(raw)
    if np.any(bad):
        j = int(np.argmax(bad.any(axis=0)))
        first = int(np.argmax(bad[:, j]))
        raise GaitDataError(f"{label}: channel {channels[j] + 1} ({_PLATE_CHANNELS[j]}) holds "
                            f"{int(bad[:, j].sum())} NaN or infinite sample(s), the first at "
                            f"t = {first / rate_hz:.3f} s; fill or cut them before importing")
    moment_scale = 1.0
    for j, c in enumerate(channels):
        unit = units[c] if c < len(units) else ""
        kind = "force" if j < 3 else "moment"
        if kind == "force" and unit.replace(" ", "") not in ("N",):
            raise GaitDataError(f"{label}: channel {c + 1} ({kind}) has unit {unit!r}; allowed: N")
        if kind == "moment":
            moment_scale = _unit_scale(f"{label}: channel {c + 1} ({kind})", unit, MOMENT_UNITS)
            raw[:, j] *= moment_scale
    if plate_type == 4:
        cal = np.asarray(fp["CAL_MATRIX"]["value"], dtype=float)[:, :, k]
        raw = raw @ cal.T
    # Plate axes from the corners (C3D: x from corner 2 to 1, y from corner 4 to 1).
    x = corners[0] - corners[1]
    y = corners[0] - corners[3]
    z = np.cross(x, y)
    y = np.cross(z, x)
    rotation = np.column_stack([x / np.linalg.norm(x), y / np.linalg.norm(y), z / np.linalg.norm(z)])
    if origin[2] > 0:
        origin = -origin           # the working surface lies above the transducer origin
    force = raw[:, :3]
    moment_centre = raw[:, 3:] + np.cross(force, origin)
    half = np.abs((corners - corners.mean(axis=0)) @ rotation).max(axis=0)[:2]   # half-sizes along x, y
    _check_cop_on_plate(label, force, raw[:, 3:], origin, half, moment_scale)
    return Plate(force @ rotation.T, moment_centre @ rotation.T, corners.mean(axis=0), rotation[:, 2])


_PLATE_CHANNELS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
COP_PLATE_MARGIN_M = 0.05         # how far outside its corners a plate's COP may seem to lie
COP_LOADED_FRACTION = 0.1         # loaded: the normal force above this fraction of its peak
COP_OFF_PLATE_FRACTION = 0.05     # refused when more loaded samples than this lie off the plate


def _cop_off_plate(force, moment, origin, half) -> float | None:
    """The fraction of loaded samples whose COP lies outside the plate plus the margin
    (None if the plate is never loaded)."""
    fz = force[:, 2]
    peak = float(np.max(np.abs(fz))) if fz.size else 0.0
    loaded = np.abs(fz) > max(LOAD_THRESHOLD_N, COP_LOADED_FRACTION * peak)
    if not np.any(loaded):
        return None
    f = force[loaded]
    m = moment[loaded] + np.cross(f, origin)                  # about the surface centre
    cop = np.column_stack([-m[:, 1] / f[:, 2], m[:, 0] / f[:, 2]])
    off = np.any(np.abs(cop) > half + COP_PLATE_MARGIN_M, axis=1)
    return float(np.mean(off))


def _check_cop_on_plate(label, force, moment, origin, half, moment_scale) -> None:
    """Refuse a plate whose COP, while loaded, is off the plate as read but on it with the
    other moment unit (N·m for N·mm or back): a unit label that does not match the numbers."""
    other = 1e3 if moment_scale < 1.0 else 1e-3
    as_read = _cop_off_plate(force, moment, origin, half)
    if as_read is None:
        return                                         # never loaded: no COP to check
    if as_read <= COP_OFF_PLATE_FRACTION:
        if moment_scale < 1.0 and _cop_off_plate(force, moment * other, origin, half) <= COP_OFF_PLATE_FRACTION:
            raise GaitDataError(
                f"{label}: the moments are labelled N·mm but hold N·m: read as N·mm, the centre of "
                f"pressure hardly leaves the plate's centre (read as N·m, it moves over the plate, as in "
                "walking); correct the moment unit (ANALOG:UNITS) to Nm")
        return
    size = f"{2 * half[0] * 1e3:.0f} x {2 * half[1] * 1e3:.0f} mm"
    if _cop_off_plate(force, moment * other, origin, half) <= COP_OFF_PLATE_FRACTION:
        read, meant = ("N·mm", "N·m") if moment_scale < 1.0 else ("N·m", "N·mm")
        raise GaitDataError(
            f"{label}: while loaded, the centre of pressure lies off the {size} plate in "
            f"{as_read:.0%} of the samples; the moments are labelled {read} but hold {meant} "
            f"(read as {meant}, it stays on the plate): correct the moment unit (ANALOG:UNITS)")
    raise GaitDataError(
        f"{label}: while loaded, the centre of pressure lies off the {size} plate (more than "
        f"{COP_PLATE_MARGIN_M * 1e3:.0f} mm outside its corners) in {as_read:.0%} of the samples; "
        "check the moment units (ANALOG:UNITS), FORCE_PLATFORM:ORIGIN and CORNERS")


def _c3d_plates_described(where, fp) -> int:
    """How many plates FORCE_PLATFORM:TYPE, CORNERS, ORIGIN and CHANNEL describe."""
    counts = []
    for name, per_plate in (("TYPE", 1), ("CORNERS", 12), ("ORIGIN", 3), ("CHANNEL", 6)):
        if name not in fp:
            raise GaitDataError(f"{where}: FORCE_PLATFORM:{name} is missing (FORCE_PLATFORM:USED "
                                "says the file has force plates)")
        counts.append(np.asarray(fp[name]["value"]).size // per_plate)
    return min(counts)


def _check_c3d_complete(path, frames_read: int) -> None:
    """Refuse a C3D file holding fewer frames than its header announces (a truncated file)."""
    import struct

    with open(path, "rb") as f:
        head = f.read(512)
        if len(head) < 12 or head[0] < 1:
            return
        f.seek(512 * (head[0] - 1) + 3)             # the parameter section's processor type
        processor = f.read(1)
    order = ">" if processor == b"\x56" else "<"       # 86: MIPS, big-endian; 84 Intel, 85 DEC
    first, last = struct.unpack(order + "HH", head[6:10])
    if last == 0xFFFF or last < first:                # too many frames for the header (POINT:FRAMES)
        return
    announced = last - first + 1
    if frames_read < announced:
        raise GaitDataError(f"{path}: truncated C3D file: its header announces {announced} frames, the "
                            f"file holds {frames_read} complete ones (copy it again from the source)")


_MARKER_COLUMN = re.compile(r"^(?P<name>.+)_(?P<axis>[xyz])_(?P<unit>[A-Za-z]+)$")
_PLATE_COLUMN = re.compile(r"^plate(?P<k>\d+)_(?P<q>[fm])(?P<axis>[xyz])_(?P<unit>[A-Za-z.*]+)$")


MIN_TABLE_RATE_HZ = 10.0     # markers and force plates sample at 50-2000 Hz; below 10 Hz the time is not in s


def read_table(path) -> GaitTrial:
    """A gait table (``footenv-gait-table/1``, see the module doc)."""
    path = Path(path)
    where = str(path)
    meta, rows, header = {}, [], None
    text = read_text_file(f"a gait table ({TABLE_FORMAT}) or a stance recording", path)
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            key, sep, value = stripped[1:].partition(":")
            if sep:
                meta[key.strip()] = value.strip()
            continue
        if header is None:
            header = [h.strip() for h in stripped.split(",")]
            repeated = sorted({h for h in header if header.count(h) > 1})
            if repeated:
                raise GaitDataError(f"{where}: column(s) {repeated} appear more than once; each column once")
            continue
        fields = stripped.split(",")
        if len(fields) != len(header):
            raise GaitDataError(f"{where}: line {number} has {len(fields)} values, expected {len(header)}")
        try:
            rows.append([float(f) for f in fields])
        except ValueError:
            raise GaitDataError(f"{where}: line {number}: a value is not a number") from None
    if header is None or "time_s" not in header:
        raise GaitDataError(f"{where}: no header row with a 'time_s' column ({TABLE_FORMAT})")
    data = np.array(rows, dtype=float).reshape(-1, len(header))
    if len(data) < MIN_SAMPLES:
        raise GaitDataError(f"{where}: {len(data)} data rows; at least {MIN_SAMPLES} are needed")
    time = data[:, header.index("time_s")]
    for j, name in enumerate(header):      # markers may have gaps (NaN, filled or refused later)
        bad = ~np.isfinite(data[:, j])
        if bad.any() and (name == "time_s" or _PLATE_COLUMN.match(name)):
            first = int(np.argmax(bad))
            at = "" if name == "time_s" else f", the first at time_s = {time[first]:g}"
            raise GaitDataError(f"{where}: column {name!r} has {int(bad.sum())} NaN or infinite value(s){at}; "
                                "force-plate and time columns must be complete (only marker columns may "
                                "have gaps)")
    steps = np.diff(time)
    if np.any(steps <= 0) or np.ptp(steps) > 1e-6 * max(1.0, float(np.mean(steps))) + 1e-9:
        raise GaitDataError(f"{where}: time_s must increase in equal steps (one sampling rate)")
    rate = 1.0 / float(np.mean(steps))
    if rate < MIN_TABLE_RATE_HZ:
        raise GaitDataError(f"{where}: time_s steps of {1.0 / rate:g} s ({rate:g} Hz); a gait recording samples at "
                            f"{MIN_TABLE_RATE_HZ:g} Hz or more: is time_s in milliseconds?")
    markers: dict = {}
    plates: dict = {}
    for j, name in enumerate(header):
        if name == "time_s":
            continue
        mp, mm = _PLATE_COLUMN.match(name), _MARKER_COLUMN.match(name)
        if mp:
            k, q, axis, unit = int(mp["k"]), mp["q"], "xyz".index(mp["axis"]), mp["unit"]
            scale = (_unit_scale(f"{where}: column {name!r}", unit, {"N": 1.0}) if q == "f"
                     else _unit_scale(f"{where}: column {name!r}", unit, MOMENT_UNITS))
            plates.setdefault(k, {"f": [None] * 3, "m": [None] * 3})[q][axis] = data[:, j] * scale
        elif mm:
            scale = _unit_scale(f"{where}: column {name!r}", mm["unit"], LENGTH_UNITS)
            markers.setdefault(mm["name"], [None] * 3)["xyz".index(mm["axis"])] = data[:, j] * scale
        else:
            raise GaitDataError(f"{where}: column {name!r} is neither a marker (NAME_x_mm) nor a plate "
                                "channel (plate1_fx_N, plate1_mx_Nmm); units go in the name")
    for name, axes in markers.items():
        missing = [a for a, col in zip("xyz", axes) if col is None]
        if missing:
            raise GaitDataError(f"{where}: marker {name!r} has no {', '.join(missing)} column(s)")
    out_plates = []
    for k in sorted(plates):
        channels = plates[k]
        missing = [f"plate{k}_{q}{a}" for q in "fm" for a, col in zip("xyz", channels[q]) if col is None]
        if missing:
            raise GaitDataError(f"{where}: plate {k} lacks column(s) {missing}")
        centre = _meta_vector(meta, f"plate{k}_centre_m", where)
        origin = _meta_vector(meta, f"plate{k}_origin_m", where)
        force = np.column_stack(channels["f"])
        moment = np.column_stack(channels["m"]) + np.cross(force, origin)
        out_plates.append(Plate(force, moment, centre, np.array([0.0, 0.0, 1.0])))
    body_weight, source = None, ""
    if "body_mass_kg" in meta:
        try:
            mass = float(meta["body_mass_kg"])
        except ValueError:
            raise GaitDataError(f"{where}: body_mass_kg {meta['body_mass_kg']!r} is not a number") from None
        body_weight, source = mass * GRAVITY_M_S2, f"body_mass_kg = {mass:g} kg in the file"
    return GaitTrial(where, TABLE_FORMAT, rate, {n: np.column_stack(a) for n, a in markers.items()},
                     rate, out_plates, body_weight, source)


def _meta_vector(meta, key, where) -> np.ndarray:
    if key not in meta:
        raise GaitDataError(f"{where}: missing comment line '# {key}: x y z' (metres, lab axes)")
    try:
        values = [float(x) for x in meta[key].replace(",", " ").split()]
    except ValueError:
        values = []
    if len(values) != 3:
        raise GaitDataError(f"{where}: '# {key}' must hold three numbers in metres, got {meta[key]!r}")
    return np.array(values)


# --------------------------------------------------------------------------- processing


def lowpass(signal: np.ndarray, rate_hz: float, cutoff_hz: float) -> np.ndarray:
    """Zero-lag Butterworth low-pass along axis 0 (2nd order, forward and backward)."""
    from scipy.signal import butter, filtfilt

    if not 0 < cutoff_hz < 0.5 * rate_hz:
        raise GaitDataError(f"cut-off {cutoff_hz:g} Hz must lie between 0 and half the sampling rate "
                            f"({0.5 * rate_hz:g} Hz)")
    b, a = butter(BUTTERWORTH_ORDER, cutoff_hz / (0.5 * rate_hz))
    padlen = min(3 * max(len(a), len(b)), len(signal) - 1)
    return filtfilt(b, a, signal, axis=0, padlen=padlen)


def _normal_force(plate: Plate, rate_hz: float, cutoff_hz: float) -> np.ndarray:
    force = lowpass(plate.force_N, rate_hz, cutoff_hz)
    return np.abs(force @ plate.normal)


MAX_THRESHOLD_N = HEADER_BODY_WEIGHT_RANGE_N[1]    # above the heaviest subject's weight no stance is found


def _check_threshold(threshold_N) -> float:
    """The load threshold of a stance: a finite force in 0 < N <= 3000 (a subject's weight)."""
    try:
        value = float(threshold_N)
    except (TypeError, ValueError):
        value = math.nan
    if isinstance(threshold_N, (bool, str)) or not 0.0 < value <= MAX_THRESHOLD_N:
        raise GaitDataError(f"threshold {threshold_N!r} N: expected a force above 0 and at most "
                            f"{MAX_THRESHOLD_N:g} N (default {LOAD_THRESHOLD_N:g} N)")
    return value


def find_stances(trial: GaitTrial, threshold_N: float = LOAD_THRESHOLD_N,
                 force_cutoff_hz: float = FORCE_CUTOFF_HZ, plate: int | None = None,
                 side: str | None = None) -> list[Stance]:
    """Complete loaded intervals of the plates (normal force above ``threshold_N``), in time order.

    With ``side`` ("r" or "l"; for recordings that say which plate or force set is which
    foot, :attr:`GaitTrial.plate_sides`) only that foot's stances, numbered 1.. among them.
    """
    if not trial.plates:
        raise GaitDataError(f"{trial.source}: no force plate in the recording")
    _check_threshold(threshold_N)
    numbers = range(1, len(trial.plates) + 1) if plate is None else [_check_plate(trial, plate)]
    t = trial.analog_time_s
    found = []
    for k in numbers:
        fn = _normal_force(trial.plates[k - 1], trial.analog_rate_hz, force_cutoff_hz)
        loaded = np.concatenate([[False], fn > threshold_N, [False]])
        change = np.diff(loaded.astype(int))
        for s, e in zip(np.flatnonzero(change == 1), np.flatnonzero(change == -1) - 1):
            if s == 0 or e == len(fn) - 1:
                continue                                   # cut by the start or end: incomplete
            if t[e] - t[s] >= MIN_STANCE_S:
                found.append((t[s], t[e], float(fn[s:e + 1].max()), k))
    found.sort()
    if side is not None:
        found = [f for f in found if trial.plate_sides[f[3] - 1] == side]
    return [Stance(i + 1, k, float(a), float(b), peak) for i, (a, b, peak, k) in enumerate(found)]


def _check_plate(trial: GaitTrial, plate: int) -> int:
    if isinstance(plate, bool) or not isinstance(plate, (int, np.integer)) or not 1 <= plate <= len(trial.plates):
        raise GaitDataError(f"plate {plate!r}: the recording has plate(s) 1..{len(trial.plates)}")
    return int(plate)


def parse_markers(text: str | None, roles=ROLES) -> dict | None:
    """``knee=RKNE,ankle=RANK,heel=RHEE,toe=RTOE`` -> {role: label}; every role of ``roles`` required.

    With the shank angle from inverse kinematics only ``heel`` and ``toe`` are needed
    (knee and ankle, if given, are ignored).
    """
    if text is None:
        return None
    out = {}
    for item in text.split(","):
        role, sep, label = item.partition("=")
        role, label = role.strip().lower(), label.strip()
        if not sep or not label or role not in ROLES:
            raise GaitDataError(f"--markers {text!r}: expected {','.join(r + '=LABEL' for r in roles)}")
        out[role] = label
    missing = [r for r in roles if r not in out]
    if missing:
        raise GaitDataError(f"--markers {text!r}: missing {', '.join(missing)}; give all of {', '.join(roles)}")
    return {r: out[r] for r in roles}


def fill_gaps(series: np.ndarray, max_gap_frames: int = MAX_GAP_FRAMES) -> tuple[np.ndarray, int]:
    """Interior marker gaps of up to ``max_gap_frames`` frames filled by a cubic spline.

    ``series`` is (n, 3) with NaN rows where the marker was not seen. The spline
    (``scipy.interpolate.CubicSpline``, not-a-knot) runs through every seen frame, so
    a filled gap follows the marker's path on both sides, as gait tools fill short
    gaps. Gaps at the start or end of the recording and longer gaps stay NaN (no
    extrapolation, no long guesses). Returns the filled series and the number of
    frames filled.
    """
    from scipy.interpolate import CubicSpline

    seen = np.all(np.isfinite(series), axis=1)
    if seen.all() or seen.sum() < 4 or max_gap_frames <= 0:
        return series, 0
    fill = np.zeros_like(seen)
    for start, length in _runs(~seen):
        if start > 0 and start + length < len(seen) and length <= max_gap_frames:
            fill[start:start + length] = True
    if not fill.any():
        return series, 0
    frames = np.arange(len(seen))
    out = series.copy()
    out[fill] = CubicSpline(frames[seen], series[seen], axis=0)(frames[fill])
    return out, int(fill.sum())


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, length) of each run of True in a boolean array."""
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return [(int(a), int(b - a)) for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1))]


def _choose_markers(trial: GaitTrial, markers: dict | None, cop_m: np.ndarray, window,
                    roles=ROLES) -> dict:
    if markers is not None:
        missing = [f"{role}={label}" for role, label in markers.items() if label not in trial.markers]
        if missing:
            raise GaitDataError(f"{trial.source}: no marker(s) {', '.join(missing)}; the file has "
                                f"{sorted(trial.markers)}")
        return markers
    complete = [{r: m[r] for r in roles} for m in MARKER_SETS
                if all(m[r] in trial.markers for r in roles)]
    if not complete:
        raise GaitDataError(f"{trial.source}: none of the default marker sets "
                            f"({'; '.join(','.join(m.values()) for m in MARKER_SETS)}) is complete; the file "
                            f"has {sorted(trial.markers)}; name them with --markers "
                            "knee=LABEL,ankle=LABEL,heel=LABEL,toe=LABEL")
    if len(complete) == 1:
        return complete[0]
    # Both feet present: take the foot whose heel-toe midpoint is nearest the plate's COP.
    mid = np.nanmean(cop_m, axis=0)

    def distance(m):
        heel = np.nanmean(trial.markers[m["heel"]][window], axis=0)
        toe = np.nanmean(trial.markers[m["toe"]][window], axis=0)
        return float(np.linalg.norm(0.5 * (heel + toe) - mid))
    return min(complete, key=distance)


def _with_sides(trial: GaitTrial, markers, side) -> GaitTrial:
    """OpenSim force sets whose foot the file does not name get it from the data (the chosen markers)."""
    if not trial.plate_names or all(trial.plate_sides) or not markers or not {"heel", "toe"} <= set(markers):
        return trial
    if any(label not in trial.markers for label in (markers["heel"], markers["toe"])):
        return trial            # _choose_markers names the missing marker
    from dataclasses import replace
    from .opensim import sides_from_markers
    sides, how = sides_from_markers(trial, markers["heel"], markers["toe"], side or "r")
    return replace(trial, plate_sides=sides, plate_side_sources=how)


def _check_side(trial: GaitTrial, side):
    """The foot to import: None keeps every plate (C3D and tables); OpenSim force sets default to r."""
    known = [x for x in trial.plate_sides if x is not None]
    if side is None:
        return "r" if known else None
    if side not in ("r", "l"):
        raise GaitDataError(f"--side {side!r}: allowed r, l")
    if not known:
        raise GaitDataError(f"{trial.source}: the recording does not say which plate is which foot; "
                            "choose the plate with --plate (and that foot's markers with --markers)")
    return side


def _gap_free_window(trial: GaitTrial, chosen: Stance, series: dict, roles: dict, max_gap_frames: int):
    """The frames within the padding around the stance where every marker is seen (after filling).

    A gap left within the stance itself is refused, naming the marker, its time and length.
    """
    t = trial.marker_time_s
    padded = (t >= chosen.start_s - FILTER_PADDING_S) & (t <= chosen.end_s + FILTER_PADDING_S)
    seen = np.ones(len(t), dtype=bool)
    for role, values in series.items():
        ok = np.all(np.isfinite(values), axis=1)
        for start, length in _runs(~ok & padded):
            if t[start] <= chosen.end_s and t[start + length - 1] >= chosen.start_s:
                raise GaitDataError(
                    f"{trial.source}: marker {roles[role]} ({role}) is missing for {length} frame(s) "
                    f"({length / trial.marker_rate_hz:.3f} s) from t = {t[start]:.3f} s, within stance "
                    f"{chosen.index}; gaps of up to {max_gap_frames} frames are filled "
                    "(--max-gap-frames): fill it in the lab's software or choose another stance")
        seen &= ok
    inside = np.flatnonzero(padded & (t >= chosen.start_s) & (t <= chosen.end_s))
    lo, hi = inside[0], inside[-1]
    while lo > 0 and padded[lo - 1] and seen[lo - 1]:
        lo -= 1
    while hi + 1 < len(t) and padded[hi + 1] and seen[hi + 1]:
        hi += 1
    window = np.zeros(len(t), dtype=bool)
    window[lo:hi + 1] = True
    return window


def _ik_shank_angle(ik, side: str, times: np.ndarray, rate_hz: float, cutoff_hz: float, chosen: Stance):
    """The shank angle of an IK result at the output times, low-passed like the markers."""
    if isinstance(ik, (str, Path)):
        from .opensim import shank_angle_from_ik
        t_ik, angle, how = shank_angle_from_ik(ik, side)
    else:
        t_ik, angle, how = ik
    t_ik, angle = np.asarray(t_ik, dtype=float), np.asarray(angle, dtype=float)
    if t_ik[0] > times[0] + 1e-9 or t_ik[-1] < times[-1] - 1e-9:
        raise GaitDataError(f"the inverse kinematics ({how}) cover t = {t_ik[0]:.3f}..{t_ik[-1]:.3f} s; "
                            f"stance {chosen.index} is {chosen.start_s:.3f}..{chosen.end_s:.3f} s")
    if not np.all(np.isfinite(angle)):
        raise GaitDataError(f"the inverse kinematics ({how}) hold values that are not numbers")
    ik_rate = (len(t_ik) - 1) / (t_ik[-1] - t_ik[0])
    if len(t_ik) > 2 * MIN_SAMPLES and cutoff_hz < 0.5 * ik_rate:
        angle = lowpass(angle, ik_rate, cutoff_hz)
    return np.interp(times, t_ik, angle), f"inverse kinematics: {how}"


def import_stance(source, stance: int = 1, markers: dict | str | None = None, plate: int | None = None,
                  body_weight_N: float | None = None, threshold_N: float = LOAD_THRESHOLD_N,
                  marker_cutoff_hz: float = MARKER_CUTOFF_HZ,
                  force_cutoff_hz: float = FORCE_CUTOFF_HZ, *, side: str | None = None, ik=None,
                  max_gap_frames: int = MAX_GAP_FRAMES, foot_length_m: float | None = None) -> ImportedStance:
    """One stance of a recording (a path or a :class:`GaitTrial`) as footenv stance data.

    ``stance`` is 1-based over the stances :func:`find_stances` lists (of ``plate``
    only when given; of the ``side`` when the recording says which foot each force
    set belongs to, as OpenSim files do). ``markers`` maps the roles knee, ankle, heel
    and toe to marker labels (default: the first complete set of :data:`MARKER_SETS`;
    with both feet, the foot on the plate). ``ik`` (an OpenSim IK ``.mot`` path, or
    ``(time_s, angle_rad, description)``) gives the shank angle instead of the knee and
    ankle markers, so that only heel and toe are needed. Marker gaps of up to
    ``max_gap_frames`` are filled (:func:`fill_gaps`) before filtering; a longer gap
    within the stance is refused. ``foot_length_m`` is the sole's length from the heel
    marker, the 100 % of the COP (default: the heel-toe marker distance; give it when the
    toe marker is not at the toe tip, e.g. on the 5th metatarsal head). ``body_weight_N``
    defaults to the body mass in the file. Raises :class:`GaitDataError` naming what is missing or wrong.
    """
    trial = source if isinstance(source, GaitTrial) else read_trial(source)
    roles_needed = FOOT_ROLES if ik is not None else ROLES
    if isinstance(markers, str):
        markers = parse_markers(markers, roles_needed)
    elif markers is not None and ik is not None:
        markers = {r: markers[r] for r in FOOT_ROLES if r in markers}
    if isinstance(max_gap_frames, bool) or not isinstance(max_gap_frames, (int, np.integer)) or max_gap_frames < 0:
        raise GaitDataError(f"max_gap_frames = {max_gap_frames!r}: expected a whole number of frames >= 0")
    trial = _with_sides(trial, markers, side)
    side = _check_side(trial, side)
    stances = find_stances(trial, threshold_N, force_cutoff_hz, plate, side=side)
    where = f"{trial.source}" + (f", plate {plate}" if plate is not None else "") + \
        (f", side {side}" if side is not None else "")
    if not stances:
        raise GaitDataError(f"{where}: no complete stance found (normal force above {threshold_N:g} N for "
                            f"at least {MIN_STANCE_S:g} s, not cut by the start or end of the recording)")
    if isinstance(stance, bool) or not isinstance(stance, (int, np.integer)) or not 1 <= stance <= len(stances):
        raise GaitDataError(f"--stance {stance!r}: {where} has stance(s) 1..{len(stances)}")
    chosen = stances[stance - 1]
    bw, bw_source = _body_weight(trial, body_weight_N)

    # Forces: filter a padded window, then the COP on the plate surface.
    p = trial.plates[chosen.plate - 1]
    ta = trial.analog_time_s
    wa = (ta >= chosen.start_s - FILTER_PADDING_S) & (ta <= chosen.end_s + FILTER_PADDING_S)
    force = lowpass(p.force_N[wa], trial.analog_rate_hz, force_cutoff_hz)
    moment = lowpass(p.moment_centre_Nm[wa], trial.analog_rate_hz, force_cutoff_hz)
    fn = force @ p.normal
    with np.errstate(divide="ignore", invalid="ignore"):
        cop = p.centre_m + np.cross(p.normal, moment) / fn[:, None]
    ta = ta[wa]
    in_stance = (ta >= chosen.start_s) & (ta <= chosen.end_s)

    # Markers: gaps filled, a padded window around the stance without gaps, filtered.
    tm_all = trial.marker_time_s
    in_stance_m = (tm_all >= chosen.start_s) & (tm_all <= chosen.end_s)
    roles = _choose_markers(trial, markers, cop[in_stance], in_stance_m, roles_needed)
    series_all, filled = {}, {}
    for role in roles_needed:
        series_all[role], filled[roles[role]] = fill_gaps(trial.markers[roles[role]], max_gap_frames)
    window = _gap_free_window(trial, chosen, series_all, roles, max_gap_frames)
    filtered = {}
    for role in roles_needed:
        series = series_all[role][window]
        if series.shape[0] < 2 * MIN_SAMPLES:
            raise GaitDataError(f"{trial.source}: too few marker frames around stance {chosen.index}")
        filtered[role] = lowpass(series, trial.marker_rate_hz, marker_cutoff_hz)
    tm = tm_all[window]
    filled = {label: int(np.sum(~np.all(np.isfinite(trial.markers[label][window]), axis=1)))
              for label in filled}

    # Output samples: from the first loaded sample at the marker rate.
    times = np.arange(chosen.start_s, chosen.end_s + 1e-9, 1.0 / trial.marker_rate_hz)
    if times.size < MIN_SAMPLES:
        raise GaitDataError(f"stance {chosen.index} is {chosen.duration_s:.3f} s long: fewer than "
                            f"{MIN_SAMPLES} marker frames")

    def at(t_src, values):
        return np.column_stack([np.interp(times, t_src, values[:, j]) for j in range(values.shape[1])])

    mk = {role: at(tm, filtered[role]) for role in roles_needed}
    grf_lab = at(ta, force)
    cop_lab = at(ta[in_stance], cop[in_stance])

    if ik is None:
        up = p.normal if np.mean((mk["knee"] - mk["ankle"]) @ p.normal) > 0 else -p.normal
    else:       # no shank markers: up is the side of the plate the force pushes the foot to
        up = p.normal if np.mean(force[in_stance] @ p.normal) > 0 else -p.normal
    foot = mk["toe"] - mk["heel"]
    horizontal = np.mean(foot - np.outer(foot @ up, up), axis=0)
    if np.linalg.norm(horizontal) < 1e-6:
        raise GaitDataError(f"{trial.source}: heel and toe markers give no walking direction")
    forward = horizontal / np.linalg.norm(horizontal)

    def sagittal(v):
        return np.column_stack([v @ forward, v @ up])

    heel, toe = sagittal(mk["heel"]), sagittal(mk["toe"])
    foot_length = np.linalg.norm(toe - heel, axis=1)
    if ik is None:
        knee, ankle = sagittal(mk["knee"]), sagittal(mk["ankle"])
        shank = np.linalg.norm(knee - ankle, axis=1)
        _check_range(trial.source, "knee-ankle distance", float(np.median(shank)), SHANK_LENGTH_RANGE_M,
                     "are the marker units right, and the knee and ankle markers the right ones?")
    _check_range(trial.source, "heel-toe distance", float(np.median(foot_length)), FOOT_LENGTH_RANGE_M,
                 "are the marker units right, and the heel and toe markers the right ones?")
    if ik is None:
        pylon_angle = np.arctan2(ankle[:, 0] - knee[:, 0], knee[:, 1] - ankle[:, 1])
        angle_source = f"knee and ankle markers ({roles['knee']}, {roles['ankle']})"
    else:
        pylon_angle, angle_source = _ik_shank_angle(ik, side or "r", times, trial.marker_rate_hz,
                                                    marker_cutoff_hz, chosen)

    sign = 1.0 if np.mean(grf_lab @ up) > 0 else -1.0       # the plate may report action or reaction
    grf = sign * sagittal(grf_lab)
    grf_bw = grf / bw
    peak = float(grf_bw[:, 1].max())
    if not 0.2 <= peak <= 3.5:
        raise GaitDataError(f"{trial.source}: peak vertical GRF is {peak:.2f} body weights (body weight "
                            f"{bw:.1f} N, {bw_source}); expected 0.2..3.5: check the body weight and the "
                            "force units")
    cop2 = sagittal(cop_lab)
    axis = (toe - heel) / foot_length[:, None]
    if foot_length_m is None:
        sole_length, sole_source = foot_length, "the heel-toe marker distance"
    else:
        sole_length = v_foot_length(foot_length_m)
        sole_source = f"given: {sole_length * 1e3:.1f} mm from the heel marker"
    cop_fraction = np.einsum("ij,ij->i", cop2 - heel, axis) / sole_length
    clamped = int(np.sum((cop_fraction < 0) | (cop_fraction > 1)))
    if clamped > CLAMPED_WARN_SHARE * cop_fraction.size:
        past_toe = int(np.sum(cop_fraction > 1))
        cause = (f"{past_toe} pass the toe end: the toe marker ({roles['toe']}) is not at the toe tip; give "
                 "the sole's length from the heel marker (--foot-length MM, foot_length_m=)" if past_toe
                 else "they lie behind the heel marker: is it at the heel end of the sole?")
        import warnings
        warnings.warn(f"{trial.source}: stance {chosen.index}: {clamped} of {cop_fraction.size} COP samples "
                      f"lie outside the foot and are clamped to 0..100 %; {cause}", GaitDataWarning, stacklevel=2)
    cop_fraction = np.clip(cop_fraction, 0.0, 1.0)
    grf_vertical = np.maximum(grf_bw[:, 1], 0.0)

    data = StanceData(time_s=times - times[0], pylon_angle_rad=pylon_angle, grf_vertical_bw=grf_vertical,
                      grf_ap_bw=grf_bw[:, 0], cop_fraction=cop_fraction, synthetic=False,
                      source=f"{trial.source} stance {chosen.index}", body_weight_N=bw,
                      body_weight_source=bw_source)
    info = dict(source=trial.source, file_format=trial.file_format, stance=chosen.index,
                stances=len(stances), plate=chosen.plate, start_s=chosen.start_s, end_s=chosen.end_s,
                markers=roles, body_weight_N=bw, body_weight_source=bw_source,
                threshold_N=threshold_N, marker_cutoff_hz=marker_cutoff_hz, force_cutoff_hz=force_cutoff_hz,
                marker_rate_hz=trial.marker_rate_hz, analog_rate_hz=trial.analog_rate_hz,
                foot_length_m=float(np.median(foot_length)),
                sole_length_m=float(np.median(sole_length)), sole_length_source=sole_source,
                shank_length_m=float(np.median(shank)) if ik is None else None,
                side=side, angle_source=angle_source, filled_frames=filled, max_gap_frames=max_gap_frames,
                cop_samples_clamped=clamped, forward_axis=forward.tolist(), up_axis=up.tolist(),
                foot_speed_m_per_s=float(np.mean(np.gradient(0.5 * (heel[:, 0] + toe[:, 0]), times))))
    return ImportedStance(data, _provenance(info), info)


def _check_range(source, what, value, bounds, hint):
    if not bounds[0] <= value <= bounds[1]:
        raise GaitDataError(f"{source}: {what} is {value:.4g} m; expected {bounds[0]:g}..{bounds[1]:g} m: {hint}")


def stride_body_weight(trial: GaitTrial, threshold_N: float = LOAD_THRESHOLD_N,
                       force_cutoff_hz: float = FORCE_CUTOFF_HZ) -> tuple[float, str]:
    """Body weight [N] as the mean vertical force of both feet over the trial's whole strides.

    Over a stride (one load onset of a foot to its next) of steady gait the body's
    vertical momentum comes back to its value, so the mean of the summed plate forces
    is the weight. Needs a recording that says which plate or force set is which foot
    (:attr:`GaitTrial.plate_sides`) and holds both feet over at least one whole stride;
    else :class:`GaitDataError` says why. Returns the weight and its basis, for the header.
    """
    sides = trial.plate_sides
    if not ("r" in sides and "l" in sides):
        raise GaitDataError("the recording does not say which plate is which foot, so no stride of both "
                            "feet can be told")
    t = trial.analog_time_s
    normal = {k: np.abs(lowpass(p.force_N, trial.analog_rate_hz, force_cutoff_hz) @ p.normal)
              for k, p in enumerate(trial.plates)}
    total = sum(normal.values())
    means, spans = [], []
    for side in ("r", "l"):
        foot = sum(normal[k] for k, s in enumerate(sides) if s == side)
        onsets = [a for a, _ in _runs(foot > threshold_N) if a > 0]
        for a, b in zip(onsets, onsets[1:]):
            means.append(float(np.mean(total[a:b])))
            spans.append((float(t[a]), float(t[b])))
    if not means:
        raise GaitDataError("the recording holds no whole stride (two load onsets of the same foot) of both "
                            "feet")
    weight = float(np.mean(means))
    strides = "; ".join(f"{a:.3f}..{b:.3f} s" for a, b in spans)
    return weight, (f"estimated: mean vertical force of both feet over {len(means)} whole stride(s) "
                    f"({strides}): {weight:.1f} N = {weight / GRAVITY_M_S2:.1f} kg, stride means "
                    f"{min(means):.1f}..{max(means):.1f} N")


def _body_weight(trial: GaitTrial, body_weight_N) -> tuple[float, str]:
    if body_weight_N is not None:
        bw, source = float(body_weight_N), "given"
    elif trial.body_weight_N is not None:
        bw, source = trial.body_weight_N, trial.body_weight_source
    else:
        try:
            bw, source = stride_body_weight(trial)
        except GaitDataError as exc:
            raise GaitDataError(f"{trial.source}: no body mass in the file, and it cannot be estimated "
                                f"({exc}); give the body weight (--body-weight N, or body_weight_N=)") from None
    if not (math.isfinite(bw) and BODY_WEIGHT_RANGE_N[0] <= bw <= BODY_WEIGHT_RANGE_N[1]):
        raise GaitDataError(f"body weight {bw!r} N ({source}) is outside {BODY_WEIGHT_RANGE_N[0]:g}.."
                            f"{BODY_WEIGHT_RANGE_N[1]:g} N (newtons, not kilograms)")
    return bw, source


def _provenance(info: dict) -> list[str]:
    roles = ", ".join(f"{r}={label}" for r, label in info["markers"].items())
    filled = info.get("filled_frames") or {}
    gaps = (", ".join(f"{label} {n}" for label, n in filled.items()) if any(filled.values()) else "none")
    return [
        f"Imported from {info['source']} ({info['file_format']}) by footenv.stance.gait.import_stance.",
        f"Stance {info['stance']} of {info['stances']}: plate {info['plate']}, t = {info['start_s']:.4f}"
        f"..{info['end_s']:.4f} s in the recording (normal force above {info['threshold_N']:g} N).",
        f"Markers: {roles}; marker rate {info['marker_rate_hz']:g} Hz, force rate {info['analog_rate_hz']:g} Hz.",
        f"Marker frames filled (cubic spline over gaps of up to {info['max_gap_frames']} frames): {gaps}.",
        f"Filters: zero-lag Butterworth (2nd order, forward and backward): markers {info['marker_cutoff_hz']:g} Hz, "
        f"forces and moments {info['force_cutoff_hz']:g} Hz.",
        f"Body weight {info['body_weight_N']:.2f} N ({info['body_weight_source']}).",
        f"Foot frame: heel marker to toe marker, length {info['foot_length_m'] * 1e3:.1f} mm; COP 100 % at "
        f"{info['sole_length_m'] * 1e3:.1f} mm from the heel marker ({info['sole_length_source']}); "
        f"COP samples clamped to 0..100 %: {info['cop_samples_clamped']}; mean foot marker velocity "
        f"{info['foot_speed_m_per_s']:+.3f} m/s forward (about -belt speed on a treadmill).",
        f"pylon_angle_rad: shank tilt from vertical from the {info['angle_source']}, positive = foot ahead;",
        "GRF on the foot in body weights (AP positive forward); COP in % of heel-toe length, 0 = heel.",
    ]


def write_imported(imported: ImportedStance, path) -> Path:
    """Write an imported stance as a stance CSV with its provenance header."""
    return save_stance(imported.stance, path, imported.comments)


def import_all(source, out_dir, *, stem: str | None = None, **options) -> list[tuple[Path, ImportedStance]]:
    """Every complete stance of the chosen side (or of every plate) written as ``STEM_sK.csv`` in ``out_dir``.

    ``options`` are those of :func:`import_stance` except ``stance``. A stance that
    cannot be imported (a long marker gap, say) is skipped with its reason in the
    returned list's place: the list holds ``(path, imported)`` for the written ones;
    the refusals are raised together if none could be written. Returns the written.
    """
    if "stance" in options:
        raise TypeError("import_all imports every stance; 'stance' is not an option")
    trial = source if isinstance(source, GaitTrial) else read_trial(
        source, options.pop("grf", None), options.pop("external_loads", None))
    markers = options.get("markers")
    if isinstance(markers, str):
        markers = options["markers"] = parse_markers(markers, FOOT_ROLES if options.get("ik") is not None
                                                     else ROLES)
    trial = _with_sides(trial, markers, options.get("side"))
    side = _check_side(trial, options.get("side"))
    stances = find_stances(trial, options.get("threshold_N", LOAD_THRESHOLD_N),
                           options.get("force_cutoff_hz", FORCE_CUTOFF_HZ), options.get("plate"), side=side)
    if not stances:
        raise GaitDataError(f"{trial.source}: no complete stance found")
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise GaitDataError(f"--out {out_dir}: not a folder")
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = stem or Path(trial.source.split(" + ")[0]).stem
    written, refused = [], []
    for st in stances:
        try:
            imported = import_stance(trial, stance=st.index, **options)
        except GaitDataError as exc:
            refused.append(f"stance {st.index}: {exc}")
            continue
        path = out_dir / f"{stem}{'_' + side if side else ''}_s{st.index}.csv"
        check_output("--out", path, (".csv",))        # a FIFO or a read-only file of that name
        with atomic_target(path) as tmp:
            write_imported(imported, tmp)
        written.append((path, imported))
    if not written:
        raise GaitDataError("no stance could be imported: " + "; ".join(refused))
    for line in refused:
        import warnings
        warnings.warn(f"{trial.source}: {line}", stacklevel=2)
    return written
