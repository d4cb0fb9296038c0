"""Options shared by several sub-commands: one spelling, one help text, one place.

Each shared option is an entry of :data:`SHARED`: its flag, its ``add_argument``
keywords and the old spellings kept as hidden aliases (accepted, not shown in
``--help``). A command asks for the ones it takes with :func:`add_shared`;
keywords given there (a command's own default or ``nargs``) override the
table's. A new shared option is one more entry.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field

from ..chain.fidelity import DEFAULT_FIDELITY, FIDELITY_NAMES, PRESET_SUMMARIES
from ..chain.configurations import CONFIGURATION_NAMES, CONFIGURATIONS, DEFAULT_CONFIGURATION
from ..chain.sole import SOLE_LAYER_NAMES


@dataclass(frozen=True)
class SharedOption:
    flag: str
    kwargs: dict
    aliases: tuple[str, ...] = field(default=())


def _fidelity_help() -> str:
    """``thesis (…), standard (…, the default) or fast (…)``, from the presets' summaries."""
    parts = [f"{name} ({PRESET_SUMMARIES[name]}{', the default' if name == DEFAULT_FIDELITY else ''})"
             for name in FIDELITY_NAMES]
    listed = ", ".join(parts[:-1]) + " or " + parts[-1] if len(parts) > 1 else parts[0]
    return f"fidelity preset: {listed}; see footenv.chain.fidelity"


SHARED: dict[str, SharedOption] = {
    "fidelity": SharedOption("--fidelity", dict(choices=FIDELITY_NAMES, default=DEFAULT_FIDELITY,
                                                help=_fidelity_help())),
    "design": SharedOption("--design", dict(default="variflex", metavar="NAME|FILE",
                                            help="design name or design JSON file (default variflex)")),
    "young_modulus_gpa": SharedOption(
        "--young-modulus-gpa",
        dict(type=float, metavar="E", help="Young's modulus [GPa] (default: the design's)"),
        aliases=("--young-modulus-GPa",)),
    "damping": SharedOption("--damping", dict(type=float, metavar="B",
                                              help="joint damping [N·m·s/rad] (default: the design's)")),
    "body_weight": SharedOption("--body-weight", dict(type=float, metavar="N",
                                                      help="body weight [N]")),
    "data": SharedOption("--data", dict(metavar="CSV",
                                        help="stance file (default: the embedded SYNTHETIC reference)")),
    "lamina_contact": SharedOption(
        "--lamina-contact", dict(action="store_const", const=True, default=None,
                                 help="switch keel-heel contact on (default: the design's; off for "
                                      "the shipped foot, as the thesis' Single model)")),
    "configuration": SharedOption(
        "--configuration", dict(choices=CONFIGURATION_NAMES, default=DEFAULT_CONFIGURATION,
                                help="the foot's losses and contact: " + "; ".join(
                                    f"{c.name} ({c.summary}{', the default' if c.name == DEFAULT_CONFIGURATION else ''})"
                                    for c in CONFIGURATIONS.values())
                                + "; --hysteresis and --sole-layer override it (footenv.chain.configurations)")),
    "sole_layer": SharedOption(
        "--sole-layer", dict(choices=SOLE_LAYER_NAMES, default=None,
                             help="compliant, damped layer under the sole: none (the bare foot "
                                  "as in the thesis), shoe (foot shell and walking shoe; footenv.chain.sole) "
                                  "mounts (the heel's and toe's capsules on damped springs, and the "
                                  "foot shell's two dashpots; footenv.chain.mounts) or mounts-only "
                                  "(the mounts without the dashpots); default the configuration's")),
    "hysteresis": SharedOption(
        "--hysteresis", dict(type=float, default=None, metavar="H",
                             help="laminate hysteresis: the share of a slow body-weight load cycle's work "
                                  "lost, as friction in every joint (0 is off, at most 0.5; "
                                  "footenv.physics.hysteresis); default the configuration's")),
    "json": SharedOption("--json", dict(metavar="FILE", help="write the results as JSON")),
    "plot": SharedOption("--plot", dict(metavar="PNG", help="write a figure (.png, .pdf or .svg)")),
}


def add_shared(p: argparse.ArgumentParser, name: str, **overrides) -> argparse.Action:
    """Add the shared option ``name`` (a key of :data:`SHARED`) and its hidden aliases."""
    option = SHARED[name]
    kwargs = {**option.kwargs, **overrides}
    action = p.add_argument(option.flag, dest=name, **kwargs)
    for alias in option.aliases:
        hidden = {k: v for k, v in kwargs.items() if k not in ("help", "default", "required")}
        p.add_argument(alias, dest=name, help=argparse.SUPPRESS, default=argparse.SUPPRESS, **hidden)
    return action


def add_progress(p: argparse.ArgumentParser) -> None:
    """``--progress`` / ``--quiet``: progress bars on or off (default: on when stderr is a terminal);
    ``--quiet`` also drops the ``wrote FILE`` lines."""
    group = p.add_mutually_exclusive_group()
    group.add_argument("--progress", dest="progress", action="store_const", const=True, default=None,
                       help="show progress bars (default: only when stderr is a terminal)")
    group.add_argument("--quiet", dest="progress", action="store_const", const=False,
                       help="no progress bars and no 'wrote FILE' lines")


def show_progress(args, stream=None) -> bool:
    """Whether to draw progress bars: the flag if given, else whether stderr is a terminal."""
    if getattr(args, "progress", None) is not None:
        return bool(args.progress)
    stream = sys.stderr if stream is None else stream
    isatty = getattr(stream, "isatty", None)
    return bool(isatty and isatty())


def quiet(args) -> bool:
    """``--quiet`` given: no progress bars and no ``wrote FILE`` lines (see ``Outputs``)."""
    return getattr(args, "progress", None) is False


def gpa_to_pa(flag: str, value):
    """A modulus given in GPa on the command line, in Pa (None stays None)."""
    if value is None:
        return None
    if isinstance(value, (list, tuple)):
        return [gpa_to_pa(flag, x) for x in value]
    from ..common import validation as v
    return v.positive(flag, value) * 1e9


def design_input(design):
    """The file a ``--design`` reads: a shipped design's JSON in the package for its name, else
    the path given (so that no output replaces a shipped design)."""
    from ..design.designs import available_designs
    if isinstance(design, str) and design in available_designs():
        from importlib import resources
        return str(resources.files("footenv") / "data" / "designs" / f"{design}.json")
    return design


def stance_input(data):
    """The file a ``--data`` reads: the embedded reference stance in the package when none is given."""
    if data is None:
        from importlib import resources
        from ..stance.stances import REFERENCE_RESOURCE
        return str(resources.files("footenv").joinpath(REFERENCE_RESOURCE))
    return data


def foot_configuration(args) -> dict:
    """``configuration``, ``hysteresis`` and ``sole_layer`` keywords from the shared options a
    command took: the ones not given on the command line are left to the configuration."""
    from ..chain.configurations import CONFIGURED
    out = {"configuration": getattr(args, "configuration", DEFAULT_CONFIGURATION)}
    hysteresis = getattr(args, "hysteresis", None)
    out["hysteresis"] = CONFIGURED if hysteresis is None else hysteresis
    sole = getattr(args, "sole_layer", None)
    out["sole_layer"] = CONFIGURED if sole is None else (None if sole == "none" else sole)
    return out
