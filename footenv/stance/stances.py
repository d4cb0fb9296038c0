"""Stance-phase input data: pylon angle, ground reaction forces and COP over time.

A stance file is a CSV with one header row and one row per sample. Lines that
start with ``#`` are comments (allowed anywhere); a comment containing the word
"synthetic" marks the data as synthetic. Columns, any order, all required:

====================  ===================================================
``time_s``            time [s], strictly increasing, first value >= 0; the
                      series is shifted so that it starts at 0
``pylon_angle_rad``   pylon tilt from vertical [rad], counter-clockwise
                      positive (x forward, y up): positive = foot ahead
``grf_vertical_bw``   vertical ground reaction force [fraction of body weight]
``grf_ap_bw``         antero-posterior GRF [fraction of body weight],
                      positive forward (propulsive), negative braking
``cop_percent_foot``  centre of pressure [% of foot length], 0 = heel end,
                      100 = toe end
====================  ===================================================

The package ships a SYNTHETIC reference stance (``data/stance_reference.csv``)
made by :func:`synthetic_reference_stance`; the measured curves behind the
published description are not available. Load it with ``load_stance()``.
"""

from __future__ import annotations

import math
import numbers
import re
import sys
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from ..common.plausibility import check_stance
from ..common.validation import input_file, read_text_file

MIN_SAMPLES = 10
REFERENCE_RESOURCE = "data/stance_reference.csv"
_REFERENCE_LABEL = "footenv/data/stance_reference.csv"
_SYNTHETIC_WORD = re.compile(r"\bsynthetic\b", re.IGNORECASE)
BODY_WEIGHT_KEY = "body_weight_N"
HEADER_BODY_WEIGHT_RANGE_N = (100.0, 3000.0)   # a subject's weight; below it is likely a mass in kg
_BODY_WEIGHT_LINE = re.compile(r"^body_weight_N:\s*(?P<value>\S+)\s*(?:\((?P<source>.*)\))?\s*$")


@dataclass(frozen=True)
class _Column:
    """One CSV column: header name, StanceData field, unit scale, allowed range."""

    name: str
    field: str
    csv_per_field: float  # CSV value = field value * csv_per_field
    lower: float
    upper: float
    unit_hint: str


COLUMNS = (
    _Column("time_s", "time_s", 1.0, -math.inf, math.inf, "seconds"),
    _Column("pylon_angle_rad", "pylon_angle_rad", 1.0, -math.pi / 2, math.pi / 2,
            "radians, not degrees"),
    _Column("grf_vertical_bw", "grf_vertical_bw", 1.0, 0.0, 5.0,
            "fraction of body weight, not newtons"),
    _Column("grf_ap_bw", "grf_ap_bw", 1.0, -2.0, 2.0, "fraction of body weight, not newtons"),
    _Column("cop_percent_foot", "cop_fraction", 100.0, 0.0, 100.0,
            "percent of foot length, heel end 0, toe end 100"),
)
COLUMN_NAMES = tuple(column.name for column in COLUMNS)
_CHANNEL_FIELDS = tuple(column.field for column in COLUMNS)


def validate_body_weight(body_weight_N) -> float:
    """Return ``body_weight_N`` as a float; it must be a positive finite force [N]."""
    message = f"body_weight_N must be a positive finite number of newtons, got {body_weight_N!r}"
    if isinstance(body_weight_N, (bool, str, bytes)):
        raise ValueError(message)
    try:
        value = float(body_weight_N)
    except (TypeError, ValueError) as exc:
        raise ValueError(message) from exc
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(message)
    return value


def _first_out_of_range(values: np.ndarray, lower: float, upper: float) -> int | None:
    """Index of the first value outside [lower, upper], or None."""
    bad = np.flatnonzero((values < lower) | (values > upper))
    return int(bad[0]) if bad.size else None


def _first_not_increasing(values: np.ndarray) -> int | None:
    """Index of the first value not greater than its predecessor, or None."""
    bad = np.flatnonzero(np.diff(values) <= 0.0)
    return int(bad[0]) + 1 if bad.size else None


