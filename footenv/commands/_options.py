"""Options shared by several sub-commands, spelled once."""

from __future__ import annotations

from ..fidelity import DEFAULT_FIDELITY, FIDELITY_NAMES


def add_fidelity(p, default: str | None = DEFAULT_FIDELITY, help_extra: str = "") -> None:
    """``--fidelity thesis|standard|fast`` (footenv.fidelity)."""
    p.add_argument("--fidelity", choices=FIDELITY_NAMES, default=default,
                   help="fidelity preset: thesis (the thesis' chain, reference), standard (the same "
                        "chain with rotary-inertia scaling) or fast (a reduced chain)"
                        f"{help_extra} (default: {default or 'see below'})")
