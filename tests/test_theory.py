"""Theorem 1's bound: the Lyapunov solver and the bound against values derived by hand."""

from __future__ import annotations

from fractions import Fraction as Fr

import numpy as np
import pytest

from auv_formation.observers.rsdaso import hurwitz_matrix
from auv_formation.theory import lyapunov_solution, theorem1_bound


@pytest.mark.parametrize("gains", [(11.0, 26.0, 16.0), (3.0, 3.0, 1.0), (6.0, 11.0, 6.0)])
def test_lyapunov_solution_solves_the_equation(gains) -> None:
    N = hurwitz_matrix(*gains)
    Q = np.diag([1.0, 2.0, 3.0])
    X = lyapunov_solution(N, Q)
    np.testing.assert_allclose(X @ N + N.T @ X, -Q, atol=1e-9)
    np.testing.assert_allclose(X, X.T, atol=0)
    assert np.all(np.linalg.eigvalsh(X) > 0)


def test_lyapunov_of_minus_identity_is_half_q() -> None:
    Q = np.array([[2.0, 0.5], [0.5, 1.0]])
    np.testing.assert_allclose(lyapunov_solution(-np.eye(2), Q), Q / 2, atol=1e-12)


def test_bound_structure_for_the_paper_gains() -> None:
    b = theorem1_bound((11.0, 26.0, 16.0), (11.0, 26.0, 16.0), 0.8, 1.2)
    assert b.theta == pytest.approx(0.2) and b.sigma == pytest.approx(0.2)
    # lambda_max reading is larger: chi uses lambda_max >= lambda_min
    assert 0 < b.printed_s < b.derivation_s


# --- Theorem 1 against values derived without the project's code ---------------------------
#
# For N = [[-g1, 1, 0], [-g2, 0, 1], [-g3, 0, 0]] and Q = I, the six unknowns of the symmetric
# Xi in Xi N + N^T Xi = -I were solved by hand with exact rational arithmetic (and are checked
# below, exactly, in fractions). The T1 formula is then written out term by term.

#: Xi for the paper's gains (11, 26, 16) (poles -1, -2, -8)
XI_PAPER = [[Fr(21, 10), Fr(-1, 2), Fr(-3, 5)],
            [Fr(-1, 2), Fr(3, 5), Fr(-1, 2)],
            [Fr(-3, 5), Fr(-1, 2), Fr(191, 160)]]
#: Xi for the gains (6, 11, 6) (poles -1, -2, -3)
XI_SLOW = [[Fr(17, 10), Fr(-1, 2), Fr(-7, 10)],
           [Fr(-1, 2), Fr(7, 10), Fr(-1, 2)],
           [Fr(-7, 10), Fr(-1, 2), Fr(23, 15)]]


def _n_exact(g: tuple[int, int, int]) -> list[list[Fr]]:
    return [[Fr(-g[0]), Fr(1), Fr(0)], [Fr(-g[1]), Fr(0), Fr(1)], [Fr(-g[2]), Fr(0), Fr(0)]]


@pytest.mark.parametrize(("g", "xi"), [((11, 26, 16), XI_PAPER), ((6, 11, 6), XI_SLOW)])
def test_hand_solutions_solve_the_lyapunov_equation_exactly(g, xi) -> None:
    N = _n_exact(g)
    for i in range(3):
        for j in range(3):
            lhs = sum(xi[i][k] * N[k][j] + N[k][i] * xi[k][j] for k in range(3))
            assert lhs == (-1 if i == j else 0), (i, j, lhs)
    got = lyapunov_solution(hurwitz_matrix(*map(float, g)), np.eye(3))
    np.testing.assert_allclose(got, np.array(xi, dtype=float), rtol=1e-12, atol=1e-12)


