"""Replay one stance with the thesis' idealized foot and with the realistic default, side by side.

Both feet replay the same stance CSV (e.g. one that ``footenv stance import`` wrote from a
gait recording) in contact mode at one preset; the figure shows their vertical GRF against
the applied load and the GRF minus the load above 30 Hz (the chatter the foot adds, the
measured-stance benchmark's residual, ``footenv bench --stances``), with the RMS and peak
over loaded stance in the legend. The same numbers are printed.

Usage::

    python examples/measured_stance.py STANCE.csv [--fidelity standard] [--plot F.png]

Without a stance the shipped SYNTHETIC one is used (and the figure says so).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from footenv.benchmarks.gait import highpass_residual
from footenv.chain.configurations import CONFIGURATIONS
from footenv.chain.fidelity import FIDELITY_NAMES
from footenv.plots import plot_grf_highpass
from footenv.protocols.replay import replay


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("stance", nargs="?", default=None, help="stance CSV (default: the shipped SYNTHETIC stance)")
    parser.add_argument("--fidelity", choices=FIDELITY_NAMES, default="standard")
    parser.add_argument("--plot", metavar="F.png", help="write the figure here")
    args = parser.parse_args(argv)
    if args.plot and Path(args.plot).suffix.lower() not in (".png", ".pdf", ".svg"):
        parser.error(f"--plot {args.plot}: expected a file ending in .png, .pdf or .svg")
    results, labels = [], []
    for name in ("ideal", "realistic"):
        result = replay("contact", args.stance, fidelity=args.fidelity, configuration=name)
        hp = highpass_residual(result)
        energy = result.energy.get("energy_return")
        returned = ("no energy return (the joints stored nothing)" if energy is None or math.isnan(energy)
                    else f"joints' energy return {100 * energy:.1f} %")
        print(f"{name:9s} ({CONFIGURATIONS[name].summary}): GRF minus load above 30 Hz "
              f"RMS {hp['rms_percent_bw']:.3f} % BW, peak {hp['peak_percent_bw']:.3f} % BW; {returned}")
        results.append(result)
        labels.append(f"{name} ({CONFIGURATIONS[name].summary})")
    if args.plot:
        print("wrote", plot_grf_highpass(results, labels, args.plot, subtract_load=True))


if __name__ == "__main__":
    main()
