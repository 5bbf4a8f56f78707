"""Reading received messages straight from their CDR bytes (``raw=True`` subscriptions).

rclpy turns every received message into a tree of Python objects (an ``Odometry`` is eleven
of them, a two-joint ``MultiDOFJointTrajectory`` twenty-one); at a few microseconds each that
was most of the graph's per-step cost once the standard types replaced the flat
``JointTrajectory``. The values of this project's messages sit at fixed offsets
(:mod:`msgs_adapters.columns` finds them), so a subscriber can take the bytes and read the
stamp and the float64 fields with one ``struct`` call. :class:`RawReader` keeps, per
subscription, the layout of each payload length it has seen; a payload whose structure bytes
(string contents, sequence counts) differ from that layout, or of a shape it does not expect
(another publisher's joint count, say), is handed back as ``None`` and the caller decodes it
the ordinary way: the fast path never changes what is read, only how fast.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

from msgs_adapters.columns import layout

__all__ = ["RawReader", "RawWriter", "frame_id_of", "stamp_of"]

_HEAD = 4
#: the encapsulation bytes of a little-endian CDR payload (the only one read here)
ENCAPSULATION = b"\x00\x01"
_STAMP = struct.Struct("<iI")
#: float64 fields expected per type (this project's shape of each message)
EXPECTED = {"nav_msgs/msg/Odometry": 85, "trajectory_msgs/msg/MultiDOFJointTrajectory": 38,
            "geometry_msgs/msg/WrenchStamped": 6, "geometry_msgs/msg/AccelStamped": 6,
            "std_msgs/msg/Float64MultiArray": 34}
MAX_TEMPLATES = 4


def stamp_of(data: bytes) -> int:
    """Header stamp (ns) of a raw message whose first field is a ``std_msgs/Header``."""
    sec, nsec = _STAMP.unpack_from(data, _HEAD)
    return sec * 1_000_000_000 + nsec


_U32 = struct.Struct("<I")


def frame_id_of(data: bytes) -> str:
    """``header.frame_id`` of a raw message whose first field is a ``std_msgs/Header``
    ('' if the payload is too short to hold it)."""
    try:
        (n,) = _U32.unpack_from(data, _HEAD + 8)
    except struct.error:
        return ""
    return bytes(data[_HEAD + 12:_HEAD + 12 + max(n - 1, 0)]).decode("utf-8", "replace")


@dataclass(frozen=True)
class _Template:
    """One payload length's layout, as two precompiled ``struct`` layouts over the whole
    payload (gaps skipped as pad bytes: Fast CDR leaves alignment padding uninitialised):
    ``fixed`` reads the encapsulation bytes and every structure byte string, which must equal
    ``expect``; ``values`` reads from ``start`` the stamp (if any) and every float64."""

    fixed: struct.Struct
    expect: tuple[bytes, ...]
    start: int
    values: struct.Struct
    #: ``header.frame_id`` of every payload that matches (it is among the structure bytes)
    frame_id: str


def _layout_struct(fields: list[tuple[int, int, str]], start: int) -> struct.Struct:
    """A little-endian ``struct`` reading ``fields`` (payload offset, size in bytes, format)
    from payload offset ``start``, the bytes between them skipped."""
    fmt, at = "<", start
    for off, size, code in sorted(fields):
        if off < at:
            raise ValueError("overlapping fields")
        fmt += (f"{off - at}x" if off > at else "") + code
        at = off + size
    return struct.Struct(fmt)


class RawReader:
    """Fixed-layout reader for one subscription of ``type_name``. ``keep`` (increasing
    indices into the float64 fields in wire order): read only those, in that order (a pose
    decoder uses 10 of an ``Odometry``'s 85); the structure bytes are checked as always.
    After a :meth:`read` that returned values, :attr:`frame_id` is that payload's
    ``header.frame_id`` (what :func:`frame_id_of` would read from it)."""

    def __init__(self, type_name: str, keep: tuple[int, ...] | None = None) -> None:
        self.type_name = type_name
        self.expected = EXPECTED[type_name]
        self.has_header = type_name != "std_msgs/msg/Float64MultiArray"
        if keep is not None and (list(keep) != sorted(set(keep)) or not keep
                                 or keep[0] < 0 or keep[-1] >= self.expected):
            raise ValueError(f"keep must be increasing indices below {self.expected}")
        self.keep = keep
        self.frame_id = ""
        self._templates: dict[int, _Template | None] = {}

    def _template(self, data: bytes) -> _Template | None:
        try:
            w = layout(self.type_name, data)
        except (struct.error, IndexError, KeyError, ValueError):
            return None
        if w.o != len(data) - _HEAD or sum(n for _, n in w.doubles) != self.expected:
            return None
        fixed = [(0, 2, "2s")] + [(_HEAD + o, n, f"{n}s") for o, n in w.fixed]
        expect = (ENCAPSULATION, *(bytes(data[_HEAD + o:_HEAD + o + n]) for o, n in w.fixed))
        if self.keep is None:
            values = [(_HEAD + o, 8 * n, f"{n}d") for o, n in w.doubles]
        else:  # the payload offset of each float64 in wire order, then the kept ones
            at = [_HEAD + o + 8 * j for o, n in w.doubles for j in range(n)]
            values = [(at[i], 8, "d") for i in self.keep]
        if self.has_header:
            values.append((_HEAD, 8, "iI"))
        start = min(off for off, _, _ in values)
        return _Template(_layout_struct(fixed, 0), expect, start,
                         _layout_struct(values, start),
                         frame_id_of(data) if self.has_header else "")

    def read(self, data: bytes) -> tuple[int | None, tuple[float, ...]] | None:
        """``(stamp_ns or None, every float64 in wire order)``, or None: decode it as usual
        (another payload length, a big-endian payload, structure bytes that differ from the
        first payload of this length)."""
        n = len(data)
        t = self._templates.get(n)
        if t is None:
            if n in self._templates or len(self._templates) >= MAX_TEMPLATES:
                return None
            t = self._templates[n] = self._template(data)
            if t is None:
                return None
        if t.fixed.unpack_from(data) != t.expect:
            return None
        vals = t.values.unpack_from(data, t.start)
        self.frame_id = t.frame_id
        if self.has_header:
            return vals[0] * 1_000_000_000 + vals[1], vals[2:]
        return None, vals


class RawWriter:
    """Serialises one publisher's messages by writing the stamp and the float64 fields into
    a template payload (the message rclpy serialised first: same strings and sequence
    lengths), so publishing costs a ``struct`` call instead of rclpy's conversion of a tree of
    Python objects. :attr:`values` is every float64 field in wire order (as
    :class:`RawReader` returns them), starting as the template's; encoders set the slots
    they own and call :meth:`pack`."""

    def __init__(self, msg: object) -> None:
        from rclpy.serialization import serialize_message

        cls = type(msg)
        self.type_name = f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"
        data = bytes(serialize_message(msg))
        got = RawReader(self.type_name).read(data)
        if got is None:
            raise ValueError(f"{self.type_name}: the template message has an unexpected shape")
        self.values: list[float] = list(got[1])
        self.has_header = self.type_name != "std_msgs/msg/Float64MultiArray"
        self._buf = bytearray(data)
        self._blocks: list[tuple[int, int, int, struct.Struct]] = []
        start = 0
        for off, n in layout(self.type_name, data).doubles:
            self._blocks.append((_HEAD + off, start, start + n, struct.Struct(f"<{n}d")))
            start += n
        single = len(self._blocks) == 1 and self._blocks[0][2] == len(self.values)
        self._single = self._blocks[0][3] if single else None
        self._single_at = self._blocks[0][0] if single else 0
        self._single_n = len(self.values)

    def pack(self, stamp_ns: int | None = None) -> bytes:
        """The payload with ``stamp_ns`` (kept as is when None) and :attr:`values`."""
        buf, vals = self._buf, self.values
        if self.has_header and stamp_ns is not None:
            _STAMP.pack_into(buf, _HEAD, *divmod(stamp_ns, 1_000_000_000))
        if self._single is not None and len(vals) == self._single_n:  # no slice needed
            self._single.pack_into(buf, self._single_at, *vals)
        else:
            for off, a, b, s in self._blocks:
                s.pack_into(buf, off, *vals[a:b])
        return bytes(buf)
