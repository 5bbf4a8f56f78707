"""Unknown external disturbances acting on the vehicles (body frame), Section 4."""

from __future__ import annotations

import numpy as np

__all__ = ["paper_disturbance", "zero_disturbance"]


def paper_disturbance(t: float) -> np.ndarray:
    """Section 4 disturbance ``psi_d(t)`` [N, N, N, N m, N m], shape ``(5,)``.

    psi_d1 = 5.5 sin(0.01t) + 4.5 sin(0.2t)     psi_d2 = 4.5 + 3.0 sin(0.02t)
    psi_d3 = 3.5 sin(0.01t) + 5.5 sin(0.1t)     psi_d4 = 5 + 2.0 cos(0.01t)
    psi_d5 = 2.0 sin(0.01t) + 2
    """
    s01 = np.sin(0.01 * t)
    return np.array(
        [
            5.5 * s01 + 4.5 * np.sin(0.2 * t),
            4.5 + 3.0 * np.sin(0.02 * t),
            3.5 * s01 + 5.5 * np.sin(0.1 * t),
            5.0 + 2.0 * np.cos(0.01 * t),
            2.0 * s01 + 2.0,
        ]
    )


def zero_disturbance(t: float) -> np.ndarray:
    """No disturbance, shape ``(5,)``."""
    del t
    return np.zeros(5)
