"""Per-step buffers: messages are matched by step (stamp), never by arrival order."""

from __future__ import annotations

from typing import Any, Generic, TypeVar

from msgs_adapters import BadMessageError

__all__ = ["StepInbox"]

T = TypeVar("T")


class StepInbox(Generic[T]):
    """Values keyed by step. Only steps in ``[next, next + window]`` are accepted: an older
    stamp is *from the past*, a later one *from the future*, a second value for a step is a
    duplicate; all three are refused (:class:`BadMessageError`)."""

    def __init__(self, kind: str, window: int = 2) -> None:
        self.kind, self.window = kind, window
        self.next = 0
        self._items: dict[int, T] = {}
        self.last: T | None = None  # the last value taken (the last good one)
        self.refused: dict[int, float] = {}  # step -> when a message for it was refused
        self.refused_reason: dict[int, str] = {}  # step -> why (the first refusal)

    def admit(self, step: int) -> None:
        """Raise :class:`BadMessageError` if a value for ``step`` would be refused (called by
        decoders before they update per-stream state such as the yaw unwrapper)."""
        if step < self.next:
            raise BadMessageError(self.kind, f"stamp from the past (step {step} < {self.next})")
        if step > self.next + self.window:
            raise BadMessageError(self.kind, f"stamp from the future (step {step} > "
                                  f"{self.next + self.window})")
        if step in self._items:
            raise BadMessageError(self.kind, f"duplicate for step {step}")

    def put(self, step: int, value: T) -> None:
        self.admit(step)
        self._items[step] = value

    def has(self, step: int) -> bool:
        return step in self._items

    def take(self, step: int) -> T:
        """Remove and return the value of ``step``; later steps are expected from now on."""
        value = self._items.pop(step)
        self.next = step + 1
        self.last = value
        if self.refused:  # (almost always empty: nothing to rebuild)
            self.refused = {k: t for k, t in self.refused.items() if k > step}
        if self.refused_reason:
            self.refused_reason = {k: r for k, r in self.refused_reason.items() if k > step}
        return value

    def substitute_due(self, step: int, now: float, grace: float) -> bool:
        """True when ``step`` is awaited, its only message so far was refused more than
        ``grace`` seconds ago, and there is a last good value to hold instead."""
        t = self.refused.get(step)
        return (t is not None and step == self.next and step not in self._items
                and self.last is not None and now - t > grace)

    def cannot_substitute(self, step: int, now: float, grace: float) -> bool:
        """True when ``step`` is awaited, its only message so far was refused more than
        ``grace`` seconds ago, and there is no earlier good value to hold instead (the first
        step): the step can never complete."""
        t = self.refused.get(step)
        return (t is not None and step == self.next and step not in self._items
                and self.last is None and now - t > grace)

    def skip_to(self, step: int) -> None:
        """Nothing is expected before ``step`` any more (a step without a message)."""
        self.next = max(self.next, step)
        for k in [k for k in self._items if k < step]:
            del self._items[k]

    def peek(self, step: int) -> T | None:
        return self._items.get(step)

    def __repr__(self) -> str:
        return f"StepInbox({self.kind}, next={self.next}, have={sorted(self._items)})"

    @staticmethod
    def missing(inboxes: dict[str, StepInbox[Any]], steps: dict[str, int]) -> list[str]:
        """Names of inboxes that do not yet hold their step."""
        return [f"{name} step {steps[name]}" for name, box in inboxes.items()
                if not box.has(steps[name])]
