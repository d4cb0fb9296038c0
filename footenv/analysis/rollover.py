"""Roll-over shape (ROS): COP in a shank-based frame, and a Pratt circle fit.

Conventions (SI units throughout):

* Lab frame: x forward (direction of walking), y up, metres. The ground is
  any horizontal line; nothing here assumes y = 0 on the ground.
* Pylon angle ``theta`` [rad]: rotation of the pylon (shank) axis away from the
  vertical, counter-clockwise positive when viewed with x to the right and y up.
  A positive angle puts the knee behind the ankle, i.e. the foot ahead of the
  body (heel strike); a negative angle puts the foot behind (toe-off).
* Shank frame: origin at the ankle, y_s along the pylon axis pointing up
  (towards the knee), x_s perpendicular to it pointing forward. With
  ``theta = 0`` the shank frame is the lab frame translated to the ankle.

The roll-over shape is the path of the centre of pressure expressed in the
shank frame (Hansen et al.); a circle fitted to it gives the ROS radius.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_MIN_CIRCLE_POINTS = 3
# Relative size of the smallest to the largest principal spread of the data
# below which the points are treated as lying on a straight line.
_COLLINEAR_TOLERANCE = 1e-10
# Spread of the data, relative to the coordinate magnitude, below which all
# points are treated as one point.
_COINCIDENT_TOLERANCE = 1e-12
_NEWTON_MAX_ITERATIONS = 50
_NEWTON_RELATIVE_TOLERANCE = 1e-14


@dataclass(frozen=True)
class CircleFit:
    """Result of a circle fit; all lengths in metres.

    ``rms_residual_m`` is the root-mean-square of the geometric residuals
    (distance of each point to the centre, minus the radius).
    """

    center_x_m: float
    center_y_m: float
    radius_m: float
    rms_residual_m: float

    def to_dict(self) -> dict:
        """Plain-JSON form: ``{"radius_m", "center_m": [x, y], "rms_residual_m"}``."""
        return {
            "radius_m": float(self.radius_m),
            "center_m": [float(self.center_x_m), float(self.center_y_m)],
            "rms_residual_m": float(self.rms_residual_m),
        }


def _as_finite_1d(name: str, values) -> np.ndarray:
    """Convert ``values`` to a float array of at most one dimension, all finite."""
    try:
        array = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric (got {values!r})") from exc
    if array.ndim > 1:
        raise ValueError(f"{name} must be a scalar or a 1-D array, got shape {array.shape}")
    bad = np.flatnonzero(~np.isfinite(np.atleast_1d(array)))
    if bad.size:
        index = int(bad[0])
        raise ValueError(
            f"{name} must be finite; index {index} is {float(np.atleast_1d(array)[index])!r}"
        )
    return array


def _broadcast_samples(named_values: dict[str, object]) -> list[np.ndarray]:
    """Validate each input and broadcast scalars to the common sample count."""
    arrays = {name: _as_finite_1d(name, value) for name, value in named_values.items()}
    lengths = {name: a.size for name, a in arrays.items() if a.ndim == 1}
    distinct = set(lengths.values())
    if len(distinct) > 1:
        listing = ", ".join(f"{name}={n}" for name, n in lengths.items())
        raise ValueError(
            f"inputs must have the same length (scalars are allowed for any of them); got {listing}"
        )
    n = distinct.pop() if distinct else 1
    return [np.broadcast_to(a, (n,)).astype(float) for a in arrays.values()]


def hansen_transform(cop_x_m, cop_y_m, ankle_x_m, ankle_y_m, pylon_angle_rad):
    """Express the centre of pressure in the shank-based frame (Hansen et al.).

    Arguments are samples over stance (1-D arrays of equal length; any of them may
    be a scalar, e.g. a fixed ankle). Lab frame x forward, y up [m]; pylon angle
    counter-clockwise positive from vertical, positive = foot ahead [rad].

    Returns ``(ros_x_m, ros_y_m)``: the COP relative to the ankle, rotated by
    ``-theta`` so the pylon axis becomes the y axis::

        ros_x =  cos(theta)*(COPx - ANKLEx) + sin(theta)*(COPy - ANKLEy)
        ros_y = -sin(theta)*(COPx - ANKLEx) + cos(theta)*(COPy - ANKLEy)

    ros_x is positive in front of the pylon axis; ros_y is negative below the
    ankle. The points keep their distance to the ankle, so the shape of the
    path (e.g. a circle radius) is unchanged.

    Relation to the published formula: ``d = |COP - ANKLE|``,
    ``beta = pi/2 - theta_H - alpha_H``, ``ROSx = d cos(beta)``,
    ``ROSy = -d sin(beta)`` gives exactly this result when written with Hansen's
    own definitions: ``alpha_H = atan2(COPx - ANKLEx, ANKLEy - COPy)`` (angle of
    ANKLE->COP from the downward vertical, positive forward) and
    ``theta_H = -theta`` (Hansen's shank angle is positive when the knee is
    ahead of the ankle, the opposite of the convention here). Taking the
    formula literally with ``alpha = atan((COPx - ANKLEx)/(COPy - ANKLEy))``
    (denominator negative, so ``alpha = -alpha_H``) and ``theta`` in the
    convention here yields ``beta' = pi - beta``, i.e. the mirror image
    ``(-ros_x, ros_y)``: same radius, but with heel points at positive x.
    The rotation form used here also has no division, so it stays valid
    when the COP is level with the ankle.
    """
    cop_x, cop_y, ankle_x, ankle_y, theta = _broadcast_samples(
        {
            "cop_x_m": cop_x_m,
            "cop_y_m": cop_y_m,
            "ankle_x_m": ankle_x_m,
            "ankle_y_m": ankle_y_m,
            "pylon_angle_rad": pylon_angle_rad,
        }
    )
    dx = cop_x - ankle_x
    dy = cop_y - ankle_y
    cos_t, sin_t = np.cos(theta), np.sin(theta)
    ros_x = cos_t * dx + sin_t * dy
    ros_y = -sin_t * dx + cos_t * dy
    return ros_x, ros_y


def _check_circle_points(x, y) -> tuple[np.ndarray, np.ndarray]:
    """Validate fit input: equal-length 1-D finite arrays, >= 3 points, not collinear."""
    xs = _as_finite_1d("x", x)
    ys = _as_finite_1d("y", y)
    if xs.ndim != 1 or ys.ndim != 1:
        raise ValueError("x and y must be 1-D arrays of point coordinates")
    if xs.size != ys.size:
        raise ValueError(f"x and y must have the same length, got {xs.size} and {ys.size}")
    if xs.size < _MIN_CIRCLE_POINTS:
        raise ValueError(
            f"a circle fit needs at least {_MIN_CIRCLE_POINTS} points, got {xs.size}"
        )
    centred = np.column_stack([xs - xs.mean(), ys - ys.mean()])
    spread = np.linalg.svd(centred, compute_uv=False)
    magnitude = max(np.max(np.abs(xs)), np.max(np.abs(ys)))
    if spread[0] <= _COINCIDENT_TOLERANCE * magnitude:
        raise ValueError("all points coincide; a circle fit needs distinct points")
    if spread[1] <= _COLLINEAR_TOLERANCE * spread[0]:
        raise ValueError("points are collinear (no finite circle fits them)")
    return xs, ys


def _pratt_root(mxx, myy, mxy, mxz, myz, mzz) -> float:
    """Smallest non-negative root of Pratt's characteristic polynomial (Newton from 0)."""
    mz = mxx + myy
    cov_xy = mxx * myy - mxy * mxy
    a2 = 4.0 * cov_xy - 3.0 * mz * mz - mzz
    a1 = mzz * mz + 4.0 * cov_xy * mz - mxz * mxz - myz * myz - mz**3
    a0 = (
        mxz * mxz * myy
        + myz * myz * mxx
        - mzz * cov_xy
        - 2.0 * mxz * myz * mxy
        + mz * mz * cov_xy
    )

    def poly(eta: float) -> float:
        return a0 + eta * (a1 + eta * (a2 + 4.0 * eta * eta))

    def slope(eta: float) -> float:
        return a1 + eta * (2.0 * a2 + 16.0 * eta * eta)

    eta, value = 0.0, poly(0.0)
    for _ in range(_NEWTON_MAX_ITERATIONS):
        derivative = slope(eta)
        if value == 0.0 or derivative == 0.0:
            break
        eta_new = eta - value / derivative
        value_new = poly(eta_new)
        # Newton from 0 decreases |P| monotonically towards the wanted root;
        # stop (keeping the last good iterate) if that ever fails.
        if not np.isfinite(value_new) or abs(value_new) > abs(value):
            break
        converged = abs(eta_new - eta) <= _NEWTON_RELATIVE_TOLERANCE * abs(eta_new)
        eta, value = eta_new, value_new
        if converged:
            break
    return max(eta, 0.0)