@dataclass(frozen=True, eq=False)
class StanceData:
    """One stance phase sampled over time; arrays are read-only float copies.

    ``time_s`` [s] starts at 0 and is strictly increasing; ``pylon_angle_rad``
    [rad] is counter-clockwise positive (foot ahead); GRFs are fractions of body
    weight (``grf_ap_bw`` positive forward); ``cop_fraction`` is the COP position
    along the foot, 0 = heel end, 1 = toe end. ``synthetic`` marks data that was
    not measured; ``source`` says where it came from.
    """

    time_s: np.ndarray
    pylon_angle_rad: np.ndarray
    grf_vertical_bw: np.ndarray
    grf_ap_bw: np.ndarray
    cop_fraction: np.ndarray
    synthetic: bool = False
    source: str = ""
    body_weight_N: float | None = None     # the subject's, where the data carry it (header line)
    body_weight_source: str = ""

    def __post_init__(self):
        for field in _CHANNEL_FIELDS:
            object.__setattr__(self, field, self._checked_channel(field))
        lengths = {field: getattr(self, field).size for field in _CHANNEL_FIELDS}
        if len(set(lengths.values())) != 1:
            raise ValueError(f"StanceData channels must have the same length, got {lengths}")
        if self.time_s.size < MIN_SAMPLES:
            raise ValueError(
                f"StanceData needs at least {MIN_SAMPLES} samples, got {self.time_s.size}"
            )
        if self.time_s[0] != 0.0:
            raise ValueError(
                f"StanceData.time_s must start at 0 s, got {float(self.time_s[0])!r} "
                "(subtract the first time from the series)"
            )
        index = _first_not_increasing(self.time_s)
        if index is not None:
            raise ValueError(
                f"StanceData.time_s must be strictly increasing; time_s[{index}] = "
                f"{float(self.time_s[index])!r} follows {float(self.time_s[index - 1])!r}"
            )
        object.__setattr__(self, "synthetic", bool(self.synthetic))
        object.__setattr__(self, "source", str(self.source))
        if self.body_weight_N is not None:
            object.__setattr__(self, "body_weight_N", validate_body_weight(self.body_weight_N))
        object.__setattr__(self, "body_weight_source", str(self.body_weight_source))

    def _checked_channel(self, field: str) -> np.ndarray:
        """Read-only 1-D finite float copy of one channel, inside its allowed range."""
        try:
            array = np.array(getattr(self, field), dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"StanceData.{field} must be a numeric 1-D array") from exc
        if array.ndim != 1:
            raise ValueError(f"StanceData.{field} must be 1-D, got shape {array.shape}")
        bad = np.flatnonzero(~np.isfinite(array))
        if bad.size:
            raise ValueError(
                f"StanceData.{field}[{bad[0]}] is {float(array[bad[0]])!r}; values must be finite"
            )
        column = next(c for c in COLUMNS if c.field == field)
        lower = column.lower / column.csv_per_field
        upper = column.upper / column.csv_per_field
        index = _first_out_of_range(array, lower, upper)
        if index is not None:
            raise ValueError(
                f"StanceData.{field}[{index}] = {float(array[index])!r} is outside the allowed "
                f"range {lower:g}..{upper:g}"
            )
        array.setflags(write=False)
        return array

    @property
    def duration_s(self) -> float:
        """Stance duration [s] (time of the last sample)."""
        return float(self.time_s[-1])

    def grf_vertical_N(self, body_weight_N) -> np.ndarray:
        """Vertical GRF [N] for a subject of the given body weight [N]."""
        return validate_body_weight(body_weight_N) * self.grf_vertical_bw

    def grf_ap_N(self, body_weight_N) -> np.ndarray:
        """Antero-posterior GRF [N] (positive forward) for the given body weight [N]."""
        return validate_body_weight(body_weight_N) * self.grf_ap_bw

    def interpolate(self, t_s) -> dict:
        """Every channel linearly interpolated at time ``t_s`` [s] in [0, duration_s]."""
        try:
            t = float(t_s)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"t_s must be a number of seconds, got {t_s!r}") from exc
        if not (0.0 <= t <= self.duration_s):
            raise ValueError(
                f"t_s = {t!r} s is outside the stance; allowed 0..{self.duration_s!r} s"
            )
        values = {"time_s": t}
        for field in _CHANNEL_FIELDS[1:]:
            values[field] = float(np.interp(t, self.time_s, getattr(self, field)))
        return values

    def to_dict(self) -> dict:
        """Plain-JSON form: every channel as a list, plus ``synthetic`` and ``source``."""
        data = {field: getattr(self, field).tolist() for field in _CHANNEL_FIELDS}
        data["synthetic"] = self.synthetic
        data["source"] = self.source
        if self.body_weight_N is not None:
            data["body_weight_N"] = self.body_weight_N
            data["body_weight_source"] = self.body_weight_source
        return data


