"""The signed power ``sig^p(a) = |a|^p sgn(a)`` of Section 2.1, element-wise."""

from __future__ import annotations

import numpy as np

__all__ = ["sig"]


def sig(a: np.ndarray, p: float | np.ndarray) -> np.ndarray:
    """Return ``|a|**p * sign(a)`` element-wise (``sig^p`` in the paper; 0 at a = 0)."""
    return np.power(np.abs(a), p) * np.sign(a)
