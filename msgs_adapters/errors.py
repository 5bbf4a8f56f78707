"""The error a decoder raises for a message that must not be used."""

from __future__ import annotations

__all__ = ["BadMessageError"]


class BadMessageError(ValueError):
    """A received message is malformed or non-finite; ``reason`` says why in a few words;
    ``step`` is the step its stamp names, when the stamp itself was readable."""

    def __init__(self, topic_kind: str, reason: str, step: int | None = None) -> None:
        self.topic_kind, self.reason, self.step = topic_kind, reason, step
        super().__init__(f"{topic_kind}: {reason}")
