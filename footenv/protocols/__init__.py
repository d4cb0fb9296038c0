"""Protocols: the cantilever validation, bench tests, the stance task, stance replay and stiffness fitting.

Rule: drives :class:`footenv.physics.model.FootModel` through its methods; imports the layers
below (common, design, stance, analysis, chain, physics), never a face.
"""
