"""The signed power ``sig^p(a) = |a|^p sgn(a)`` of Section 2.1, element-wise.

:func:`sig_powers` evaluates several exponents of the same argument with one ``log`` and one
batched ``exp`` (the observer and controller need up to six per step); it equals :func:`sig`
to rounding (the tests hold them to 1e-12 relative).
"""

from __future__ import annotations

import numpy as np

__all__ = ["TINY", "sig", "sig_powers"]

#: Added to |a| inside log so that a = 0 gives exp(-inf * p) -> 0 without a warning; below
#: 1e-300 it changes nothing representable.
TINY = 1e-300


def sig(a: np.ndarray, p: float | np.ndarray) -> np.ndarray:
    """Return ``|a|**p * sign(a)`` element-wise (``sig^p`` in the paper; 0 at a = 0)."""
    return np.power(np.abs(a), p) * np.sign(a)


def sig_powers(a: np.ndarray, exponents: np.ndarray) -> np.ndarray:
    """``sig^p(a)`` for every ``p`` in ``exponents`` (k,): shape ``(k, *a.shape)``."""
    return np.exp(exponents.reshape((-1,) + (1,) * a.ndim) * np.log(np.abs(a) + TINY)) * \
        np.sign(a)