def pratt_circle_fit(x, y) -> CircleFit:
    """Fit a circle to points ``(x, y)`` [m] with Pratt's (1987) algebraic fit.

    Follows N. Chernov's Newton-based formulation: the data are centred on
    their centroid (and scaled to unit RMS spread for conditioning), the
    normalised moments give a quartic characteristic polynomial whose
    smallest non-negative root is found by Newton's method started at 0, and
    the centre and radius follow in closed form. Works on short arcs.

    Raises ValueError for fewer than 3 points, non-finite values, arrays of
    different lengths, or collinear / coincident points.
    """
    xs, ys = _check_circle_points(x, y)
    x_mean, y_mean = xs.mean(), ys.mean()
    u, v = xs - x_mean, ys - y_mean
    scale = np.sqrt(np.mean(u * u + v * v))
    u, v = u / scale, v / scale
    z = u * u + v * v
    mxx, myy, mxy = np.mean(u * u), np.mean(v * v), np.mean(u * v)
    mxz, myz, mzz = np.mean(u * z), np.mean(v * z), np.mean(z * z)

    eta = _pratt_root(mxx, myy, mxy, mxz, myz, mzz)
    det = eta * eta - eta * (mxx + myy) + (mxx * myy - mxy * mxy)
    if det == 0.0 or not np.isfinite(det):
        raise ValueError("circle fit is degenerate (points are collinear within precision)")
    cu = (mxz * (myy - eta) - myz * mxy) / (2.0 * det)
    cv = (myz * (mxx - eta) - mxz * mxy) / (2.0 * det)
    radius = np.sqrt(cu * cu + cv * cv + mxx + myy + 2.0 * eta)

    center_x = x_mean + scale * cu
    center_y = y_mean + scale * cv
    radius_m = scale * radius
    residuals = np.hypot(xs - center_x, ys - center_y) - radius_m
    if not np.isfinite(radius_m):
        raise ValueError("circle fit is degenerate (points are collinear within precision)")
    return CircleFit(
        center_x_m=float(center_x),
        center_y_m=float(center_y),
        radius_m=float(radius_m),
        rms_residual_m=float(np.sqrt(np.mean(residuals**2))),
    )


