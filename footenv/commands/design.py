"""``footenv design``: list, check and resegment foot designs (design JSON files)."""

from __future__ import annotations

import json
import textwrap
import warnings

from ._options import design_input

LIST_WIDTH = 100        # characters per line of ``design list``


def add_arguments(p) -> None:
    sub = p.add_subparsers(dest="design_command", metavar="ACTION", required=True)
    sub.add_parser("list", help="the shipped designs", description="List the shipped designs.")
    check = sub.add_parser("validate", help="load a design, build its geometry and model, print a summary",
                           description="Load a design (shipped name or JSON file), build its geometry and "
                                       "physics model, and print its laminas, segments, bodies, mass, "
                                       "joint stiffness range and stable physics step. Errors name the field.")
    check.add_argument("design", metavar="NAME|FILE", help="design name or design JSON file")
    seg = sub.add_parser("segment", help="write the design cut into other segment counts",
                         description="Write a copy of the design with other segment counts per lamina "
                                     "(segment data mapped by arc position along each lamina).")
    seg.add_argument("design", metavar="NAME|FILE", help="design name or design JSON file")
    seg.add_argument("--segments", nargs="+", required=True, metavar="LAMINA=N",
                     help="new segment counts, e.g. keel=12 heel=7")
    seg.add_argument("--out", required=True, metavar="FILE.json", help="design JSON to write")


def _counts(items) -> dict[str, int]:
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise ValueError(f"--segments {item!r}: expected LAMINA=N, e.g. keel=12")
        if name in out:
            raise ValueError(f"--segments: lamina {name!r} given twice ({name}={out[name]} and {item}); "
                             "give each lamina once")
        try:
            out[name] = int(value)
        except ValueError:
            raise ValueError(f"--segments {item!r}: {value!r} is not a whole number") from None
    return out


def _listed(name: str, description: str) -> str:
    """``name: description``, the description's first paragraph wrapped at words under the name."""
    first = description.strip().split("\n\n")[0]
    return textwrap.fill(" ".join(first.split()), LIST_WIDTH, initial_indent=f"{name:>12}: ",
                         subsequent_indent=" " * 14)


def run(args) -> int:
    from ..design.designs import available_designs, load_design, resegmented

    if args.design_command == "list":
        for name in available_designs():
            print(_listed(name, load_design(name).description))
        return 0
    design = load_design(args.design)
    if args.design_command == "segment":
        from ..common.outputs import Outputs
        from ..common.plausibility import ImplausibleInputWarning
        out = Outputs({"--out": (args.out, (".json",))}, inputs={"DESIGN": design_input(args.design)},
                      announce=False)    # the line below says what was written
        new = resegmented(design, _counts(args.segments))
        with out.target("--out") as tmp:
            tmp.write_text(json.dumps(new.to_dict(), indent=1) + "\n", encoding="utf-8")
            with warnings.catch_warnings():     # its warnings were given for the resegmented design
                warnings.simplefilter("ignore", ImplausibleInputWarning)
                load_design(tmp)                # what was written loads back, before it replaces anything
        counts = ", ".join(f"{lam.name} {lam.segments}" for lam in new.laminas)
        print(f"wrote {args.out}: {new.name} with {counts} segments")
        return 0
    from ..physics.model import FootModel
    model = FootModel(design)
    geo = model.geometry
    k = [j.stiffness_Nm_per_rad for j in geo.joints]
    print(f"design {design.name} ({design.source or 'shipped'}): valid")
    print(f"  law {design.stiffness_law}, E = {design.material.young_modulus_Pa / 1e9:g} GPa, "
          f"density {design.material.density_kg_m3:g} kg/m³, damping {design.material.damping_Nms_per_rad:g} N·m·s/rad")
    for lam in design.laminas:
        segs = [s for s in geo.segments if s.lamina == lam.name]
        print(f"  lamina {lam.name}: {lam.segments} segments sr{segs[0].index + 1}..sr{segs[-1].index + 1}, "
              f"length {sum(s.length_m for s in segs) * 1e3:.1f} mm")
    print(f"  {len(geo.segments)} segments on {len(geo.bodies)} rigid bodies, {len(geo.joints)} joints "
          f"(k = {min(k):.3g}..{max(k):.3g} N·m/rad), sole {len(geo.sole)} segments")
    print(f"  foot mass {model.total_mass_kg * 1e3:.1f} g; stable physics step {model.physics_step_s:.3g} s "
          f"(fidelity preset {model.fidelity.name}, the default)")
    print(f"  markers: {', '.join(sorted(geo.markers))}")
    return 0
