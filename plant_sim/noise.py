"""Sensor noise on the measured pose, applied where the plant publishes it.

``x_meas = eta + std * n`` with ``n`` a counter-based standard normal draw of (seed, step,
row, channel) (:func:`plant_sim.counter_rng.gaussian`): the engine and the ROS plant node add
the same noise to the same step. ``std`` (5,) is in m for x, y, z and rad for theta, psi.
"""

from __future__ import annotations

import numpy as np

from plant_sim.counter_rng import STREAM_NOISE, gaussian
from plant_sim.jit import kernel

__all__ = ["measure"]


@kernel
def measure(eta: np.ndarray, std: np.ndarray, seed: int, row_id: int, k: int,
            out: np.ndarray) -> None:
    """``out = eta + std * n_k`` (m, rad); exactly ``eta`` where ``std`` is 0."""
    for j in range(5):
        if std[j] > 0.0:
            out[j] = eta[j] + std[j] * gaussian(seed, STREAM_NOISE, k, row_id, j)
        else:
            out[j] = eta[j]
