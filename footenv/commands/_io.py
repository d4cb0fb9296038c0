"""Kept for commands that import ``write_json`` from here: see :mod:`footenv.outputs`."""

from __future__ import annotations

from ..outputs import write_json

__all__ = ["write_json"]
