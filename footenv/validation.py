"""Small input checks shared by every public entry point.

Each check raises ``ValueError`` naming the field, the value and what is allowed,
and never clamps.
"""

from __future__ import annotations

import math
from typing import Any, Iterable


def finite(name: str, value: Any) -> float:
    """Return ``value`` as a float, or raise if it is not a finite real number."""
    if isinstance(value, bool):
        raise ValueError(f"{name} = {value!r}: expected a finite number, not a boolean")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r}: expected a finite number") from None
    if not math.isfinite(number):
        raise ValueError(f"{name} = {value!r}: expected a finite number (NaN and inf are not allowed)")
    return number


def positive(name: str, value: Any) -> float:
    """A finite number > 0."""
    number = finite(name, value)
    if number <= 0.0:
        raise ValueError(f"{name} = {value!r}: must be > 0")
    return number


def non_negative(name: str, value: Any) -> float:
    """A finite number >= 0."""
    number = finite(name, value)
    if number < 0.0:
        raise ValueError(f"{name} = {value!r}: must be >= 0")
    return number


def positive_int(name: str, value: Any, minimum: int = 1) -> int:
    """An integer >= ``minimum`` (booleans and floats with a fraction are refused)."""
    if isinstance(value, bool) or not isinstance(value, (int,)) and not (
        isinstance(value, float) and value.is_integer()
    ):
        raise ValueError(f"{name} = {value!r}: expected an integer >= {minimum}")
    number = int(value)
    if number < minimum:
        raise ValueError(f"{name} = {value!r}: must be an integer >= {minimum}")
    return number


def choice(name: str, value: Any, allowed: Iterable[str]) -> str:
    """One of ``allowed`` (exact match)."""
    allowed = list(allowed)
    if value not in allowed:
        raise ValueError(f"{name} = {value!r}: unknown; allowed: {', '.join(map(str, allowed))}")
    return value


def point(name: str, value: Any) -> tuple[float, float]:
    """A 2D point given as two finite numbers."""
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ValueError(f"{name} = {value!r}: expected a point [x, y] of two numbers")
    return finite(f"{name}[0]", value[0]), finite(f"{name}[1]", value[1])