def _apply_mask(mask, n: int) -> np.ndarray:
    """Validate a boolean sample mask of length ``n``."""
    array = np.asarray(mask)
    if array.dtype != bool:
        raise ValueError(f"mask must be a boolean array, got dtype {array.dtype}")
    if array.shape != (n,):
        raise ValueError(f"mask must have shape ({n},) to match the samples, got {array.shape}")
    return array


def rollover_shape(cop_x_m, cop_y_m, ankle_x_m, ankle_y_m, pylon_angle_rad, mask=None):
    """Roll-over shape and its fitted circle.

    Transforms the COP into the shank frame with :func:`hansen_transform`,
    keeps the samples where ``mask`` is True (all samples if None; use it to
    drop e.g. samples with negligible vertical load), and fits a circle with
    :func:`pratt_circle_fit`.

    Returns ``(ros_x_m, ros_y_m, CircleFit)`` where the ROS arrays hold only
    the selected samples (the points that were fitted), in the shank frame.
    """
    ros_x, ros_y = hansen_transform(cop_x_m, cop_y_m, ankle_x_m, ankle_y_m, pylon_angle_rad)
    if mask is not None:
        keep = _apply_mask(mask, ros_x.size)
        ros_x, ros_y = ros_x[keep], ros_y[keep]
    return ros_x, ros_y, pratt_circle_fit(ros_x, ros_y)


# ------------------------------------------------------------ stated method
LOAD_THRESHOLD_BW = 0.2          # fraction of body weight: the loaded part of stance
PROGRESSION_TOLERANCE = 0.02     # fraction of the foot length: a COP run shorter than this stands still


