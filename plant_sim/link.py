"""The controller -> plant link: the one place where messages are lost or delayed.

Each message is dropped with probability ``drop_probability`` by a counter-based draw
(:func:`plant_sim.counter_rng.uniform` of the seed, the step it was sent at, the vehicle's row
and the channel: :data:`WRENCH_SLOT` for a wrench), so the decision does not depend on the
order in which messages are offered: the engine, a batch row and the ROS plant node drop the
same messages. Survivors are delivered ``delay_steps`` steps later, before that step's
integration. A row's pending messages live in a ring of ``delay_steps + 1`` slots: the one
sent at step k sits in slot ``(k + delay) mod (delay + 1)`` and is delivered at step k + delay.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from plant_sim.counter_rng import STREAM_LINK, uniform
from plant_sim.jit import kernel

__all__ = ["WRENCH_SLOT", "Link", "link_deliver", "link_offer", "wrench_lost"]

#: The channel coordinate of a whole-wrench message in the drop draw.
WRENCH_SLOT = 5


@dataclass(frozen=True)
class Link:
    """Seeded Bernoulli loss plus a fixed delay (steps) on controller -> plant messages."""

    drop_probability: float = 0.0
    delay_steps: int = 0
    seed: int = 0

    @property
    def ideal(self) -> bool:
        """True when the link neither drops nor delays."""
        return self.drop_probability == 0.0 and self.delay_steps == 0


@kernel
def wrench_lost(drop_p: float, seed: int, row_id: int, k: int) -> bool:
    """Whether the link drops the whole wrench sent at step k by row ``row_id``: the draw
    :func:`link_offer` makes (the controller's resend reads it as the missing receipt)."""
    return drop_p > 0.0 and uniform(seed, STREAM_LINK, k, row_id, WRENCH_SLOT) < drop_p


@kernel
def link_offer(drop_p: float, delay: int, seed: int, row_id: int, k: int, values: np.ndarray,
               mask: np.ndarray, whole: bool, ring_val: np.ndarray, ring_mask: np.ndarray,
               counters: np.ndarray) -> None:
    """Offer what a controller sent at step k: the whole wrench (``whole``, mask all True) or
    the channels where ``mask`` is True. ``counters`` = (offered, dropped)."""
    slot = (k + delay) % (delay + 1)
    if whole:
        counters[0] += 1
        if wrench_lost(drop_p, seed, row_id, k):
            counters[1] += 1
            return
        for j in range(5):
            ring_val[slot, j] = values[j]
            ring_mask[slot, j] = True
        return
    for j in range(5):
        if mask[j]:
            counters[0] += 1
            if drop_p > 0.0 and uniform(seed, STREAM_LINK, k, row_id, j) < drop_p:
                counters[1] += 1
                continue
            ring_val[slot, j] = values[j]
            ring_mask[slot, j] = True


@kernel
def link_deliver(delay: int, k: int, whole: bool, ring_val: np.ndarray, ring_mask: np.ndarray,
                 held: np.ndarray) -> int:
    """Apply the messages due at step k to the plant's ``held`` input; return how many."""
    slot = k % (delay + 1)
    n = 0
    for j in range(5):
        if ring_mask[slot, j]:
            held[j] = ring_val[slot, j]
            ring_mask[slot, j] = False
            n += 1
    if whole and n > 0:
        return 1
    return n
