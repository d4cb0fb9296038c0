"""Protocols: the cantilever validation, bench tests, the stance task, stance replay and stiffness fitting."""