@dataclass(frozen=True)
class RolloverWindow:
    """The samples a roll-over shape is fitted on: indices ``start`` .. ``end`` (inclusive).

    Chosen after Hansen et al. (2004): the loaded part of stance (load above
    ``load_threshold_bw``), from the last sample at which the COP still stands at
    the heel to the first at which it has come to rest at the toe. A COP that
    stays within ``progression_tolerance_m`` of where the loaded stance starts
    (or ends) is standing still while the shank turns: in the shank frame such a
    run is a stroke across the shape, not part of the rocker, and is dropped.
    """

    start: int
    end: int
    start_time_s: float
    end_time_s: float
    points: int
    load_threshold_bw: float
    progression_tolerance_m: float
    dropped_heel_points: int
    dropped_toe_points: int

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass(frozen=True)
class RolloverShape:
    """A roll-over shape by the stated method: its window, circle and arc (metres)."""

    window: RolloverWindow
    fit: CircleFit
    arc_length_m: float            # along the fitted circle, between the window's extreme points
    arc_angle_rad: float
    points_m: tuple                # (x, y) in the shank frame, the window's samples

    def to_dict(self) -> dict:
        return {**self.fit.to_dict(), "arc_length_m": float(self.arc_length_m),
                "arc_angle_rad": float(self.arc_angle_rad), "window": self.window.to_dict(),
                "method": "Hansen et al. (2004): COP in the shank frame over the loaded, progressing "
                          "part of stance; Pratt circle fit",
                "points_m": [[float(a), float(b)] for a, b in self.points_m]}


def rollover_window(time_s, cop_x_m, load_bw, *, foot_length_m: float,
                    load_threshold_bw: float = LOAD_THRESHOLD_BW,
                    progression_tolerance: float = PROGRESSION_TOLERANCE) -> RolloverWindow:
    """The window of a roll-over fit (see :class:`RolloverWindow`).

    ``cop_x_m``: the COP along the ground (lab frame) per sample, NaN or None
    without contact; ``load_bw``: the vertical load per sample in body weights.
    The longest run of loaded samples with a COP is taken; within it the heel run
    (COP within ``progression_tolerance`` × ``foot_length_m`` of its first value)
    and the toe run (within that of its last value) are dropped, keeping the
    sample at which each run meets the rolling part.
    """
    t = _as_finite_1d("time_s", time_s)
    cop = np.array([np.nan if c is None else float(c) for c in cop_x_m], dtype=float)
    load = _as_finite_1d("load_bw", load_bw)
    if not (t.size == cop.size == load.size):
        raise ValueError(f"time_s, cop_x_m and load_bw must have the same length, got "
                         f"{t.size}, {cop.size}, {load.size}")
    length = float(foot_length_m)
    if not length > 0.0:
        raise ValueError(f"foot_length_m = {foot_length_m!r}: must be > 0")
    loaded = np.isfinite(cop) & (load > load_threshold_bw)
    best, run_start = (0, -1), None
    for i, flag in enumerate(list(loaded) + [False]):
        if flag and run_start is None:
            run_start = i
        elif not flag and run_start is not None:
            if i - run_start > best[1] - best[0] + 1:
                best = (run_start, i - 1)
            run_start = None
    first, last = best
    if last - first + 1 < _MIN_CIRCLE_POINTS:
        raise ValueError(f"only {max(0, last - first + 1)} loaded samples (load above "
                         f"{load_threshold_bw:g} BW with a COP): a roll-over fit needs at least "
                         f"{_MIN_CIRCLE_POINTS}")
    tol = progression_tolerance * length
    x = cop[first:last + 1]
    moved = np.flatnonzero(np.abs(x - x[0]) > tol)
    left = np.flatnonzero(np.abs(x - x[-1]) > tol)
    start = first + (max(int(moved[0]) - 1, 0) if moved.size else 0)
    end = first + (min(int(left[-1]) + 1, x.size - 1) if left.size else x.size - 1)
    if end - start + 1 < _MIN_CIRCLE_POINTS:
        raise ValueError(f"the COP progresses over only {end - start + 1} loaded samples: a roll-over "
                         f"fit needs at least {_MIN_CIRCLE_POINTS}")
    return RolloverWindow(int(start), int(end), float(t[start]), float(t[end]), int(end - start + 1),
                          float(load_threshold_bw), float(tol), int(start - first), int(last - end))


def rollover_by_window(window: RolloverWindow, cop_x_m, cop_y_m, ankle_x_m, ankle_y_m,
                       pylon_angle_rad) -> RolloverShape:
    """Roll-over shape over ``window``: Hansen transform of its samples, Pratt fit, arc."""
    sl = slice(window.start, window.end + 1)
    cop = np.array([np.nan if c is None else float(c) for c in cop_x_m], dtype=float)
    pick = (lambda a: np.broadcast_to(np.asarray(a, dtype=float), cop.shape)[sl])
    ros_x, ros_y = hansen_transform(cop[sl], pick(cop_y_m), pick(ankle_x_m), pick(ankle_y_m),
                                    pick(pylon_angle_rad))
    fit = pratt_circle_fit(ros_x, ros_y)
    angles = np.unwrap(np.arctan2(ros_y - fit.center_y_m, ros_x - fit.center_x_m))
    span = float(angles.max() - angles.min())
    return RolloverShape(window, fit, fit.radius_m * span, span, tuple(zip(ros_x.tolist(), ros_y.tolist())))