# --------------------------------------------------------------------------- synthetic


def _smoothstep(x: np.ndarray) -> np.ndarray:
    """0 for x <= 0, 1 for x >= 1, C1-smooth cubic in between."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _gaussian(s: np.ndarray, centre: float, width: float) -> np.ndarray:
    return np.exp(-0.5 * ((s - centre) / width) ** 2)


def _synthetic_vertical_bw(s: np.ndarray) -> np.ndarray:
    """vGRF: end value 0.026 BW, rounded plateau ~0.85 BW (no central dip), bump at 55 %."""
    end_bw = 0.026  # 20.4 N for 80 kg: just above a 20 N stance threshold
    plateau_bw = 0.81 + 0.04 * np.sin(np.pi * s)
    load = _smoothstep(s / 0.22) * _smoothstep((1.0 - s) / 0.22)
    snap_bump_bw = 0.05 * _gaussian(s, 0.55, 0.03)  # heel-to-keel "snap"
    return end_bw + (plateau_bw - end_bw) * load + snap_bump_bw


def _synthetic_ap_bw(s: np.ndarray) -> np.ndarray:
    """AP GRF: braking -0.10 BW at 20 %, small bump at 50 %, propulsion +0.12 BW at 85 %."""
    shape = (
        -0.10 * _gaussian(s, 0.20, 0.07)
        + 0.03 * _gaussian(s, 0.50, 0.025)
        + 0.12 * _gaussian(s, 0.85, 0.05)
    )
    return shape * _smoothstep(s / 0.06) * _smoothstep((1.0 - s) / 0.06)


def _synthetic_cop_percent(s: np.ndarray) -> np.ndarray:
    """COP: slow heel drift 12 -> 21 %, heel-to-forefoot transfer over 50-80 %, ends at 86 %."""
    return 12.0 + 18.0 * s + 56.0 * _smoothstep((s - 0.5) / 0.3)


def _synthetic_pylon_angle_rad(s: np.ndarray) -> np.ndarray:
    """Pylon angle +0.35 -> -0.35 rad: half linear, half raised cosine (strictly decreasing)."""
    heel_strike_rad, toe_off_rad = 0.35, -0.35
    progress = 0.5 * s + 0.25 * (1.0 - np.cos(np.pi * s))
    return heel_strike_rad + (toe_off_rad - heel_strike_rad) * progress


def synthetic_reference_stance(n: int = 100, duration_s: float = 1.23) -> StanceData:
    """Deterministic synthetic stance with the published features of the gait data.

    Not measured data. With s = t / duration (fraction of stance), closed-form
    curves (see the ``_synthetic_*`` helpers) give: vGRF rising from 0.026 BW to
    a rounded plateau (~0.81-0.85 BW) with no central dip and a small bump at
    s = 0.55 (peak ~0.90 BW, below 1 BW); AP GRF with a braking minimum of
    -0.10 BW near s = 0.20, a small anomalous bump (+0.03 BW) at s = 0.50 and a
    propulsive maximum of +0.12 BW near s = 0.85, exactly 0 at both ends; COP
    non-decreasing from 12 % (heel) to 86 % (forefoot), 21 % at s = 0.5 and
    82 % at s = 0.8; pylon angle strictly decreasing from +0.35 to -0.35 rad.
    ``n`` samples equally spaced over [0, duration_s].
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < MIN_SAMPLES:
        raise ValueError(f"n must be an integer >= {MIN_SAMPLES}, got {n!r}")
    if not (isinstance(duration_s, (int, float)) and math.isfinite(duration_s) and duration_s > 0):
        raise ValueError(
            f"duration_s must be a positive finite number of seconds, got {duration_s!r}"
        )
    s = np.linspace(0.0, 1.0, int(n))
    return StanceData(
        time_s=s * float(duration_s),
        pylon_angle_rad=_synthetic_pylon_angle_rad(s),
        grf_vertical_bw=_synthetic_vertical_bw(s),
        grf_ap_bw=_synthetic_ap_bw(s),
        cop_fraction=_synthetic_cop_percent(s) / 100.0,
        synthetic=True,
        source="footenv.stance.synthetic_reference_stance",
    )


