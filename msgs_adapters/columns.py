"""Columnar decoding: many CDR payloads of one fixed-layout type at once, with numpy.

Every message this project records on a topic has the same layout (frame ids, joint names and
sequence lengths are constant per topic), so the float64 fields sit at the same byte offsets in
every payload. :func:`decode_columns` finds those offsets by walking the CDR of the first
payload of the topic's most common length (a foreign message recorded first does not decide)
(little-endian, XCDR1 alignment: 8-byte fields aligned relative to the body after the 4-byte
encapsulation header), checks that every payload has the same length and the same structural
bytes (string contents, sequence counts; never padding, which Fast CDR leaves uninitialised),
and reads all values as one ``(K, n)`` array. Payloads that do not fit (a foreign publisher's
frame id, an injected malformed message) are returned by index, for the per-message decoders.

Supported types: ``nav_msgs/Odometry``, ``trajectory_msgs/MultiDOFJointTrajectory``,
``geometry_msgs/WrenchStamped`` and ``AccelStamped``, ``std_msgs/Float64MultiArray``.
``tests/test_columns.py`` checks every value against ``rosbags`` and ``mcap-ros2-support``.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

__all__ = ["Columns", "decode_columns", "layout"]

_U32 = struct.Struct("<I")
_HEAD = 4  # encapsulation header (0x00 0x01 = CDR little-endian, 2 option bytes)


class _Walk:
    """A cursor over one payload that records where doubles and structure bytes are."""

    def __init__(self, data: bytes) -> None:
        self.d, self.o = data, 0  # o: offset in the CDR body
        self.doubles: list[tuple[int, int]] = []  # (body offset, count)
        self.fixed: list[tuple[int, int]] = []  # (body offset, length) that must not vary

    def align(self, n: int) -> None:
        self.o += (-self.o) % n

    def u32(self, structural: bool = True) -> int:
        self.align(4)
        v = _U32.unpack_from(self.d, _HEAD + self.o)[0]
        if structural:
            self.fixed.append((self.o, 4))
        self.o += 4
        return v

    def string(self) -> None:
        n = self.u32()
        self.fixed.append((self.o, n))
        self.o += n

    def stamp(self) -> int:
        self.align(4)
        at = self.o
        self.o += 8
        return at

    def f64(self, n: int) -> None:
        self.align(8)
        if self.doubles and self.doubles[-1][0] + 8 * self.doubles[-1][1] == self.o:
            off, m = self.doubles[-1]  # contiguous with the previous block: extend it
            self.doubles[-1] = (off, m + n)
        else:
            self.doubles.append((self.o, n))
        self.o += 8 * n


def _walk(type_name: str, data: bytes) -> _Walk:
    w = _Walk(data)
    w.stamp()
    w.string()  # header.frame_id
    if type_name == "nav_msgs/msg/Odometry":
        w.string()  # child_frame_id
        w.f64(7 + 36 + 6 + 36)  # pose, covariance, twist, covariance
    elif type_name in ("geometry_msgs/msg/WrenchStamped", "geometry_msgs/msg/AccelStamped"):
        w.f64(6)
    elif type_name == "trajectory_msgs/msg/MultiDOFJointTrajectory":
        for _ in range(w.u32()):  # joint_names
            w.string()
        for _ in range(w.u32()):  # points
            for per in (7, 6, 6):  # transforms, velocities, accelerations
                for _ in range(w.u32()):
                    w.f64(per)
            w.u32(structural=False)  # time_from_start.sec (not read)
            w.u32(structural=False)
    else:
        raise KeyError(type_name)
    return w


def _walk_array(data: bytes) -> _Walk:
    """std_msgs/Float64MultiArray (no header)."""
    w = _Walk(data)
    for _ in range(w.u32()):  # layout.dim
        w.string()
        w.u32()
        w.u32()
    w.u32()  # data_offset
    n = w.u32()
    w.f64(n)
    return w


@dataclass(frozen=True)
class Columns:
    """Values of the payloads that share the first one's layout.

    ``rows``: their indices in the input; ``stamp_ns`` (len(rows),) header stamps (None for a
    type without a header); ``values`` (len(rows), n) every float64 field in wire order;
    ``rest``: indices of payloads that did not fit (decode them one by one)."""

    rows: np.ndarray
    stamp_ns: np.ndarray | None
    values: np.ndarray
    rest: np.ndarray


def layout(type_name: str, first: bytes) -> _Walk:
    """The offsets of ``type_name``'s fields in a payload shaped like ``first``."""
    if type_name == "std_msgs/msg/Float64MultiArray":
        return _walk_array(first)
    return _walk(type_name, first)


def decode_columns(type_name: str, payloads: list[bytes]) -> Columns:
    """Decode every payload of ``type_name`` that has the first one's layout (see module)."""
    K = len(payloads)
    if K == 0:
        return Columns(np.zeros(0, np.int64), None, np.zeros((0, 0)), np.zeros(0, np.int64))
    lengths = np.fromiter((len(p) for p in payloads), dtype=np.int64, count=K)
    sizes, counts = np.unique(lengths, return_counts=True)
    L = int(sizes[np.argmax(counts)])  # the topic's own layout: its most common length
    first = int(np.flatnonzero(lengths == L)[0])
    w = layout(type_name, payloads[first])
    same = lengths == L
    rows = np.flatnonzero(same)
    buf = np.frombuffer(b"".join(payloads[i] for i in rows) if not same.all()
                        else b"".join(payloads), dtype=np.uint8).reshape(len(rows), L)
    ok = (buf[:, 1] == 1) & (buf[:, 0] == 0)  # little-endian CDR
    ref = buf[np.flatnonzero(rows == first)[0]]
    for off, n in w.fixed:
        seg = buf[:, _HEAD + off:_HEAD + off + n]
        ok &= (seg == ref[_HEAD + off:_HEAD + off + n]).all(axis=1)
    if not ok.all():
        buf, rows = buf[ok], rows[ok]
    rest = np.setdiff1d(np.arange(K), rows)
    n_vals = sum(n for _, n in w.doubles)
    values = np.empty((len(rows), n_vals))
    col = 0
    for off, n in w.doubles:
        seg = np.ascontiguousarray(buf[:, _HEAD + off:_HEAD + off + 8 * n])
        values[:, col:col + n] = seg.view("<f8").reshape(len(rows), n)
        col += n
    stamp = None
    if type_name != "std_msgs/msg/Float64MultiArray":
        st = np.ascontiguousarray(buf[:, _HEAD:_HEAD + 8])
        sec = st[:, :4].copy().view("<i4").ravel().astype(np.int64)
        nsec = st[:, 4:].copy().view("<u4").ravel().astype(np.int64)
        stamp = sec * 1_000_000_000 + nsec
    return Columns(rows, stamp, values, rest)
