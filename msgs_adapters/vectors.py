"""Float arrays <-> message sequence fields, with the checks every decoder shares."""

from __future__ import annotations

import array

import numpy as np

from msgs_adapters.errors import BadMessageError

__all__ = ["checked", "floats", "to_seq"]


def to_seq(values: np.ndarray) -> array.array:
    """A float64 ``array.array`` (what rclpy stores for ``float64[]``), copied from numpy."""
    out = array.array("d")
    out.frombytes(np.ascontiguousarray(values, dtype=np.float64).tobytes())
    return out


def floats(values: np.ndarray) -> list[float]:
    """The values of a float vector as Python floats, each what ``float(values[i])`` gives
    (one conversion instead of one numpy scalar per element)."""
    return np.asarray(values, dtype=np.float64).tolist()


def checked(seq: object, n: int, kind: str, field: str) -> np.ndarray:
    """``seq`` as a float array of length ``n``, finite, else :class:`BadMessageError`."""
    if isinstance(seq, array.array) and seq.typecode == "d":
        arr = np.frombuffer(seq, dtype=np.float64).copy()
    else:
        arr = np.array(seq, dtype=np.float64).ravel()
    if arr.shape != (n,):
        raise BadMessageError(kind, f"{field} has {arr.size} values, expected {n}")
    if not np.isfinite(arr).all():
        raise BadMessageError(kind, f"{field} is not finite")
    return arr