# ------------------------------------------------------- comparing runs
SHARED_WINDOW_RULE = ("intersection of the runs' own windows: from the latest start to the earliest end, "
                      "so that every run is fitted on the same part of stance")
_TIME_TOLERANCE_S = 1e-9


@dataclass(frozen=True)
class SharedWindow:
    """The part of stance several runs are compared on (times in s, inclusive)."""

    start_time_s: float
    end_time_s: float
    points: int                # samples of the stance grid inside it
    rule: str = SHARED_WINDOW_RULE

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def shared_window(windows, time_s) -> SharedWindow:
    """The intersection of ``windows`` (:class:`RolloverWindow` or their dicts) on the common
    sample times ``time_s`` [s]; ValueError if fewer than 3 samples are shared."""
    items = [w.to_dict() if isinstance(w, RolloverWindow) else dict(w) for w in windows]
    if not items:
        raise ValueError("windows: give at least one")
    start = max(float(w["start_time_s"]) for w in items)
    end = min(float(w["end_time_s"]) for w in items)
    t = _as_finite_1d("time_s", time_s)
    points = int(np.count_nonzero((t >= start - _TIME_TOLERANCE_S) & (t <= end + _TIME_TOLERANCE_S)))
    if points < _MIN_CIRCLE_POINTS:
        raise ValueError(f"the runs' windows share {points} samples ({start:.4g} s to {end:.4g} s): a common "
                         f"roll-over fit needs at least {_MIN_CIRCLE_POINTS}")
    return SharedWindow(start, end, points)


def refit_on_times(points_m, time_s, start_time_s: float, end_time_s: float) -> dict:
    """The circle fit of a roll-over shape's points (shank frame, one per sample at
    ``time_s``) between two times (inclusive): ``radius_m``, ``center_m``,
    ``rms_residual_m``, ``arc_length_m``, ``arc_angle_rad``, ``points``."""
    pts = np.asarray(points_m, dtype=float).reshape(-1, 2)
    t = _as_finite_1d("time_s", time_s)
    if t.size != pts.shape[0]:
        raise ValueError(f"points_m ({pts.shape[0]}) and time_s ({t.size}) must have the same length")
    keep = (t >= start_time_s - _TIME_TOLERANCE_S) & (t <= end_time_s + _TIME_TOLERANCE_S)
    x, y = pts[keep, 0], pts[keep, 1]
    fit = pratt_circle_fit(x, y)
    angles = np.unwrap(np.arctan2(y - fit.center_y_m, x - fit.center_x_m))
    span = float(angles.max() - angles.min())
    return {**fit.to_dict(), "arc_length_m": float(fit.radius_m * span), "arc_angle_rad": span,
            "points": int(keep.sum())}


def window_sensitivity(points_m, time_s, start_time_s: float, end_time_s: float) -> dict:
    """How much the radius hangs on the window's ends: the radius [m] with one sample
    dropped or added at the start and at the end (where the samples exist), and the
    largest change in percent of the radius on the window itself."""
    t = np.asarray(time_s, dtype=float)
    base = refit_on_times(points_m, t, start_time_s, end_time_s)["radius_m"]
    inside = np.flatnonzero((t >= start_time_s - _TIME_TOLERANCE_S) & (t <= end_time_s + _TIME_TOLERANCE_S))
    i0, i1 = int(inside[0]), int(inside[-1])
    out = {}
    for name, a, b in (("start_one_later", i0 + 1, i1), ("start_one_earlier", i0 - 1, i1),
                       ("end_one_earlier", i0, i1 - 1), ("end_one_later", i0, i1 + 1)):
        if 0 <= a and b < t.size and b - a + 1 >= _MIN_CIRCLE_POINTS:
            out[name] = refit_on_times(points_m, t, float(t[a]), float(t[b]))["radius_m"]
    changes = [abs(r / base - 1.0) * 100.0 for r in out.values()]
    return {"radius_m": out, "largest_change_percent": max(changes, default=0.0)}