def synthetic_brisk_stance(n: int = 100, duration_s: float = 0.75) -> StanceData:
    """A second deterministic SYNTHETIC stance, faster and sharper than the reference.

    Not measured data: a brisk walk with the classic double-hump vGRF (peaks of
    1.15 BW near 25 % and 1.10 BW near 75 % of stance, a 0.75 BW valley), AP GRF
    of -0.18 BW braking near 18 % and +0.20 BW propulsion near 82 %, the COP
    moving from 8 % to 92 % of the foot, and the pylon turning from +0.42 to
    -0.42 rad over ``duration_s`` (default 0.75 s). Used to check that the
    fidelity presets hold on a stance they were not chosen on.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < MIN_SAMPLES:
        raise ValueError(f"n must be an integer >= {MIN_SAMPLES}, got {n!r}")
    if not (isinstance(duration_s, (int, float)) and math.isfinite(duration_s) and duration_s > 0):
        raise ValueError(f"duration_s must be a positive finite number of seconds, got {duration_s!r}")
    s = np.linspace(0.0, 1.0, int(n))
    end_bw = 0.026
    envelope = _smoothstep(s / 0.12) * _smoothstep((1.0 - s) / 0.12)
    humps = 0.75 + 0.40 * _gaussian(s, 0.25, 0.09) + 0.35 * _gaussian(s, 0.75, 0.09)
    vertical = end_bw + (humps - end_bw) * envelope
    ap = (-0.18 * _gaussian(s, 0.18, 0.07) + 0.20 * _gaussian(s, 0.82, 0.06)) \
        * _smoothstep(s / 0.05) * _smoothstep((1.0 - s) / 0.05)
    cop = 8.0 + 10.0 * s + 74.0 * _smoothstep((s - 0.35) / 0.45)
    progress = 0.5 * s + 0.25 * (1.0 - np.cos(np.pi * s))
    angle = 0.42 - 0.84 * progress
    return StanceData(time_s=s * float(duration_s), pylon_angle_rad=angle, grf_vertical_bw=vertical,
                      grf_ap_bw=ap, cop_fraction=cop / 100.0, synthetic=True,
                      source="footenv.stance.synthetic_brisk_stance")


def synthetic_running_stance(n: int = 60, duration_s: float = 0.23, peak_bw: float = 2.5) -> StanceData:
    """A deterministic SYNTHETIC running stance (rear-foot strike), for loads far above walking.

    Not measured data: a single active peak of ``peak_bw`` (default 2.5 BW, at most 5) near 50 %
    of a ``duration_s`` (default 0.23 s, 0.05-1 s) stance, an impact peak of 0.58 ``peak_bw``
    (1.44 BW by default) near 13 %, the load passing 1 BW 21 ms after contact, AP GRF of
    -0.3 BW braking near 25 % and +0.3 BW propulsion near 75 %, the COP moving from 10 % to
    95 % of the foot, and the pylon turning at a constant rate from +0.25 to -0.6 rad. The
    project has no measured running stance; this one checks that the foot carries running
    loads (BENCHMARKS.md, "The realistic foot").
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < MIN_SAMPLES:
        raise ValueError(f"n must be an integer >= {MIN_SAMPLES}, got {n!r}")
    for name, value, unit in (("duration_s", duration_s, " of seconds"), ("peak_bw", peak_bw, " of body weights")):
        if not (isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a positive finite number{unit}, got {value!r}")
    if not 0.05 <= duration_s <= 1.0:
        raise ValueError(f"duration_s = {duration_s!r}: expected 0.05-1 s (a running stance lasts about 0.15-0.3 s)")
    if peak_bw > 5.0:
        raise ValueError(f"peak_bw = {peak_bw!r}: at most 5 body weights (sprinting peaks near 3-4)")
    s = np.linspace(0.0, 1.0, int(n))
    envelope = _smoothstep(s / 0.08) * _smoothstep((1.0 - s) / 0.1)
    peak = float(peak_bw)
    vertical = 0.03 + (peak * np.sin(np.pi * s) ** 1.5 + 0.32 * peak * _gaussian(s, 0.12, 0.04)) * envelope
    ap = (-0.3 * _gaussian(s, 0.25, 0.1) + 0.3 * _gaussian(s, 0.75, 0.1)) * envelope
    cop = 10.0 + 85.0 * _smoothstep((s - 0.1) / 0.7)
    angle = 0.25 - 0.85 * s
    return StanceData(time_s=s * float(duration_s), pylon_angle_rad=angle, grf_vertical_bw=vertical,
                      grf_ap_bw=ap, cop_fraction=cop / 100.0, synthetic=True,
                      source="footenv.stance.synthetic_running_stance")


REFERENCE_COMMENTS = (
    "SYNTHETIC reference stance phase - NOT measured data.",
    "Generated by footenv.stance.synthetic_reference_stance(n=100, duration_s=1.23);",
    "built to have the published features of a Vari-Flex stance (1.23 s, vGRF below 1 BW",
    "with no central dip and a small peak near 55 %, AP GRF peaks near 20 % and 85 % and a",
    "small one near 50 %, COP under the heel to 50 % and under the forefoot after 80 %,",
    "pylon angle from foot-ahead to foot-behind).",
    "Units: s, rad (counter-clockwise positive = foot ahead), fraction of body weight,",
    "percent of foot length (0 = heel end, 100 = toe end).",
)


# --------------------------------------------------------------------------- CSV I/O


def stance_to_csv_text(stance: StanceData, comments=()) -> str:
    """CSV text for ``stance`` with full float precision; ``comments`` become ``#`` lines.

    A synthetic stance without a comment mentioning "synthetic" gets one, so the
    flag survives a write/read round trip.
    """
    comments = [str(line) for line in comments]
    if stance.synthetic and not any(_SYNTHETIC_WORD.search(line) for line in comments):
        comments.append("synthetic data")
    if stance.body_weight_N is not None and not any(_BODY_WEIGHT_LINE.match(line) for line in comments):
        comments.append(f"{BODY_WEIGHT_KEY}: {stance.body_weight_N!r}"
                        + (f" ({stance.body_weight_source})" if stance.body_weight_source else ""))
    lines = [f"# {line}" for line in comments]
    lines.append(",".join(COLUMN_NAMES))
    channels = [getattr(stance, c.field) * c.csv_per_field for c in COLUMNS]
    for row in zip(*channels):
        # "+ 0.0" turns a negative zero into 0.0 so files never show "-0.0".
        lines.append(",".join(repr(float(value) + 0.0) for value in row))
    return "\n".join(lines) + "\n"


def save_stance(stance: StanceData, path, comments=()) -> Path:
    """Write ``stance`` to ``path`` as a stance CSV (see module docstring); return the path."""
    path = Path(path)
    path.write_text(stance_to_csv_text(stance, comments), encoding="utf-8")
    return path


def write_reference_stance(path) -> Path:
    """Write the synthetic reference stance, exactly as shipped in the package, to ``path``."""
    return save_stance(synthetic_reference_stance(), path, REFERENCE_COMMENTS)


def _parse_header(line: str, where: str) -> list[str]:
    """Column names of the header row; every required name once, nothing else."""
    names = [name.strip() for name in line.split(",")]
    unknown = [name for name in names if name not in COLUMN_NAMES]
    if unknown:
        raise ValueError(
            f"{where}: unknown column(s) {unknown}; allowed columns are {list(COLUMN_NAMES)}"
        )
    duplicated = sorted({name for name in names if names.count(name) > 1})
    if duplicated:
        raise ValueError(f"{where}: column(s) {duplicated} appear more than once")
    missing = [name for name in COLUMN_NAMES if name not in names]
    if missing:
        raise ValueError(
            f"{where}: missing column(s) {missing}; required columns are {list(COLUMN_NAMES)}"
        )
    return names


def _parse_value(text: str, where: str, column: str, row: int) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValueError(
            f"{where}: column '{column}', row {row}: {text.strip()!r} is not a number"
        ) from None
    if not math.isfinite(value):
        raise ValueError(
            f"{where}: column '{column}', row {row}: value {text.strip()!r} is not finite"
        )
    return value


def _split_lines(text: str) -> tuple[list[str], list[str]]:
    """Separate comment lines (without '#') from content lines (blank lines dropped)."""
    comments, content = [], []
    for line in text.splitlines():
        stripped = line.strip()
        if stripped.startswith("#"):
            comments.append(stripped[1:].strip())
        elif stripped:
            content.append(stripped)
    return comments, content


def _parse_rows(rows: list[str], names: list[str], where: str) -> dict[str, np.ndarray]:
    """Numeric columns from the data rows (row numbers in messages are 1-based)."""
    values = {name: [] for name in names}
    for row_number, line in enumerate(rows, start=1):
        fields = line.split(",")
        if len(fields) != len(names):
            raise ValueError(
                f"{where}: row {row_number} has {len(fields)} values, expected {len(names)} "
                f"(one per column {names})"
            )
        for name, text in zip(names, fields):
            values[name].append(_parse_value(text, where, name, row_number))
    return {name: np.array(column, dtype=float) for name, column in values.items()}


def _check_columns(columns: dict[str, np.ndarray], where: str) -> None:
    """Sample count, allowed ranges and time ordering, naming column and row."""
    n = columns["time_s"].size
    if n < MIN_SAMPLES:
        raise ValueError(
            f"{where}: {n} data rows; at least {MIN_SAMPLES} samples are required"
        )
    for column in COLUMNS:
        values = columns[column.name]
        index = _first_out_of_range(values, column.lower, column.upper)
        if index is not None:
            raise ValueError(
                f"{where}: column '{column.name}', row {index + 1}: value "
                f"{float(values[index])!r} is outside the allowed range "
                f"{column.lower:g}..{column.upper:g} ({column.unit_hint})"
            )
    time = columns["time_s"]
    if time[0] < 0.0:
        raise ValueError(
            f"{where}: column 'time_s', row 1: first time {float(time[0])!r} s must be >= 0"
        )
    index = _first_not_increasing(time)
    if index is not None:
        raise ValueError(
            f"{where}: column 'time_s', row {index + 1}: {float(time[index])!r} s is not "
            f"greater than {float(time[index - 1])!r} s in row {index}; "
            "time must be strictly increasing"
        )


def _stance_from_text(text: str, where: str, source: str) -> StanceData:
    comments, content = _split_lines(text)
    if not content:
        raise ValueError(f"{where}: no header row; expected columns {list(COLUMN_NAMES)}")
    names = _parse_header(content[0], where)
    columns = _parse_rows(content[1:], names, where)
    _check_columns(columns, where)
    fields = {c.field: columns[c.name] / c.csv_per_field for c in COLUMNS}
    fields["time_s"] = columns["time_s"] - columns["time_s"][0]
    weight, weight_source = _body_weight_comment(comments, where)
    return StanceData(
        **fields,
        synthetic=any(_SYNTHETIC_WORD.search(line) for line in comments),
        source=source, body_weight_N=weight, body_weight_source=weight_source,
    )


def _body_weight_comment(comments: list[str], where: str) -> tuple[float | None, str]:
    """The ``# body_weight_N: W (source)`` header line, if the file has one."""
    found = [m for m in (_BODY_WEIGHT_LINE.match(line) for line in comments) if m]
    if not found:
        return None, ""
    if len(found) > 1:
        raise ValueError(f"{where}: {len(found)} '{BODY_WEIGHT_KEY}:' header lines; one is allowed")
    try:
        number = float(found[0]["value"])
    except ValueError:
        raise ValueError(f"{where}: header '{BODY_WEIGHT_KEY}: {found[0]['value']}': not a number; expected "
                         f"the body weight in newtons, e.g. '# {BODY_WEIGHT_KEY}: 784.8'") from None
    try:
        weight = validate_body_weight(number)
    except ValueError as exc:
        raise ValueError(f"{where}: header '{BODY_WEIGHT_KEY}: {found[0]['value']}': {exc}") from None
    low, high = HEADER_BODY_WEIGHT_RANGE_N
    if not low <= weight <= high:
        raise ValueError(f"{where}: header '{BODY_WEIGHT_KEY}: {found[0]['value']}': expected {low:g}..{high:g} "
                         "N (newtons, not kilograms)")
    return weight, (found[0]["source"] or "").strip() or f"the header of {where}"


def stance_files(paths) -> list[Path]:
    """The stance CSVs named by ``paths`` (files, or folders whose ``*.csv`` are taken in name
    order), each once, in the order given. A folder without a CSV, or a path that does not
    exist, is refused naming it."""
    if isinstance(paths, (str, Path)):
        paths = [paths]
    out: list[Path] = []
    for raw in paths:
        path = Path(raw)
        if path.is_dir():
            found = sorted(p for p in path.glob("*.csv") if p.is_file())
            if not found:
                raise ValueError(f"{path}: a folder with no stance CSV (*.csv) in it")
            out += found
        elif path.is_file():
            out.append(path)
        elif path.exists():
            raise ValueError(f"{path}: not a stance file or a folder of them")
        else:
            raise FileNotFoundError(f"{path}: no such file or folder")
    unique = []
    for p in out:
        if p.resolve() not in {q.resolve() for q in unique}:
            unique.append(p)
    return unique


def load_stance(path=None) -> StanceData:
    """Load a stance CSV (module docstring gives the format); None = shipped reference.

    The shipped reference is synthetic. Time is shifted so the first sample is at
    0 s. Raises ValueError naming the file, column and 1-based data row for bad
    content; FileNotFoundError if ``path`` does not exist.
    """
    if path is None:
        text = resources.files("footenv").joinpath(REFERENCE_RESOURCE).read_text(encoding="utf-8")
        return _stance_from_text(text, _REFERENCE_LABEL, f"{_REFERENCE_LABEL} (embedded reference)")
    path = Path(path)
    if path.exists():
        input_file("stance file", path)     # a folder or a FIFO (whose read would block) named as such
    text = read_text_file("a stance CSV (" + ",".join(COLUMN_NAMES) + ")", path)
    stance = _stance_from_text(text, str(path), str(path))
    check_stance(stance, str(path))   # unit mistakes (COP fraction, milliseconds) that pass the format
    return stance


if __name__ == "__main__":  # python -m footenv.stance OUT.csv : regenerate the reference file
    if len(sys.argv) != 2:
        raise SystemExit("usage: python -m footenv.stance OUTPUT.csv")
    print(write_reference_stance(sys.argv[1]))
