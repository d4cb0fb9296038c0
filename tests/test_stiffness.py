"""Stiffness laws (§2.2): the thesis coefficients and the Fey/Miller values of Table 2.2.3."""

import math
from fractions import Fraction

import numpy as np
import pytest

from footenv.design.stiffness import (LAWS, LINEAR_IN_E, analytic_stiffness, check_linear_in_e,
                                      fey_miller_stiffness, lamina_joint_stiffness, second_moment_of_area,
                                      thesis_coefficient)

E_BEAM = 134e9
J_BEAM = second_moment_of_area(0.1, 0.1)


def test_thesis_coefficient_is_exact():
    assert thesis_coefficient(1) == 1
    assert thesis_coefficient(2) == Fraction(5, 4)
    assert thesis_coefficient(3) == Fraction(14, 9)
    # c(N) = Σ i² / N² for a larger N, against the plain sum
    assert thesis_coefficient(16) == Fraction(sum(i * i for i in range(1, 17)), 256)


@pytest.mark.parametrize("n, table_value", [(1, 1.11e6), (2, 2.23e6), (5, 5.58e6), (10, 1.11e7), (20, 2.23e7)])
def test_fey_miller_matches_table_2_2_3(n, table_value):
    k = fey_miller_stiffness(E_BEAM, J_BEAM, 1.0 / n)
    # the table truncates to three significant figures (E·J = 1.1167e6 N·m² is listed as 1.11e6)
    exponent = math.floor(math.log10(k)) - 2
    assert math.floor(k / 10**exponent) * 10**exponent == pytest.approx(table_value, rel=1e-9)


def test_analytic_law_gives_exact_tip_deflection_of_lumped_chain():
    # A chain of N equal segments with joint i at distance (N-i+1)·l from the tip:
    # tip deflection = P·l²·Σ j² / k, which must equal P·L³/(3·E·J).
    P, L = 1000.0, 1.0
    for n in range(1, 30):
        k = analytic_stiffness(E_BEAM, J_BEAM, L, n)
        lumped = P * (L / n) ** 2 * sum(j * j for j in range(1, n + 1)) / k
        assert lumped == pytest.approx(P * L**3 / (3 * E_BEAM * J_BEAM), rel=1e-12)


def test_lamina_law_uses_each_segments_own_section_and_total_length():
    widths, thick, lengths = [0.04, 0.05, 0.06], [0.008, 0.006, 0.004], [0.02, 0.02, 0.03]
    ks = lamina_joint_stiffness("analytic", 55e9, widths, thick, lengths)
    for k, w, t in zip(ks, widths, thick):
        assert k == pytest.approx(float(thesis_coefficient(3)) * 3 * 55e9 * (w * t**3 / 12) / 0.07)
    kf = lamina_joint_stiffness("fey-miller", 55e9, widths, thick, lengths)
    assert kf[2] == pytest.approx(55e9 * (0.06 * 0.004**3 / 12) / 0.03)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -1.0, 0.0])
def test_bad_values_are_rejected(bad):
    with pytest.raises(ValueError, match="young_modulus_Pa"):
        analytic_stiffness(bad, J_BEAM, 1.0, 2)
    with pytest.raises(ValueError, match="width_m"):
        second_moment_of_area(bad, 0.1)


def test_unknown_law_and_bad_counts():
    with pytest.raises(ValueError, match="law.*allowed: analytic, fey-miller"):
        lamina_joint_stiffness("euler", 55e9, [0.1], [0.1], [1.0])
    with pytest.raises(ValueError, match="n_segments"):
        thesis_coefficient(0)
    with pytest.raises(ValueError, match="same length"):
        lamina_joint_stiffness("analytic", 55e9, [0.1, 0.1], [0.1], [1.0])


@pytest.mark.parametrize("law", sorted(LINEAR_IN_E))
@pytest.mark.parametrize("factor", [2.0, 1.37, 0.41])
def test_every_law_declared_linear_in_e_is(law, factor):
    # k = E·(geometry term): k(factor·E) = factor·k(E), on a lamina whose width, thickness
    # and segment lengths all vary (what the rescaling of a chain to another modulus relies on)
    widths, thick, lengths = [0.06, 0.05, 0.045, 0.04], [0.009, 0.007, 0.005, 0.004], [0.03, 0.025, 0.02, 0.035]
    k = lamina_joint_stiffness(law, 55e9, widths, thick, lengths)
    k_scaled = lamina_joint_stiffness(law, factor * 55e9, widths, thick, lengths)
    np.testing.assert_allclose(k_scaled, factor * k, rtol=1e-12, atol=0.0)


def test_every_law_is_declared_linear_in_e():
    # the shipped laws are all k = E·(geometry term); a law left out of LINEAR_IN_E is refused
    # by the rescaling, naming it
    assert LINEAR_IN_E == set(LAWS)
    for law in LAWS:
        assert check_linear_in_e(law) == law
    with pytest.raises(ValueError, match="law.*allowed: analytic, fey-miller"):
        check_linear_in_e("euler")
