"""footenv: a lumped-parameter simulator of a passive carbon-fibre prosthetic foot.

The foot is a 2D chain of rigid segments joined by damped rotary springs whose
stiffness comes from an analytic beam law, simulated in pymunk with ground contact.
"""

__version__ = "0.1.0"

try:
    import gymnasium  # noqa: F401  (a dependency; the FMU's packed copy of footenv runs without it)
except ImportError:
    pass
else:
    from .envs import register_envs

    register_envs()