def _t1_by_hand(xi1: list[list[Fr]], xi2: list[list[Fr]], a_bar: float, b_bar: float,
                q: float) -> tuple[float, float, float]:
    """(printed, derivation, omega) of Theorem 1 for Q1 = Q2 = q I, with Xi = q Xi(I)."""
    l1 = np.linalg.eigvalsh(q * np.array(xi1, dtype=float))
    l2 = np.linalg.eigvalsh(q * np.array(xi2, dtype=float))
    theta, sig = 1.0 - a_bar, b_bar - 1.0
    omega = l2[0]  # the largest omega allowed, 0 < omega <= lambda_min(Xi2)
    # as printed: chi_i = lambda_min(Q_i) / lambda_min(Xi_i)
    printed = l1[2] ** theta / ((q / l1[0]) * theta) + 1.0 / ((q / l2[0]) * sig * omega ** sig)
    # as the Lyapunov argument needs: chi_i = lambda_min(Q_i) / lambda_max(Xi_i)
    deriv = l1[2] ** theta / ((q / l1[2]) * theta) + 1.0 / ((q / l2[2]) * sig * omega ** sig)
    return printed, deriv, omega


def test_bound_for_the_paper_gains_by_hand() -> None:
    """mu = eps: Xi1 = Xi2, eigenvalues 0.047889, 1.414294, 2.431567; theta = sigma = 0.2:
    derivation = 2.431567^1.2 / 0.2 + 2.431567 / (0.2 * 0.047889^0.2)."""
    b = theorem1_bound((11.0, 26.0, 16.0), (11.0, 26.0, 16.0), 0.8, 1.2)
    printed, deriv, omega = _t1_by_hand(XI_PAPER, XI_PAPER, 0.8, 1.2, 1.0)
    assert b.derivation_s == pytest.approx(deriv, rel=1e-12)
    assert b.printed_s == pytest.approx(printed, rel=1e-12)
    assert b.omega == pytest.approx(omega, rel=1e-12) == pytest.approx(0.0478888, rel=1e-5)
    assert b.derivation_s == pytest.approx(2.4315669**1.2 / 0.2
                                           + 2.4315669 / (0.2 * 0.0478888**0.2), rel=1e-6)


@pytest.mark.parametrize(("mu", "eps", "a_bar", "b_bar", "q"), [
    ((11, 26, 16), (6, 11, 6), 0.8, 1.2, 1.0),
    ((6, 11, 6), (11, 26, 16), 0.8, 1.2, 1.0),
    ((11, 26, 16), (6, 11, 6), 0.7, 1.25, 1.0),
    ((6, 11, 6), (11, 26, 16), 0.9, 1.4, 2.5),
])
def test_bound_with_different_observer_gains_by_hand(mu, eps, a_bar, b_bar, q) -> None:
    """mu != eps, so Xi1 != Xi2 and each chi takes its own matrix; theta != sigma and Q != I
    in some cases, so swapping any two of them changes the value."""
    xi = {(11, 26, 16): XI_PAPER, (6, 11, 6): XI_SLOW}
    b = theorem1_bound(tuple(map(float, mu)), tuple(map(float, eps)), a_bar, b_bar, q_scale=q)
    printed, deriv, omega = _t1_by_hand(xi[mu], xi[eps], a_bar, b_bar, q)
    assert b.derivation_s == pytest.approx(deriv, rel=1e-12)
    assert b.printed_s == pytest.approx(printed, rel=1e-12)
    assert b.omega == pytest.approx(omega, rel=1e-12)
    assert b.theta == pytest.approx(1 - a_bar) and b.sigma == pytest.approx(b_bar - 1)
    assert b.q_scale == q
    l1 = np.linalg.eigvalsh(q * np.array(xi[mu], dtype=float))
    l2 = np.linalg.eigvalsh(q * np.array(xi[eps], dtype=float))
    np.testing.assert_allclose(b.eig_xi1, (l1[0], l1[2]), rtol=1e-12)
    np.testing.assert_allclose(b.eig_xi2, (l2[0], l2[2]), rtol=1e-12)
