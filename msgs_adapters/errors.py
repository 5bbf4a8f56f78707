"""The error a decoder raises for a message that must not be used."""

from __future__ import annotations

__all__ = ["BadMessageError"]


class BadMessageError(ValueError):
    """A received message is malformed or non-finite; ``reason`` says why in a few words."""

    def __init__(self, topic_kind: str, reason: str) -> None:
        self.topic_kind, self.reason = topic_kind, reason
        super().__init__(f"{topic_kind}: {reason}")
