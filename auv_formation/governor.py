"""The saturation-aware law's kernel: the governed reference at time t (docs/choices.md,
"Thrusters"). The plan it follows (durations, peaks, the packed arrays, the feasibility
check) is computed once per scenario in plain Python, :mod:`auv_formation.governor_plan`;
this module holds only what runs at every step, so changing the plan recompiles nothing.

The governed reference is ``x_r = x_0 - P + d(t)`` with, per channel, the quintic d(t) of
duration T that starts at the law's initial error and rate and ends at rest; its equations,
the duration and the law's bound ``kappa1 - D`` are written once, in
:mod:`auv_formation.governor_plan`. ``d0``, ``v0`` and ``T`` per channel are in the packed
thruster array (rows ``A_GOV_D0``, ``A_GOV_V0``, ``A_GOV_T`` of
:func:`plant_sim.thrusters.pack`).
"""

from __future__ import annotations

import numpy as np

from plant_sim.jit import kernel
from plant_sim.thrusters import A_GOV_D0, A_GOV_T, A_GOV_V0, A_INFO, I_LAW, LAW_GOVERNOR

__all__ = ["governed_reference", "no_governor"]


@kernel
def governed_reference(act: np.ndarray, t: float, x0: np.ndarray, x0d: np.ndarray,
                       x0dd: np.ndarray, ref: np.ndarray, d: np.ndarray) -> bool:
    """The governed reference at time t (s): ``ref`` rows x0 + d, x0_dot + d_dot,
    x0_ddot + d_ddot, and ``d`` (5,); returns whether the governor is still running (any
    channel with t < T). Without the governor (clip law) ``ref`` is the leader's."""
    on = False
    gov = act[A_INFO, I_LAW] == LAW_GOVERNOR
    for j in range(5):
        T = act[A_GOV_T, j] if gov else 0.0
        dj, ddj, dddj = 0.0, 0.0, 0.0
        if t < T:
            on = True
            s = t / T
            s2 = s * s
            s3 = s2 * s
            s4 = s3 * s
            s5 = s4 * s
            d0, v0 = act[A_GOV_D0, j], act[A_GOV_V0, j]
            dj = d0 * (1 - 10 * s3 + 15 * s4 - 6 * s5) + v0 * T * (s - 6 * s3 + 8 * s4 - 3 * s5)
            ddj = d0 * (-30 * s2 + 60 * s3 - 30 * s4) / T + v0 * (1 - 18 * s2 + 32 * s3
                                                                    - 15 * s4)
            dddj = d0 * (-60 * s + 180 * s2 - 120 * s3) / (T * T) + v0 * (
                -36 * s + 96 * s2 - 60 * s3) / T
        d[j] = dj
        ref[0, j] = x0[j] + dj
        ref[1, j] = x0d[j] + ddj
        ref[2, j] = x0dd[j] + dddj
    return on


@kernel
def no_governor(act: np.ndarray, t: float, x0: np.ndarray, x0d: np.ndarray, x0dd: np.ndarray,
                ref: np.ndarray, d: np.ndarray) -> bool:
    """:func:`governed_reference` where there are no thrusters (so no governor): never called
    (a stand-in in the twins of :func:`plant_sim.jit.swapped`)."""
    return False
