"""Protocols: the cantilever validation, bench tests, stance replay and stiffness fitting."""
