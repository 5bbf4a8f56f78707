"""The record of a run: named, preallocated arrays (never grown inside the loop)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["SIGNALS", "SimResult", "Violation"]

#: Per-step signals of shape (K, N, 5) recorded by the engine (values at t_k, k = 0..K-1).
#: ``e1`` is the error (18) the law sees (from the measured pose, or x_hat); ``e1_true`` the
#: plant's true pose error ``eta - x0 + P`` (m, rad), which differs from it by the sensor noise.
SIGNALS: tuple[str, ...] = (
    "x_hat", "v_hat", "d_hat", "x_tilde", "e1", "e2", "v_d", "u_bar", "varpi", "u_eq", "tau",
    "e1_true",
)


@dataclass(frozen=True)
class Violation:
    """A barrier crossing: follower, channel, which error (1 or 2), step and time (s)."""

    follower: str
    channel: int
    error: int
    step: int
    t: float
    value: float
    kappa: float
    #: (d(t), kappa1 - D) when what was left is the law's governed bound on e1' = e1 - d
    #: while the reference governor runs (docs/choices.md, "Thrusters"), not kappa1 itself
    governed: tuple[float, float] | None = None

    def describe(self) -> str:
        at = f"at t = {self.t:.2f} s (step {self.step})"
        if self.governed is not None:
            d, bound = self.governed
            return (f"governed bound left: follower {self.follower} channel {self.channel + 1} "
                    f"|e1 - d| = {abs(self.value - d):.4g} >= kappa1 - D = {bound:.4g}, the "
                    f"law's bound while the governor runs (|e1| = {abs(self.value):.4g} < "
                    f"kappa1 = {self.kappa:g}) {at}")
        return (f"barrier crossed: follower {self.follower} channel {self.channel + 1} "
                f"|e{self.error}| = {abs(self.value):.4g} >= kappa{self.error} = {self.kappa:g} "
                f"{at}")


@dataclass
class SimResult:
    """Arrays of one run.

    ``t`` (K+1,), ``eta`` and ``sigma`` (K+1, N, 5) are the plant states at t_0..t_K;
    ``fired`` and ``relative`` (K, N, 5) the trigger outcome per step and channel; ``sent``
    (K, N) a wrench message at that step; and each name in :data:`SIGNALS` a (K, N, 5) array.
    ``steps_done`` < K when the run stopped early (see ``stop_reason``).
    """

    names: tuple[str, ...]
    dt: float
    t: np.ndarray
    eta: np.ndarray
    sigma: np.ndarray
    fired: np.ndarray
    relative: np.ndarray
    sent: np.ndarray
    signals: dict[str, np.ndarray]
    kappa1: np.ndarray  # (N, 5)
    kappa2: np.ndarray  # (N, 5)
    trigger: str
    observer: str
    transport: str
    steps_done: int = 0
    stop_reason: str | None = None
    violations: list[Violation] = field(default_factory=list)
    wall_s: float = 0.0
    #: per group (scenario of a batch): steps run and why it stopped (None: it did not)
    group_steps_done: list[int] = field(default_factory=list)
    group_stop_reasons: list[str | None] = field(default_factory=list)
    link_offered: int = 0  # messages offered to the controller -> plant link
    link_dropped: int = 0  # of which dropped
    delivered: np.ndarray | None = None  # (N,) messages the plant applied, per follower

    @property
    def steps(self) -> int:
        return self.fired.shape[0]

    def __getattr__(self, name: str) -> np.ndarray:
        signals = self.__dict__.get("signals", {})
        if name in signals:
            return signals[name]
        raise AttributeError(name)

    def truncated(self) -> SimResult:
        """A view holding only the steps that ran."""
        k = self.steps_done
        return SimResult(
            names=self.names, dt=self.dt, t=self.t[: k + 1], eta=self.eta[: k + 1],
            sigma=self.sigma[: k + 1], fired=self.fired[:k], relative=self.relative[:k],
            sent=self.sent[:k], signals={n: a[:k] for n, a in self.signals.items()},
            kappa1=self.kappa1, kappa2=self.kappa2, trigger=self.trigger,
            observer=self.observer, transport=self.transport, steps_done=k,
            stop_reason=self.stop_reason, violations=self.violations, wall_s=self.wall_s,
            group_steps_done=self.group_steps_done, group_stop_reasons=self.group_stop_reasons,
            link_offered=self.link_offered, link_dropped=self.link_dropped,
            delivered=self.delivered,
        )
