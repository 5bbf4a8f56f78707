"""The controller's per-step acknowledgement as ``std_msgs/Float64MultiArray``.

It keeps the counted wrench topic event-only while telling the plant (lockstep) and the
observer (applied input) what happened at step k. ``data`` holds :data:`ACK_FIELDS` in order
(``layout.dim[0].label`` names them, so a bag is self-describing); integers are exact in
float64 up to 2^53.
"""

from __future__ import annotations

import array
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from rclpy.serialization import deserialize_message
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from msgs_adapters.errors import BadMessageError
from msgs_adapters.raw import RawReader, RawWriter
from msgs_adapters.vectors import floats, to_seq

__all__ = ["ACK_FIELDS", "Ack", "ack_fields_to_bytes", "ack_to_bytes", "ack_to_msg",
           "ack_writer", "msg_to_ack", "new_ack_message", "raw_to_ack",
           "raw_to_applied"]

_VEC = ("u_eq", "u_bar", "e1", "e2", "v_d", "varpi")
#: Field layout of ``data``: 4 scalars, then six 5-vectors.
ACK_FIELDS: tuple[str, ...] = (
    "step", "fired_mask", "wrench_seq", "flags",
    *(f"{v}_{j}" for v in _VEC for j in range(1, 6)),
)
N_FIELDS = len(ACK_FIELDS)
FLAG_VIOLATION = 1  # a barrier was crossed at this step
_LABEL = ",".join(ACK_FIELDS)


@dataclass(frozen=True)
class Ack:
    """Step k of one controller. ``fired_mask`` bit j = channel j fired; ``wrench_seq``: how
    many wrench (or channel) messages the controller has sent so far, this step's included;
    ``u_eq``: the input applied from t_k on (m/s^2, rad/s^2), plus the law's signals."""

    step: int
    fired_mask: int
    wrench_seq: int
    flags: int
    u_eq: np.ndarray
    u_bar: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    v_d: np.ndarray
    varpi: np.ndarray

    @property
    def fired(self) -> np.ndarray:
        return np.array([(self.fired_mask >> j) & 1 for j in range(5)], dtype=bool)


def mask_of(fired: np.ndarray | list[Any]) -> int:
    """Bit mask of a (5,) bool array, or of its ``tolist()`` (bit j = entry j; integers
    weighted as by a dot product with ``2**j``, floats truncated), without numpy's per-call
    overhead."""
    bits = fired if type(fired) is list else np.asarray(fired).tolist()
    if len(bits) != 5:
        raise ValueError(f"a mask of 5 channels, got {len(bits)}")
    b0, b1, b2, b3, b4 = bits
    return int(b0) + (int(b1) << 1) + (int(b2) << 2) + (int(b3) << 3) + (int(b4) << 4)


def new_ack_message() -> Float64MultiArray:
    """An acknowledgement message with its self-describing layout (reusable)."""
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=_LABEL, size=N_FIELDS, stride=N_FIELDS)]
    return msg


def ack_to_msg(ack: Ack, out: Float64MultiArray | None = None) -> Float64MultiArray:
    """The message of ``ack`` (``out``, from :func:`new_ack_message`, is filled in place)."""
    msg = out if out is not None else new_ack_message()
    buf = np.empty(N_FIELDS)
    buf[:4] = (ack.step, ack.fired_mask, ack.wrench_seq, ack.flags)
    buf[4:] = np.concatenate([ack.u_eq, ack.u_bar, ack.e1, ack.e2, ack.v_d, ack.varpi])
    msg.data = to_seq(buf)
    return msg


def ack_writer() -> RawWriter:
    return RawWriter(ack_to_msg(Ack(0, 0, 0, 0, *([np.zeros(5)] * 6))))


def ack_to_bytes(ack: Ack, w: RawWriter) -> bytes:
    """The CDR payload :func:`ack_to_msg` would give (``w`` from :func:`ack_writer`)."""
    return ack_fields_to_bytes(ack.step, ack.fired_mask, ack.wrench_seq, ack.flags,
                               (ack.u_eq, ack.u_bar, ack.e1, ack.e2, ack.v_d, ack.varpi), w)


def ack_fields_to_bytes(step: int, fired_mask: int, wrench_seq: int, flags: int,
                        vectors: tuple[np.ndarray, ...], w: RawWriter) -> bytes:
    """:func:`ack_to_bytes` of ``Ack(step, fired_mask, wrench_seq, flags, *vectors)``
    without making the :class:`Ack` (the controller's per-step path)."""
    u_eq, u_bar, e1, e2, v_d, varpi = vectors
    w.values = [float(step), float(fired_mask), float(wrench_seq), float(flags),
                *floats(u_eq), *floats(u_bar), *floats(e1), *floats(e2), *floats(v_d),
                *floats(varpi)]
    return w.pack()


def msg_to_ack(msg: Float64MultiArray) -> Ack:
    """Decode and check an acknowledgement; :class:`BadMessageError` if malformed."""
    data = msg.data
    if len(data) != N_FIELDS:
        raise BadMessageError("ack", f"{len(data)} values, expected {N_FIELDS}")
    d = np.frombuffer(data, dtype=np.float64) if isinstance(data, array.array) else \
        np.asarray(data, dtype=np.float64)
    return _ack_of(d.tolist())


def raw_to_ack(data: bytes, reader: RawReader) -> Ack:
    """:func:`msg_to_ack` of a raw CDR payload (same checks and result)."""
    got = reader.read(data)
    if got is None:
        return msg_to_ack(deserialize_message(data, Float64MultiArray))
    return _ack_of(got[1])


def raw_to_applied(data: bytes, reader: RawReader) -> tuple[int, np.ndarray]:
    """``(ack.step, ack.u_eq)`` of :func:`raw_to_ack`: the same checks of the whole message
    (and the same refusals), without building the other five vectors and the :class:`Ack`
    (the observer's per-step path: it integrates the applied input only)."""
    got = reader.read(data)
    if got is None:
        ack = msg_to_ack(deserialize_message(data, Float64MultiArray))
        return ack.step, ack.u_eq
    d = got[1]
    step = _check(d)
    return step, np.array(d[4:9], dtype=np.float64)


_isfinite = math.isfinite
_new = object.__new__


def _check(d: Sequence[float]) -> int:
    """The step of the :data:`N_FIELDS` values ``d`` (Python floats), checked as
    :func:`msg_to_ack` checks a message: every value finite (a sum of finite floats is
    finite unless it overflows, when each value is looked at), then the four integers."""
    if not _isfinite(sum(d)) and not all(map(_isfinite, d)):
        raise BadMessageError("ack", "not finite")
    step, mask, seq, flags = d[0], d[1], d[2], d[3]
    if (min(step, mask, seq, flags) < 0 or step != int(step) or mask != int(mask)
            or seq != int(seq) or flags != int(flags)):
        raise BadMessageError("ack", "step, mask, seq and flags must be non-negative integers")
    return int(step)


def _ack_of(d: Sequence[float]) -> Ack:
    """The checked acknowledgement of its :data:`N_FIELDS` values (Python floats). Made
    without the frozen dataclass's ``__init__`` (ten ``object.__setattr__`` calls): the same
    fields in the instance's ``__dict__``."""
    step = _check(d)
    v = np.array(d[4:], dtype=np.float64).reshape(6, 5)
    ack = _new(Ack)
    ack.__dict__.update(step=step, fired_mask=int(d[1]), wrench_seq=int(d[2]),
                        flags=int(d[3]), u_eq=v[0], u_bar=v[1], e1=v[2], e2=v[3], v_d=v[4],
                        varpi=v[5])
    return ack
