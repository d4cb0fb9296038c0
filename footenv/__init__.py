"""footenv: a lumped-parameter simulator of a passive carbon-fibre prosthetic foot.

The foot is a 2D chain of rigid segments joined by damped rotary springs whose
stiffness comes from an analytic beam law, simulated in pymunk with ground contact.

The public face is this module's ``__all__``; each name is imported on first use, so
``import footenv`` builds nothing and needs neither pymunk nor gymnasium (the FMU's
packed copy of footenv runs without gymnasium). Where gymnasium is installed, the
environment ``footenv/FootStance-v0`` is registered on import.

The package's folders are its layers, in the order the data flows; an import never
runs up a layer (``tests/test_layers.py`` checks it):

==============  ==========================================================
``common/``     validation, plausibility warnings, safe file output
``design/``     design files, segmentation, the stiffness law, contact constants
``stance/``     stance data (CSV), gait-data import (C3D, force-plate tables)
``analysis/``   roll-over shape, energy, GRF filters, figures
``chain/``      the engine-free chain: geometry, kinematics, statics, step limits,
                inertia scaling, reduction, damping, sole pads, fidelity presets
``physics/``    the pymunk model: the only folder that imports pymunk
``protocols/``  bench tests, beam check, stance replay and its task, fitting
``envs/``       the Gymnasium environment (a face)
``fmu/``        the FMI 2.0 / 3.0 co-simulation unit (a face)
``benchmarks/`` wall times and accuracy of the presets, the OpenSim peer
``sweep/``      design studies on a process pool or Ray (a face)
``commands/``   the command line (``cli.py`` wires it)
==============  ==========================================================
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

# public name -> module that defines it
_PUBLIC = {
    "FootModel": "footenv.physics.model",
    "Sensors": "footenv.physics.sensing",
    "SimulationDiverged": "footenv.physics.model",
    "Fidelity": "footenv.chain.fidelity",
    "FIDELITY_NAMES": "footenv.chain.fidelity",
    "DEFAULT_FIDELITY": "footenv.chain.fidelity",
    "load_design": "footenv.design.designs",
    "available_designs": "footenv.design.designs",
    "load_stance": "footenv.stance.stances",
    "replay": "footenv.protocols.replay",
    "run_quasistatic": "footenv.protocols.quasistatic",
    "fit_stiffness": "footenv.protocols.fit",
    "load_curves": "footenv.protocols.fit",
}

__all__ = sorted(_PUBLIC) + ["__version__"]


def __getattr__(name: str):
    try:
        module = _PUBLIC[name]
    except KeyError:
        raise AttributeError(f"module 'footenv' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_PUBLIC))


try:
    import gymnasium  # noqa: F401  (a dependency; the FMU's packed copy of footenv runs without it)
except ImportError:
    pass
else:
    from .envs import register_envs

    register_envs()
