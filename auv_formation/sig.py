"""The signed power ``sig^p(a) = |a|^p sgn(a)`` of Section 2.1.

Kernels take one scalar. :func:`log_abs` and :func:`sig_from_log` evaluate several exponents of
the same argument with one ``log`` and one ``exp`` each (the observer needs six per channel).
:func:`sig` is the array form, for analysis and tests (the kernels never call it).
"""

from __future__ import annotations

import numpy as np

from plant_sim.jit import inline_kernel

__all__ = ["TINY", "log_abs", "sgn", "sig", "sig_from_log", "sig_pow"]

#: Added to |a| inside log so that a = 0 gives exp(-690 p) -> 0 without a warning; below
#: 1e-300 it changes nothing representable.
TINY = 1e-300


@inline_kernel
def sgn(a: float) -> float:
    """sgn(a) in {-1, 0, 1} (0 at a = 0)."""
    if a > 0.0:
        return 1.0
    if a < 0.0:
        return -1.0
    return 0.0 * a  # 0, or NaN for NaN


@inline_kernel
def log_abs(a: float) -> float:
    """``log(|a| + TINY)``, shared by every exponent of :func:`sig_from_log`."""
    return np.log(np.abs(a) + TINY)


@inline_kernel
def sig_from_log(la: float, s: float, p: float) -> float:
    """``sig^p(a) = exp(p log|a|) sgn(a)`` given ``la = log_abs(a)`` and ``s = sgn(a)``."""
    return np.exp(p * la) * s


@inline_kernel
def sig_pow(a: float, p: float) -> float:
    """``sig^p(a) = |a|^p sgn(a)`` with a power (the baselines' form)."""
    return np.abs(a) ** p * sgn(a)


def sig(a: np.ndarray, p: float | np.ndarray) -> np.ndarray:
    """Return ``|a|**p * sign(a)`` element-wise (``sig^p`` in the paper; 0 at a = 0)."""
    return np.power(np.abs(a), p) * np.sign(a)
