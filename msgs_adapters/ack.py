"""The controller's per-step acknowledgement as ``std_msgs/Float64MultiArray``.

It keeps the counted wrench topic event-only while telling the plant (lockstep) and the
observer (applied input) what happened at step k. ``data`` holds :data:`ACK_FIELDS` in order
(``layout.dim[0].label`` names them, so a bag is self-describing); integers are exact in
float64 up to 2^53.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from msgs_adapters.errors import BadMessageError
from msgs_adapters.vectors import to_seq

__all__ = ["ACK_FIELDS", "Ack", "ack_to_msg", "msg_to_ack"]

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


def mask_of(fired: np.ndarray) -> int:
    """Bit mask of a (5,) bool array."""
    return int(np.dot(np.asarray(fired, dtype=np.int64), 1 << np.arange(5)))


def ack_to_msg(ack: Ack) -> Float64MultiArray:
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=_LABEL, size=N_FIELDS, stride=N_FIELDS)]
    head = np.array([ack.step, ack.fired_mask, ack.wrench_seq, ack.flags], dtype=np.float64)
    msg.data = to_seq(np.concatenate([head, ack.u_eq, ack.u_bar, ack.e1, ack.e2, ack.v_d,
                                      ack.varpi]))
    return msg


def msg_to_ack(msg: Float64MultiArray) -> Ack:
    """Decode and check an acknowledgement; :class:`BadMessageError` if malformed."""
    d = np.frombuffer(msg.data, dtype=np.float64) if len(msg.data) else np.zeros(0)
    if d.shape != (N_FIELDS,):
        raise BadMessageError("ack", f"{d.size} values, expected {N_FIELDS}")
    if not np.isfinite(d).all():
        raise BadMessageError("ack", "not finite")
    head = d[:4]
    if np.any(head != np.round(head)) or np.any(head < 0):
        raise BadMessageError("ack", "step, mask, seq and flags must be non-negative integers")
    v = d[4:].reshape(6, 5).copy()
    return Ack(int(head[0]), int(head[1]), int(head[2]), int(head[3]), *v)
