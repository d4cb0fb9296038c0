"""Gymnasium environments on the foot model.

``footenv/FootStance-v0`` (:class:`footenv.envs.foot_stance.FootStanceEnv`):
one stance phase of the reference stance, the pylon angle driven by the agent,
the task to reproduce the reference roll-over. Importing ``footenv`` (or this
package) calls :func:`register_envs`, after which::

    import gymnasium, footenv
    env = gymnasium.make("footenv/FootStance-v0")

Rule: a face. It adapts the stance task (:mod:`footenv.protocols.stance_task`) and the model to
Gymnasium's spaces and computes no physics, sensors or units of its own.
"""

from __future__ import annotations

FOOT_STANCE_ID = "footenv/FootStance-v0"
_ENTRY_POINTS = {FOOT_STANCE_ID: "footenv.envs.foot_stance:FootStanceEnv"}

__all__ = ["FOOT_STANCE_ID", "FootStanceEnv", "register_envs"]


def register_envs() -> None:
    """Register footenv's environments with Gymnasium (safe to call more than once)."""
    import gymnasium

    for env_id, entry_point in _ENTRY_POINTS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry_point)


def __getattr__(name: str):
    # Imported lazily so that ``import footenv`` does not build pymunk and matplotlib objects.
    if name == "FootStanceEnv":
        from .foot_stance import FootStanceEnv
        return FootStanceEnv
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


register_envs()
