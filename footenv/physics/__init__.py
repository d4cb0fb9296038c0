"""The pymunk engine: the foot's settings resolved, assembled in a space and stepped, its loads,
the bench plate, sensors and work budget.

Rule: the only folder that imports pymunk; imports :mod:`footenv.common`, :mod:`footenv.design`
and :mod:`footenv.chain` below it.
"""


def engine_versions() -> dict:
    """The versions of pymunk and of the Chipmunk library under it, for benchmark reports."""
    import pymunk

    return {"pymunk": pymunk.version, "chipmunk": pymunk.chipmunk_version.split("-")[0]}
