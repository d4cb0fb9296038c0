"""Rotational stiffness laws for the joints of a segmented lamina (SI units).

A lamina of length L is cut into N rigid segments joined by rotary springs.
Two laws give each joint's stiffness k [N·m/rad]:

* ``analytic`` (the thesis law, §2.2.2): k = c(N)·3·E·J/L with
  c(N) = (Σ_{i=1..N} i²)/N² and J = W·T³/12. For a uniform cantilever with a
  tip load every N gives the exact tip deflection P·L³/(3·E·J).
* ``fey-miller`` (Fey et al. 2012, Miller et al.; §2.2.1): k = E·J/l_i with l_i
  the segment length. The tip deflection converges to beam theory only as N grows.

For a real lamina (varying width and thickness), each joint uses the second
moment of area of the segment distal to it and, for the analytic law, the
lamina's total length (appendix scripts: ``k(i) = c(N)·3·E·I(i)/L_tot``).

Every law is k = E·G with G a term of the geometry alone (J, lengths, N): each
stiffness is linear in Young's modulus E. A chain built at one modulus is
rescaled to another by multiplying its stiffnesses by the ratio of the moduli
(:func:`footenv.chain.fidelity.preset_geometry` does, to reuse a cached chain);
:data:`LINEAR_IN_E` names the laws that allow it, and ``tests/test_stiffness.py``
checks each of them numerically. A new law that is not linear in E stays out of
it, and the rescaling then refuses it rather than being silently wrong.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from ..common.validation import choice, positive, positive_int

LAWS = ("analytic", "fey-miller")
LINEAR_IN_E = frozenset(LAWS)   # laws of the form k = E·(geometry term); see the module docstring


def check_linear_in_e(law: str) -> str:
    """``law`` if its stiffness is linear in E (a chain can be rescaled to another modulus), else ValueError."""
    choice("law", law, LAWS)
    if law not in LINEAR_IN_E:
        raise ValueError(f"stiffness law {law!r}: not linear in Young's modulus, so a chain cannot be "
                         f"rescaled to another modulus; laws linear in E: {', '.join(sorted(LINEAR_IN_E))}")
    return law


def thesis_coefficient(n_segments: int) -> Fraction:
    """c(N) = Σ i² / N², exactly (Eq. 2.2.25): c(1)=1, c(2)=5/4, c(3)=14/9."""
    n = positive_int("n_segments", n_segments)
    return Fraction(n * (n + 1) * (2 * n + 1), 6 * n * n)


def second_moment_of_area(width_m: float, thickness_m: float) -> float:
    """J = W·T³/12 [m⁴] of a rectangular section bending about its width axis."""
    w = positive("width_m", width_m)
    t = positive("thickness_m", thickness_m)
    return w * t**3 / 12.0


def analytic_stiffness(young_modulus_Pa: float, second_moment_m4: float, lamina_length_m: float,
                       n_segments: int) -> float:
    """Thesis law k = c(N)·3·E·J/L [N·m/rad] (Eq. 2.2.26); linear in E."""
    e = positive("young_modulus_Pa", young_modulus_Pa)
    j = positive("second_moment_m4", second_moment_m4)
    length = positive("lamina_length_m", lamina_length_m)
    return float(thesis_coefficient(n_segments)) * 3.0 * e * j / length


def fey_miller_stiffness(young_modulus_Pa: float, second_moment_m4: float,
                         segment_length_m: float) -> float:
    """Fey/Miller law k = E·J/l_i [N·m/rad] (Eq. 2.2.6); linear in E."""
    e = positive("young_modulus_Pa", young_modulus_Pa)
    j = positive("second_moment_m4", second_moment_m4)
    length = positive("segment_length_m", segment_length_m)
    return e * j / length


def lamina_joint_stiffness(law: str, young_modulus_Pa: float, widths_m, thicknesses_m,
                           segment_lengths_m) -> np.ndarray:
    """Stiffness of the joint at the proximal end of every segment of one lamina.

    ``widths_m``, ``thicknesses_m`` and ``segment_lengths_m`` are per segment
    (proximal to distal). Returns an array of N stiffnesses [N·m/rad]; entry i
    is the joint whose distal side is segment i.
    """
    choice("law", law, LAWS)
    widths = np.asarray(widths_m, dtype=float)
    thicknesses = np.asarray(thicknesses_m, dtype=float)
    lengths = np.asarray(segment_lengths_m, dtype=float)
    n = len(lengths)
    if not (len(widths) == len(thicknesses) == n) or n < 1:
        raise ValueError(
            f"widths ({len(widths)}), thicknesses ({len(thicknesses)}) and segment lengths ({n}) "
            "must have the same length >= 1")
    second = [second_moment_of_area(w, t) for w, t in zip(widths, thicknesses)]
    if law == "analytic":
        total = float(np.sum(lengths))
        return np.array([analytic_stiffness(young_modulus_Pa, j, total, n) for j in second])
    return np.array([fey_miller_stiffness(young_modulus_Pa, j, l) for j, l in zip(second, lengths)])
