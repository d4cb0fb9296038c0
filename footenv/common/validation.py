"""Small input checks shared by every public entry point.

Each check raises ``ValueError`` naming the field, the value and what is allowed,
and never clamps.
"""

from __future__ import annotations

import math
import numbers
from pathlib import Path
from typing import Any, Iterable

import numpy as np


def real(name: str, value: Any) -> float:
    """Return ``value`` as a float if it is a real number (int, float, NumPy real
    scalar or 0-d array); strings, booleans, complex numbers and sequences are
    refused rather than converted."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} = {value!r}: expected a finite number, not a boolean")
    if isinstance(value, (str, bytes)):
        raise ValueError(f"{name} = {value!r}: expected a finite number, not a string")
    if isinstance(value, (complex, np.complexfloating)):
        raise ValueError(f"{name} = {value!r}: expected a real number, not a complex one")
    if not isinstance(value, numbers.Real):
        raise ValueError(f"{name} = {value!r}: expected a finite number, not {type(value).__name__}")
    return float(value)


def parse_number(name: str, text: str) -> float:
    """A number written as text (command-line values); ``ValueError`` naming it otherwise."""
    try:
        return float(str(text).strip())
    except ValueError:
        raise ValueError(f"{name} = {text!r}: expected a number") from None


def finite(name: str, value: Any) -> float:
    """Return ``value`` as a float, or raise if it is not a finite real number."""
    number = real(name, value)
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
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) and not (
        isinstance(value, (float, np.floating)) and float(value).is_integer()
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


def vector(name: str, value: Any, length: int) -> tuple[float, ...]:
    """A sequence (list, tuple or 1-d array) of exactly ``length`` finite numbers."""
    if isinstance(value, np.ndarray):
        if value.ndim != 1:
            raise ValueError(f"{name} = {value!r}: expected {length} numbers, got an array of shape {value.shape}")
    elif not isinstance(value, (list, tuple)):
        raise ValueError(f"{name} = {value!r}: expected a sequence of {length} numbers")
    if len(value) != length:
        raise ValueError(f"{name} = {value!r}: expected {length} numbers, got {len(value)}")
    return tuple(finite(f"{name}[{i}]", x) for i, x in enumerate(value))


def point(name: str, value: Any) -> tuple[float, float]:
    """A 2D point given as two finite numbers (list, tuple or 1-d array)."""
    if not isinstance(value, (list, tuple, np.ndarray)) or len(np.shape(value)) != 1 or len(value) != 2:
        raise ValueError(f"{name} = {value!r}: expected a point [x, y] of two numbers")
    return finite(f"{name}[0]", value[0]), finite(f"{name}[1]", value[1])


def input_file(what: str, path) -> Path:
    """An input file's path; ValueError naming ``what`` for a folder, a missing path or a
    node that is not a regular file (a FIFO would block the read)."""
    p = Path(path)
    if p.is_dir():
        raise ValueError(f"{what} {p}: is a directory, not a file")
    if not p.exists():
        raise ValueError(f"{what} {p}: no such file")
    if not p.is_file():
        raise ValueError(f"{what} {p}: is not a regular file")
    return p


def read_text_file(what: str, path) -> str:
    """The UTF-8 text of an input file (a byte-order mark is dropped); a file that is not
    UTF-8 text (binary, UTF-16, Latin-1) is refused naming it, ``what`` it should be and
    the first byte that does not decode."""
    p = Path(path)
    data = p.read_bytes()
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{p}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start}); "
                         f"expected {what}") from None
