"""Theorem 1's bound: the Lyapunov solver and the bound's known structure."""

from __future__ import annotations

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


def test_bound_for_the_paper_gains() -> None:
    b = theorem1_bound((11.0, 26.0, 16.0), (11.0, 26.0, 16.0), 0.8, 1.2)
    assert b.theta == pytest.approx(0.2) and b.sigma == pytest.approx(0.2)
    assert b.omega == pytest.approx(b.eig_xi2[0])
    # lambda_max reading is larger: chi uses lambda_max >= lambda_min
    assert 0 < b.printed_s < b.derivation_s
    lmax = b.eig_xi1[1]
    expected = lmax**0.2 / ((1 / lmax) * 0.2) + 1 / ((1 / lmax) * 0.2 * b.omega**0.2)
    assert b.derivation_s == pytest.approx(expected)
