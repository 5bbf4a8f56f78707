"""The exponents of RSDASO's signed powers, Eq. (11), without the kernels: the configuration's
rules check them (``0 < a_i < 1 < b_i``) in processes that load no compiler."""

from __future__ import annotations

__all__ = ["exponents"]


def exponents(a_bar: float, b_bar: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """``a_i = i a_bar - (i-1)``, ``b_i = i b_bar - (i-1)`` for i = 1, 2, 3 (Eq. (11))."""
    a = tuple(i * a_bar - (i - 1) for i in (1, 2, 3))
    b = tuple(i * b_bar - (i - 1) for i in (1, 2, 3))
    return a, b
