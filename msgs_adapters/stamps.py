"""Simulated-time stamps: step k <-> builtin_interfaces/Time, exact in integer nanoseconds."""

from __future__ import annotations

from builtin_interfaces.msg import Time

from msgs_adapters.errors import BadMessageError

__all__ = ["ns_to_step", "stamp_ns", "step_stamp"]

NS = 1_000_000_000


def step_stamp(step: int, dt_ns: int, out: Time | None = None) -> Time:
    """The stamp of step ``step``: ``t_k = k dt`` (written into ``out`` if given)."""
    ns = step * dt_ns
    t = out if out is not None else Time()
    t.sec, t.nanosec = divmod(ns, NS)
    return t


def stamp_ns(stamp: Time) -> int:
    """Nanoseconds of a stamp."""
    return stamp.sec * NS + stamp.nanosec


def ns_to_step(ns: int, dt_ns: int, kind: str = "stamp") -> int:
    """Step index of a stamp; a stamp between steps or before t_0 is a :class:`BadMessageError`."""
    k, rem = divmod(ns, dt_ns)
    if rem or k < 0:
        raise BadMessageError(kind, f"stamp {ns} ns is not a step of {dt_ns} ns")
    return k
