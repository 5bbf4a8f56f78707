"""Theorem 1's fixed-time bound T1 on the RSDASO estimation error, evaluated with numpy.

The paper prints (its minus signs and fraction bars lost in the public text)::

    T1 <= lambda_max^theta(Xi1) / (chi1 theta) + 1 / (chi2 sigma omega^sigma)
    chi1 = lambda_min(Q1) / lambda_min(Xi1),   chi2 = lambda_min(Q2) / lambda_min(Xi2)
    theta = 1 - a_bar,   sigma = b_bar - 1,    0 < omega <= lambda_min(Xi2)
    Xi1 N1 + N1^T Xi1 = -Q1,   Xi2 N2 + N2^T Xi2 = -Q2

(the paper writes ``theta`` as a script theta and ``b_bar`` as ``beta_bar``). The bound
follows Basin et al.'s bi-homogeneous argument (the paper's ref. [36]): with
``V = xi^T Xi xi`` one has ``xi^T Q xi >= lambda_min(Q) / lambda_max(Xi) V``, so the rate
constant that the derivation supports is ``lambda_min(Q) / lambda_max(Xi)``; the printed
``lambda_min(Xi)`` in the denominator is either a typo or lost in extraction. Both are
evaluated here (``printed`` and ``derivation``) and the report states which is which.

Choices (the paper gives none): ``Q1 = Q2 = I`` and ``omega = lambda_min(Xi2)`` (the largest
value allowed, which gives the smallest bound). The bound depends on the scale of ``Q``
(``Xi`` scales with ``Q`` but ``lambda_max(Xi)^theta`` does not cancel), so it is a bound for
this choice, not a property of the observer alone. It is a continuous-time statement about
exact convergence; an explicit-Euler observer at ``dt`` with ``gamma sgn`` only reaches a
band of size ~``gamma dt``, so measured settling times are to a band (see the report).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from auv_formation.observers.rsdaso import hurwitz_matrix

__all__ = ["T1Bound", "lyapunov_solution", "theorem1_bound"]


def lyapunov_solution(N: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Solve ``Xi N + N^T Xi = -Q`` for symmetric ``Xi`` (Kronecker form, no scipy).

    With column-major ``vec``: ``vec(Xi N) = (N^T kron I) vec(Xi)`` and
    ``vec(N^T Xi) = (I kron N^T) vec(Xi)``.

    Parameters
    ----------
    N : (n, n) array, Hurwitz.
    Q : (n, n) symmetric positive definite array.

    Returns
    -------
    (n, n) array, symmetric positive definite when ``N`` is Hurwitz.
    """
    n = N.shape[0]
    eye = np.eye(n)
    A = np.kron(N.T, eye) + np.kron(eye, N.T)
    xi = np.linalg.solve(A, -Q.reshape(-1, order="F")).reshape((n, n), order="F")
    return 0.5 * (xi + xi.T)


@dataclass(frozen=True)
class T1Bound:
    """Theorem 1 evaluated for one choice of ``Q`` and ``omega`` (all times in s)."""

    printed_s: float  # with chi = lambda_min(Q) / lambda_min(Xi), as printed
    derivation_s: float  # with chi = lambda_min(Q) / lambda_max(Xi), as the proof needs
    theta: float  # 1 - a_bar (-)
    sigma: float  # b_bar - 1 (-)
    omega: float  # chosen = lambda_min(Xi2) (-)
    eig_xi1: tuple[float, float]  # (lambda_min, lambda_max) of Xi1
    eig_xi2: tuple[float, float]  # (lambda_min, lambda_max) of Xi2
    q_scale: float  # Q1 = Q2 = q_scale * I


def _terms(xi1: np.ndarray, xi2: np.ndarray, q: float, theta: float, sigma: float,
           omega: float, use_max: bool) -> float:
    l1 = np.linalg.eigvalsh(xi1)
    l2 = np.linalg.eigvalsh(xi2)
    chi1 = q / (l1[-1] if use_max else l1[0])
    chi2 = q / (l2[-1] if use_max else l2[0])
    return float(l1[-1] ** theta / (chi1 * theta) + 1.0 / (chi2 * sigma * omega**sigma))


def theorem1_bound(mu: tuple[float, float, float], eps: tuple[float, float, float],
                   a_bar: float, b_bar: float, q_scale: float = 1.0) -> T1Bound:
    """Theorem 1's bound T1 (s) for the RSDASO gains.

    Parameters
    ----------
    mu, eps : gains of Eq. (11) forming ``N1`` and ``N2`` (must be Hurwitz).
    a_bar : in (0, 1); b_bar : > 1 (exponent parameters of Eq. (11)).
    q_scale : ``Q1 = Q2 = q_scale * I``.
    """
    Q = q_scale * np.eye(3)
    xi1 = lyapunov_solution(hurwitz_matrix(*mu), Q)
    xi2 = lyapunov_solution(hurwitz_matrix(*eps), Q)
    theta, sigma = 1.0 - a_bar, b_bar - 1.0
    l1, l2 = np.linalg.eigvalsh(xi1), np.linalg.eigvalsh(xi2)
    omega = float(l2[0])
    return T1Bound(
        printed_s=_terms(xi1, xi2, q_scale, theta, sigma, omega, use_max=False),
        derivation_s=_terms(xi1, xi2, q_scale, theta, sigma, omega, use_max=True),
        theta=theta, sigma=sigma, omega=omega,
        eig_xi1=(float(l1[0]), float(l1[-1])), eig_xi2=(float(l2[0]), float(l2[-1])),
        q_scale=q_scale,
    )
