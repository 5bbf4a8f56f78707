"""Unknown external disturbances acting on the vehicles (body frame), Section 4.

A disturbance is a constant plus sinusoids, per channel j (N for surge, sway, heave; N m for
pitch and yaw)::

    psi_d,j(t) = c_j + sum_f ( A_sin[f, j] sin(w_f t) + A_cos[f, j] cos(w_f t) )

The paper's (Section 4)::

    psi_d1 = 5.5 sin(0.01t) + 4.5 sin(0.2t)     psi_d2 = 4.5 + 3.0 sin(0.02t)
    psi_d3 = 3.5 sin(0.01t) + 5.5 sin(0.1t)     psi_d4 = 5 + 2.0 cos(0.01t)
    psi_d5 = 2.0 sin(0.01t) + 2

A scale factor multiplies every coefficient and a phase shift of a sinusoid moves weight
between its ``A_sin`` and ``A_cos`` (:meth:`Disturbance.with_phases`), so a Monte Carlo draw is a
new set of coefficients on the same frequencies. The kernels take the sines and cosines of the
frequencies at a time (:func:`trig_at`, computed once per time for every vehicle) and the
coefficients of one vehicle.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from plant_sim.jit import inline_kernel

__all__ = ["Disturbance", "disturbance_from_trig", "paper_disturbance", "trig_at",
           "zero_disturbance"]


@inline_kernel
def trig_at(freqs: np.ndarray, t: float, out: np.ndarray) -> None:
    """``out[f] = (sin(w_f t), cos(w_f t))`` for every frequency (rad/s) at time t (s)."""
    for f in range(freqs.shape[0]):
        wt = freqs[f] * t
        out[f, 0] = np.sin(wt)
        out[f, 1] = np.cos(wt)


@inline_kernel
def disturbance_from_trig(const: np.ndarray, a_sin: np.ndarray, a_cos: np.ndarray,
                          trig: np.ndarray, out: np.ndarray) -> None:
    """``out_j = c_j + sum_f (A_sin[f, j] sin_f + A_cos[f, j] cos_f)`` (N, N m)."""
    for j in range(5):
        acc = const[j]
        for f in range(trig.shape[0]):
            if a_sin[f, j] != 0.0:
                acc += a_sin[f, j] * trig[f, 0]
            if a_cos[f, j] != 0.0:
                acc += a_cos[f, j] * trig[f, 1]
        out[j] = acc


@dataclass(frozen=True)
class Disturbance:
    """A constant-plus-sinusoids disturbance (body frame). ``freqs`` (F,) rad/s;
    ``const`` (5,), ``a_sin`` and ``a_cos`` (F, 5): N for channels 1-3, N m for 4-5."""

    freqs: np.ndarray = field(default_factory=lambda: np.zeros(0))
    const: np.ndarray = field(default_factory=lambda: np.zeros(5))
    a_sin: np.ndarray = field(default_factory=lambda: np.zeros((0, 5)))
    a_cos: np.ndarray = field(default_factory=lambda: np.zeros((0, 5)))

    @staticmethod
    def paper() -> Disturbance:
        """Section 4's disturbance."""
        freqs = np.array([0.01, 0.2, 0.02, 0.1])
        a_sin = np.zeros((4, 5))
        a_cos = np.zeros((4, 5))
        a_sin[0, 0], a_sin[1, 0] = 5.5, 4.5  # psi_d1
        a_sin[2, 1] = 3.0  # psi_d2
        a_sin[0, 2], a_sin[3, 2] = 3.5, 5.5  # psi_d3
        a_cos[0, 3] = 2.0  # psi_d4
        a_sin[0, 4] = 2.0  # psi_d5
        return Disturbance(freqs, np.array([0.0, 4.5, 0.0, 5.0, 2.0]), a_sin, a_cos)

    def scaled(self, scale: float) -> Disturbance:
        """Every coefficient times ``scale`` (-)."""
        if scale == 1.0:
            return self
        return Disturbance(self.freqs, scale * self.const, scale * self.a_sin,
                           scale * self.a_cos)

    def with_phases(self, phases: np.ndarray) -> Disturbance:
        """Each sinusoid ``(f, j)`` shifted by ``phases[f, j]`` (rad): ``A sin(wt) + B cos(wt)``
        becomes ``A sin(wt + p) + B cos(wt + p)``."""
        c, s = np.cos(phases), np.sin(phases)
        return Disturbance(self.freqs, self.const, self.a_sin * c - self.a_cos * s,
                           self.a_sin * s + self.a_cos * c)

    def __call__(self, t: float) -> np.ndarray:
        """``psi_d(t)``, shape ``(5,)`` (N, N m)."""
        trig = np.empty((self.freqs.shape[0], 2))
        trig_at(self.freqs, float(t), trig)
        out = np.empty(5)
        disturbance_from_trig(self.const, self.a_sin, self.a_cos, trig, out)
        return out

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Disturbance) and all(
            np.array_equal(getattr(self, k), getattr(other, k))
            for k in ("freqs", "const", "a_sin", "a_cos"))

    def __hash__(self) -> int:
        return hash(tuple(np.concatenate([self.freqs, self.const, self.a_sin.ravel(),
                                          self.a_cos.ravel()])))


#: Section 4's disturbance, callable as ``paper_disturbance(t)``.
paper_disturbance = Disturbance.paper()
#: No disturbance.
zero_disturbance = Disturbance()
