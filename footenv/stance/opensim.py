"""OpenSim's gait files in: ``.trc`` markers, ``_grf.mot`` force sets, IK ``.mot``, ExternalLoads ``.xml``.

OpenSim users hold a trial as a marker file (``.trc``: tab-separated, a five-line
header whose third line gives ``DataRate`` and ``Units``, mm or m), a ground-reaction
file (``.mot``/``.sto``: a header ending in ``endheader``, then a tab- or
space-separated table with a ``time`` column) and often an inverse-kinematics result
(the same ``.mot`` layout, angles in degrees or radians as its ``inDegrees`` says).

Force sets
    A ``_grf.mot`` holds one *force set* per foot (not per plate: the steps of one
    foot on several plates are merged into one set), each as force ``..._v{x,y,z}``
    [N], point of application ``..._p{x,y,z}`` [m] and torque ``..._torque_{x,y,z}``
    [N·m], all in the ground frame. Any prefix or infix OpenSim tools write is read:
    ``ground_force_vx``, ``1_ground_force_vx``, ``ground_force_r_vx``,
    ``R_ground_force_vx``, ``l_ground_force_vx``; the torque columns are matched to
    the force set with the same prefix and infix. Each force set becomes a
    :class:`~footenv.stance.gait.Plate` of a :class:`~footenv.stance.gait.GaitTrial`
    whose surface is the horizontal plane through the point of application and whose
    moment about its centre reproduces that point (``M = (p - c) x F + T``), so the
    rest of :mod:`footenv.stance.gait` (stance detection, COP, filters) works on it
    unchanged. OpenSim's ground frame has y up: the plate normal is +y.

Which force set is which foot
    From the ExternalLoads ``.xml`` where given (``applied_to_body`` ``calcn_r`` or
    ``calcn_l`` of the ``force_identifier``), else from the column names (an ``r``/``l``,
    ``R``/``L``, ``right``/``left`` prefix or infix), else from the data: the force set
    whose point of application lies under the chosen side's heel and toe markers
    (:func:`footenv.stance.gait.import_stance` chooses it).

Shank angle from IK (:func:`shank_angle_from_ik`)
    In OpenSim's sagittal convention (rotations about the ground's z axis, which
    points to the subject's right; x forward, y up) pelvis tilt, hip flexion and knee
    angle add up to the shank's rotation from its upright pose: ``pelvis_tilt +
    hip_flexion_s + knee_angle_s`` where the knee angle is negative in flexion (gait2354,
    gait2392, gait10dof18musc), ``pelvis_tilt + hip_flexion_s - knee_angle_s`` where it
    is positive in flexion (Rajagopal 2015, Hamner 2010). The ``.mot`` does not say which
    model wrote it, so the sign is read from the data: in gait the knee flexes by 40-120
    degrees and hyperextends by a few at most, so the knee angle's larger excursion from
    zero is flexion. A knee angle that never leaves +-10 degrees is refused (its sign
    cannot be told). A positive sum swings the distal shank forward, i.e. the foot
    ahead of the knee, which is footenv's positive pylon angle. The planar sum ignores
    hip adduction and rotation (a few degrees in gait).
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .gait import GRAVITY_M_S2, LENGTH_UNITS, GaitDataError, GaitTrial, Plate

SIDES = ("r", "l")
_SIDE_WORDS = {"r": "r", "right": "r", "l": "l", "left": "l"}
# <prefix>ground_force_<infix>v|p<axis>, <prefix>ground_torque_<infix><axis>
_FORCE_COLUMN = re.compile(r"^(?P<pre>.*?)ground_force_(?P<mid>(?:[A-Za-z0-9]+_)?)(?P<q>[vp])(?P<axis>[xyz])$")
_TORQUE_COLUMN = re.compile(r"^(?P<pre>.*?)ground_torque_(?P<mid>(?:[A-Za-z0-9]+_)?)(?P<axis>[xyz])$")
IK_SHANK_COORDINATES = ("pelvis_tilt", "hip_flexion_{side}", "knee_angle_{side}")
TIME_STEP_TOLERANCE = 0.5          # of one sample: the rounding of time columns written to 4 decimals


@dataclass
class Table:
    """A ``.mot``/``.sto`` table: its header lines as key/value, its columns, its rows."""

    source: str
    header: dict
    columns: list
    data: np.ndarray               # (n, len(columns))

    def column(self, name: str) -> np.ndarray:
        """The values of one column (raises :class:`GaitDataError` naming the columns there are)."""
        try:
            return self.data[:, self.columns.index(name)]
        except ValueError:
            raise GaitDataError(f"{self.source}: no column {name!r}; the file has {self.columns}") from None

    @property
    def in_degrees(self) -> bool:
        """Whether angles are in degrees (``inDegrees=yes``; OpenSim's default when absent is no)."""
        return self.header.get("inDegrees", "no").strip().lower() in ("yes", "true", "1")


@dataclass(frozen=True)
class ForceSet:
    """The columns of one force set of a ``_grf.mot`` and the foot it belongs to, if known."""

    key: str                       # prefix + infix, e.g. "", "1_", "r_", "R_"
    force: tuple                   # column names vx, vy, vz
    point: tuple                   # px, py, pz
    torque: tuple | None           # x, y, z, or None where the file has no torque columns
    side: str | None               # "r", "l" or None
    side_source: str = ""


def read_trc(path) -> tuple[float, float, dict]:
    """Markers of a ``.trc`` file: (rate [Hz], time of the first frame [s], {label: (n, 3) [m]}).

    Missing values (empty cells) are NaN. Units from the header's ``Units`` (mm or m).
    """
    path = Path(path)
    where = str(path)
    lines = _read_lines(path)
    if len(lines) < 6 or not lines[0].startswith("PathFileType"):
        raise GaitDataError(f"{where}: not a .trc marker file (its first line should start with "
                            "'PathFileType')")
    keys, values = lines[1].split("\t"), lines[2].split("\t")
    meta = {k.strip(): v.strip() for k, v in zip(keys, values)}
    try:
        rate = float(meta["DataRate"])
    except (KeyError, ValueError):
        raise GaitDataError(f"{where}: header line 3 has no DataRate (got {meta})") from None
    if not (math.isfinite(rate) and rate > 0):
        raise GaitDataError(f"{where}: DataRate {rate!r} must be a positive number of frames per second")
    unit = meta.get("Units", "")
    if unit not in LENGTH_UNITS:
        raise GaitDataError(f"{where}: Units {unit!r}; allowed: {', '.join(LENGTH_UNITS)}")
    scale = LENGTH_UNITS[unit]
    names = lines[3].split("\t")
    if len(names) < 2 or names[0].strip() != "Frame#" or names[1].strip().lower() != "time":
        raise GaitDataError(f"{where}: line 4 should begin 'Frame#<TAB>Time'")
    labels = [n.strip() for n in names[2::3] if n.strip()]
    rows = []
    for number, line in enumerate(lines[5:], start=6):
        if not line.strip():
            continue
        fields = line.split("\t")
        if len(fields) < 2 + 3 * len(labels):
            fields += [""] * (2 + 3 * len(labels) - len(fields))
        try:
            rows.append([float(f) if f.strip() else math.nan for f in fields[1:2 + 3 * len(labels)]])
        except ValueError:
            raise GaitDataError(f"{where}: line {number}: a value is not a number") from None
    if not rows:
        raise GaitDataError(f"{where}: no marker frames")
    data = np.array(rows, dtype=float)
    time = data[:, 0]
    _check_uniform(where, time, rate)
    markers = {label: data[:, 1 + 3 * i:4 + 3 * i] * scale for i, label in enumerate(labels)}
    return rate, float(time[0]), markers


def read_mot(path) -> Table:
    """A ``.mot``/``.sto`` table (header up to ``endheader``, then columns with ``time`` first)."""
    path = Path(path)
    where = str(path)
    lines = _read_lines(path)
    try:
        end = next(i for i, line in enumerate(lines) if line.strip().lower() == "endheader")
    except StopIteration:
        raise GaitDataError(f"{where}: no 'endheader' line: not an OpenSim .mot/.sto file") from None
    header = {}
    for line in lines[:end]:
        key, sep, value = line.partition("=")
        if sep:
            header[key.strip()] = value.strip()
    body = [line for line in lines[end + 1:] if line.strip()]
    if not body:
        raise GaitDataError(f"{where}: no column names after 'endheader'")
    columns = body[0].split("\t") if "\t" in body[0] else body[0].split()
    columns = [c.strip() for c in columns if c.strip()]
    if not columns or columns[0].lower() != "time":
        raise GaitDataError(f"{where}: the first column is {columns[:1]}, expected 'time'")
    rows = []
    for number, line in enumerate(body[1:], start=end + 3):
        fields = line.split()
        if len(fields) != len(columns):
            raise GaitDataError(f"{where}: a data row has {len(fields)} values, expected {len(columns)} "
                                f"(line {number})")
        try:
            rows.append([float(f) for f in fields])
        except ValueError:
            raise GaitDataError(f"{where}: line {number}: a value is not a number") from None
    if len(rows) < 2:
        raise GaitDataError(f"{where}: {len(rows)} data row(s); at least 2 are needed")
    data = np.array(rows, dtype=float)
    if np.any(np.diff(data[:, 0]) <= 0):
        raise GaitDataError(f"{where}: time must increase from row to row")
    return Table(where, header, columns, data)


def force_sets(table: Table) -> list[ForceSet]:
    """The force sets a ``_grf.mot`` holds, by their column names, in the order they appear."""
    found: dict = {}
    order = []
    for name in table.columns[1:]:
        mf, mt = _FORCE_COLUMN.match(name), _TORQUE_COLUMN.match(name)
        if mf:
            key = mf["pre"] + mf["mid"]
            entry = found.setdefault(key, {"v": {}, "p": {}, "t": {}})
            entry[mf["q"]][mf["axis"]] = name
        elif mt:
            key = mt["pre"] + mt["mid"]
            entry = found.setdefault(key, {"v": {}, "p": {}, "t": {}})
            entry["t"][mt["axis"]] = name
        else:
            continue
        if key not in order:
            order.append(key)
    sets = []
    for key in order:
        entry = found[key]
        missing = [f"{key}ground_force_{q}{a}" for q in "vp" for a in "xyz" if a not in entry[q]]
        if len(entry["v"]) == 0:
            continue                        # torque columns without a force: not a force set
        if missing:
            raise GaitDataError(f"{table.source}: force set {key or '(no prefix)'!r} lacks column(s) "
                                f"{missing}")
        torque = tuple(entry["t"][a] for a in "xyz") if len(entry["t"]) == 3 else None
        side = _side_from_name(key)
        sets.append(ForceSet(key, tuple(entry["v"][a] for a in "xyz"), tuple(entry["p"][a] for a in "xyz"),
                             torque, side, f"column names ({key!r})" if side else ""))
    if not sets:
        raise GaitDataError(f"{table.source}: no force set (columns like ground_force_vx, ground_force_px, "
                            f"ground_torque_x); the file has {table.columns}")
    return sets


def _side_from_name(key: str) -> str | None:
    words = [w.lower() for w in re.split(r"[_\W]+", key) if w]
    sides = {_SIDE_WORDS[w] for w in words if w in _SIDE_WORDS}
    return sides.pop() if len(sides) == 1 else None


def read_external_loads(path) -> dict:
    """An ExternalLoads ``.xml``: {force identifier (column prefix): side "r"/"l"} from ``applied_to_body``."""
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as exc:
        raise GaitDataError(f"{path}: not a readable ExternalLoads XML ({exc})") from None
    sides = {}
    for force in root.iter("ExternalForce"):
        body = (force.findtext("applied_to_body") or "").strip()
        ident = (force.findtext("force_identifier") or "").strip()
        disabled = (force.findtext("isDisabled") or "false").strip().lower() == "true"
        if disabled or not ident:
            continue
        match = re.search(r"_(r|l)$", body.lower())
        if not match:
            raise GaitDataError(f"{path}: ExternalForce {force.get('name')!r} is applied to {body!r}; "
                                "expected a body ending in _r or _l (e.g. calcn_r)")
        if not ident.endswith("ground_force_v") and not ident.endswith("v"):
            raise GaitDataError(f"{path}: force_identifier {ident!r} should end in 'v' (e.g. ground_force_v)")
        sides[ident[:-len("ground_force_v")] if ident.endswith("ground_force_v") else ident[:-1]] = match[1]
    if not sides:
        raise GaitDataError(f"{path}: no enabled ExternalForce with a force_identifier")
    return sides


def read_opensim_trial(markers_path, grf_path, external_loads=None) -> GaitTrial:
    """A :class:`GaitTrial` from a ``.trc`` and a ``_grf.mot`` (and ExternalLoads ``.xml``, optional).

    Each force set is a plate (see the module doc); ``plate_sides`` on the trial lists
    the foot of each, where known.
    """
    rate, start, markers = read_trc(markers_path)
    table = read_mot(grf_path)
    sets = force_sets(table)
    if external_loads is not None:
        named = read_external_loads(external_loads)
        unknown = [k for k in named if k not in {s.key for s in sets}]
        if unknown:
            raise GaitDataError(f"{external_loads}: force identifier(s) {[k + 'ground_force_v' for k in unknown]} "
                                f"are not in {grf_path} (force sets there: "
                                f"{[s.key + 'ground_force_v' for s in sets]})")
        sets = [ForceSet(s.key, s.force, s.point, s.torque, named.get(s.key, s.side),
                         f"ExternalLoads {Path(external_loads).name}" if s.key in named else s.side_source)
                for s in sets]
    time = table.data[:, 0]
    analog_rate = (len(time) - 1) / float(time[-1] - time[0])
    _check_uniform(table.source, time, analog_rate)
    plates = [_plate(table, s) for s in sets]
    return GaitTrial(f"{markers_path} + {grf_path}", "OpenSim .trc/.mot", rate, markers, analog_rate,
                     plates, marker_start_s=start, analog_start_s=float(time[0]),
                     plate_sides=[s.side for s in sets], plate_side_sources=[s.side_source for s in sets],
                     plate_names=[s.key + "ground_force" for s in sets])


def _plate(table: Table, s: ForceSet) -> Plate:
    force = np.column_stack([table.column(c) for c in s.force])
    point = np.column_stack([table.column(c) for c in s.point])
    torque = (np.column_stack([table.column(c) for c in s.torque]) if s.torque is not None
              else np.zeros_like(force))
    loaded = np.linalg.norm(force, axis=1) > 1e-9
    height = float(np.median(point[loaded, 1])) if np.any(loaded) else 0.0
    centre = np.array([0.0, height, 0.0])
    point = np.where(np.isfinite(point), point, centre)          # unloaded samples may carry NaN points
    moment = np.cross(point - centre, force) + torque
    return Plate(force, moment, centre, np.array([0.0, 1.0, 0.0]))


def shank_angle_from_ik(path, side: str = "r") -> tuple[np.ndarray, np.ndarray, str]:
    """(time [s], shank angle [rad], how it was computed) from an OpenSim IK ``.mot``.

    The shank angle is footenv's pylon angle (positive: the foot ahead of the knee):
    ``pelvis_tilt + hip_flexion_<side> + knee_angle_<side>`` (see the module doc).
    """
    if side not in SIDES:
        raise GaitDataError(f"side {side!r}: allowed {', '.join(SIDES)}")
    table = read_mot(path)
    names = [c.format(side=side) for c in IK_SHANK_COORDINATES]
    if not table.in_degrees:
        for n in names:
            largest = float(np.nanmax(np.abs(table.column(n)))) if np.isfinite(table.column(n)).any() else 0.0
            if largest > 2.0 * math.pi:
                raise GaitDataError(f"{path}: column {n!r} reaches {largest:.4g}, more than a turn in radians, "
                                    "but the header says inDegrees=no; are the angles in degrees "
                                    "(inDegrees=yes)?")
    to_rad = math.pi / 180.0 if table.in_degrees else 1.0
    pelvis, hip, knee = (table.column(n) * to_rad for n in names)
    sign = _knee_flexion_sign(path, names[2], knee)
    angle = pelvis + hip - sign * knee
    unit = "degrees" if table.in_degrees else "radians"
    operator, flexion = ("+", "negative") if sign < 0 else ("-", "positive")
    how = f"{names[0]} + {names[1]} {operator} {names[2]} (knee {flexion} in flexion) from {path} ({unit})"
    return table.data[:, 0].copy(), angle, how


KNEE_SIGN_MIN_RAD = math.radians(10.0)


def _knee_flexion_sign(path, name: str, knee: np.ndarray) -> float:
    """+1 where the IK's knee angle is positive in flexion, -1 where negative (module doc)."""
    finite = knee[np.isfinite(knee)]
    if finite.size == 0:
        raise GaitDataError(f"{path}: column {name!r} has no finite value")
    high, low = float(finite.max()), float(finite.min())
    if max(high, -low) < KNEE_SIGN_MIN_RAD:
        raise GaitDataError(f"{path}: column {name!r} stays within {math.degrees(low):+.1f}..{math.degrees(high):+.1f} "
                            f"degrees, so whether it is positive or negative in flexion cannot be told "
                            f"(a gait trial flexes the knee by more than {math.degrees(KNEE_SIGN_MIN_RAD):.0f}); "
                            "give knee and ankle markers instead (--markers knee=...,ankle=...); if the angles are "
                            "radians, the header's inDegrees=yes is wrong")
    return 1.0 if high > -low else -1.0


def _read_lines(path: Path) -> list:
    if not path.is_file():
        raise GaitDataError(f"{path}: no such file" if not path.exists() else f"{path}: not a regular file")
    try:
        return path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError as exc:
        raise GaitDataError(f"{path}: cannot be read ({exc.strerror})") from None


def _check_uniform(where: str, time: np.ndarray, rate: float) -> None:
    steps = np.diff(time)
    if np.any(steps <= 0):
        raise GaitDataError(f"{where}: time must increase from frame to frame")
    if steps.size and np.max(np.abs(steps - 1.0 / rate)) > TIME_STEP_TOLERANCE / rate:
        raise GaitDataError(f"{where}: time steps vary from {steps.min():.6g} to {steps.max():.6g} s; "
                            f"one sampling rate ({rate:g} Hz) is needed")


FOOT_MATCH_M = 0.10      # a force set is under a foot when its point of application lies this close to it


def sides_from_markers(trial: GaitTrial, heel: str, toe: str, side: str) -> tuple[list, list]:
    """Which force set is which foot, from the data: the one under the ``side`` foot's heel and toe.

    For each force set, the median distance (horizontal, over its loaded samples) from
    its point of application to the segment between the side's heel and toe markers.
    The set nearest that foot, within :data:`FOOT_MATCH_M`, is ``side``; the others are
    the other foot. Returns (sides, how) per force set.
    """
    other = "l" if side == "r" else "r"
    for label in (heel, toe):
        if label in trial.markers and not np.isfinite(trial.markers[label]).any():
            raise GaitDataError(f"{trial.source}: marker {label} has no sample (every frame empty or NaN); "
                                "the heel and toe markers must be recorded during the stance")
    distances = [_distance_to_foot(trial, k, heel, toe) for k in range(len(trial.plates))]
    nearest = int(np.nanargmin(distances)) if np.any(np.isfinite(distances)) else None
    if nearest is None or not distances[nearest] <= FOOT_MATCH_M:
        raise GaitDataError(f"{trial.source}: no force set lies under the {side} foot's markers {heel}, {toe} "
                            f"(median distances {[round(d, 3) for d in distances]} m; within "
                            f"{FOOT_MATCH_M:g} m expected): are they that foot's markers?")
    sides = [side if k == nearest else other for k in range(len(trial.plates))]
    how = [f"data: point of application {d * 1e3:.0f} mm from the {side} foot's heel-toe line" for d in distances]
    return sides, how


def _distance_to_foot(trial: GaitTrial, k: int, heel: str, toe: str) -> float:
    plate = trial.plates[k]
    fn = plate.force_N @ plate.normal
    loaded = np.abs(fn) > 50.0
    if not loaded.any():
        return math.nan
    t = trial.analog_time_s[loaded]
    tm = trial.marker_time_s
    with np.errstate(divide="ignore", invalid="ignore"):
        cop = plate.centre_m + np.cross(plate.normal, plate.moment_centre_Nm[loaded]) / fn[loaded, None]

    def marker(label):
        values = trial.markers[label]
        return np.column_stack([np.interp(t, tm, values[:, j]) for j in range(3)])
    a, b = marker(heel), marker(toe)
    n = plate.normal
    flat = lambda v: v - np.outer(v @ n, n)        # noqa: E731  (horizontal part)
    a, b, p = flat(a), flat(b), flat(cop)
    ab = b - a
    u = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    d = np.linalg.norm(p - (a + u[:, None] * ab), axis=1)
    return float(np.nanmedian(d)) if np.isfinite(d).any() else math.nan


def write_grf_mot(path, time_s, force_N, point_m, torque_Nm=None, *, prefix: str = "",
                  title: str | None = None) -> Path:
    """A ``_grf.mot`` in OpenSim's layout holding one force set; returns the path.

    ``force_N`` (n, 3) is the force on the foot, ``point_m`` (n, 3) its point of application
    and ``torque_Nm`` (n, 3) the free torque (default none), all in the ground frame (x
    forward, y up, z right); the columns are ``<prefix>ground_force_v*``, ``..._p*`` and
    ``<prefix>ground_torque_*``. ``title`` is the file's first line (default its name).
    """
    path = Path(path)
    time_s = np.asarray(time_s, dtype=float)
    force, point = np.asarray(force_N, dtype=float), np.asarray(point_m, dtype=float)
    torque = np.zeros_like(force) if torque_Nm is None else np.asarray(torque_Nm, dtype=float)
    for name, a in (("force_N", force), ("point_m", point), ("torque_Nm", torque)):
        if a.shape != (len(time_s), 3):
            raise ValueError(f"{name}: shape {a.shape}, expected ({len(time_s)}, 3)")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name}: values must be finite (write 0 where the foot is off the ground)")
    columns = (["time"] + [f"{prefix}ground_force_v{a}" for a in "xyz"] + [f"{prefix}ground_force_p{a}" for a in "xyz"]
               + [f"{prefix}ground_torque_{a}" for a in "xyz"])
    rows = np.column_stack([time_s, force, point, torque])
    lines = [title or path.name, "version=1", f"nRows={len(rows)}", f"nColumns={len(columns)}", "inDegrees=yes",
             "endheader", "\t".join(columns)]
    lines += ["\t".join(repr(float(v) + 0.0) for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


_BODY_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")


def check_body_name(body) -> str:
    """An OpenSim body name for an ExternalLoads file: a letter, then letters, digits or '_'."""
    if not isinstance(body, str) or not _BODY_NAME.match(body):
        raise ValueError(f"body = {body!r}: expected an OpenSim body name (a letter, then letters, digits or "
                         "'_'), e.g. calcn_r or calcn_l")
    return body


def write_external_loads(path, datafile: str, *, body: str = "calcn_r", prefix: str = "") -> Path:
    """An ExternalLoads ``.xml`` that applies the force set ``prefix`` of ``datafile`` to ``body``."""
    body = check_body_name(body)
    path = Path(path)
    path.write_text(f"""<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
\t<ExternalLoads name="footenv">
\t\t<objects>
\t\t\t<ExternalForce name="prosthetic_foot">
\t\t\t\t<applied_to_body>{body}</applied_to_body>
\t\t\t\t<force_expressed_in_body>ground</force_expressed_in_body>
\t\t\t\t<point_expressed_in_body>ground</point_expressed_in_body>
\t\t\t\t<force_identifier>{prefix}ground_force_v</force_identifier>
\t\t\t\t<point_identifier>{prefix}ground_force_p</point_identifier>
\t\t\t\t<torque_identifier>{prefix}ground_torque_</torque_identifier>
\t\t\t</ExternalForce>
\t\t</objects>
\t\t<groups />
\t\t<datafile>{datafile}</datafile>
\t</ExternalLoads>
</OpenSimDocument>
""", encoding="utf-8")
    return path
