"""The controller -> plant link: the one place where messages are lost or delayed.

A :class:`Link` is seeded, so a lossy run is reproducible. Messages sent at step k are
offered in a fixed order (follower row, then channel); each is dropped with probability
``drop_probability``; survivors are delivered ``delay_steps`` steps later.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["Link"]


@dataclass
class Link:
    """Seeded Bernoulli loss plus a fixed delay (steps) on controller -> plant messages."""

    drop_probability: float = 0.0
    delay_steps: int = 0
    seed: int = 0
    offered: int = 0
    dropped: int = 0
    _rng: np.random.Generator = field(init=False, repr=False)
    _queue: deque[tuple[int, Any]] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._rng = np.random.default_rng(self.seed)
        self._queue = deque()

    @property
    def ideal(self) -> bool:
        """True when the link neither drops nor delays."""
        return self.drop_probability == 0.0 and self.delay_steps == 0

    def offer(self, step: int, message: Any) -> None:
        """A message sent at ``step``; it is dropped or queued for delivery."""
        self.offered += 1
        if self.drop_probability > 0.0 and self._rng.random() < self.drop_probability:
            self.dropped += 1
            return
        self._queue.append((step + self.delay_steps, message))

    def deliver(self, step: int) -> list[Any]:
        """Messages due at ``step`` (in the order they were offered)."""
        out = []
        while self._queue and self._queue[0][0] <= step:
            out.append(self._queue.popleft()[1])
        return out
