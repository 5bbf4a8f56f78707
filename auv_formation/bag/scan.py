"""Read an MCAP file front to back and keep every part of it that can be proved intact.

The tolerant scanner behind :func:`auv_formation.bag.recover.recover` and the reader's damage
reports. It walks the records of a file in order; a chunk counts as intact only when it
decompresses to the size its header gives and its uncompressed data matches its CRC. When a
record is damaged (a failed CRC, an unparseable record, a length field that points past the
end of the file or into the middle of something else) the scanner does not stop: it
*resynchronises*, searching forward for the next record that proves itself (a chunk whose
header parses and whose CRC holds, a schema, channel or metadata record that parses exactly
and is followed by a well-framed record, or the footer before the closing magic), names
what it skipped (:class:`Damage`, with the damaged chunk's log-time range and, from the
message index records that follow it, its message count) and goes on from there.

A chunk whose *length fields* are damaged but whose data is intact is kept: the end of its
compressed stream is found by decompressing it, and its CRC proves the content. A chunk the
file ends inside (a cut, not damage: nothing valid follows it) yields every record complete
before the cut (:class:`CutChunk`); the stream decompressors return every complete block
they were given, and :class:`~auv_formation.bag.writer.BagWriter` ends a block after every
record, so that is every record before the cut.

A file that is finished (footer and closing magic) also has its summary read first, so the
schemas and channels it repeats are known even when the chunk that declared them is lost.
"""

from __future__ import annotations

import io
import mmap
import os
import re
import struct
from collections.abc import Iterator
from pathlib import Path

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Message, Metadata, Schema

from .chunks import HEAD, MAGIC, Probe, chunk_like, chunk_records, decompress_prefix, probe_chunk
from .damage import CutChunk, Damage, ScanState
from .summary import FOOTER, summary_records

__all__ = ["CutChunk", "Damage", "ScanState", "damage_line", "scan"]

_U32, _U64 = struct.Struct("<I"), struct.Struct("<Q")
#: a message record's channel id, sequence, log time and publish time
_MESSAGE = struct.Struct("<HIQQ")
#: opcodes a resynchronisation may land on (each proves itself; see :func:`_valid_at`)
_ANCHORS = re.compile(b"[\x02\x03\x04\x06\x0c]")
_KNOWN = frozenset(range(0x01, 0x10))

Record = Schema | Channel | Message | Metadata


def _parsed(opcode: int, body: bytes) -> tuple[Record | None, int]:
    """(the schema, channel, message or metadata record of a body, or None for other kinds;
    bytes the parse used). Raises on a body that does not parse."""
    if opcode == Opcode.MESSAGE:  # the hot path: unpacked here (mcap's reader is 5x slower)
        if len(body) < _MESSAGE.size:
            raise ValueError(f"a message record of {len(body)} bytes")
        cid, seq, log, pub = _MESSAGE.unpack_from(body)
        return Message(channel_id=cid, sequence=seq, log_time=log, publish_time=pub,
                       data=body[_MESSAGE.size:]), len(body)
    stream = ReadDataStream(io.BytesIO(body))
    rec: Record | None = None
    if opcode == Opcode.CHANNEL:
        rec = Channel.read(stream)
    elif opcode == Opcode.SCHEMA:
        rec = Schema.read(stream)
    elif opcode == Opcode.METADATA:
        rec = Metadata.read(stream)
    return rec, stream.count


def _record(opcode: int, body: bytes) -> Record | None:
    """The schema, channel, message or metadata record of a body (None for other kinds)."""
    return _parsed(opcode, body)[0]


def _strict(opcode: int, body: bytes) -> Record | None:
    """Like :func:`_record`, but the record must fill its body exactly (a resync check)."""
    rec, used = _parsed(opcode, body)
    if rec is not None and used != len(body):
        raise ValueError("record does not fill its length")
    return rec


# ------------------------------------------------------------------ the file walk


def _framed(mm: mmap.mmap, p: int, size: int) -> bool:
    """A well-framed record (known opcode, length inside the file) starts at ``p``, or the
    file's closing magic does."""
    if p == size - 8:
        return mm[p:size] == MAGIC
    if p + 9 > size:
        return False
    opcode, length = HEAD.unpack_from(mm, p)
    return opcode in _KNOWN and p + 9 + length <= size


def _valid_at(mm: mmap.mmap, p: int, size: int) -> bool:
    """Whether a record that proves itself starts at ``p`` (see the module docstring)."""
    if p + 9 > size:
        return False
    opcode, length = HEAD.unpack_from(mm, p)
    if opcode == Opcode.CHUNK:
        return probe_chunk(mm, p, size, proof=True).ok
    if opcode == Opcode.FOOTER:
        return length == FOOTER - 9 and p + FOOTER == size - 8 and mm[size - 8:] == MAGIC
    end = p + 9 + length
    if end > size or not _framed(mm, end, size):
        return False
    try:
        return _strict(opcode, mm[p + 9:end]) is not None
    except Exception:
        return False


def _resync(mm: mmap.mmap, start: int, size: int, visited: set[int]) -> int | None:
    """The next offset from ``start`` where a self-proving record starts (one not read
    already: the framing from those leads back to the damage), or None."""
    pos = start
    while True:
        m = _ANCHORS.search(mm, pos)
        if m is None:
            return None
        if m.start() not in visited and _valid_at(mm, m.start(), size):
            return m.start()
        pos = m.start() + 1


def _indexed_messages(mm: mmap.mmap, p: int, size: int) -> tuple[int, int, int] | None:
    """(messages, first and last log time) listed by the message index records starting at
    ``p`` (they follow their chunk), or None if there are none there."""
    total, lo, hi = 0, None, None
    while p + 9 + 6 <= size:
        opcode, length = HEAD.unpack_from(mm, p)
        if opcode != Opcode.MESSAGE_INDEX or p + 9 + length > size:
            break
        (nbytes,) = _U32.unpack_from(mm, p + 9 + 2)
        if nbytes % 16 or 6 + nbytes != length:
            break
        total += nbytes // 16
        for t, _ in struct.iter_unpack("<QQ", mm[p + 15:p + 15 + nbytes]):
            lo, hi = (t, t) if lo is None or hi is None else (min(lo, t), max(hi, t))
        p += 9 + length
    return (total, lo, hi) if lo is not None else None


def scan(path: str | os.PathLike[str], state: ScanState, parse: bool = True
         ) -> Iterator[Record]:
    """Yield the schema, channel, message and metadata records of every intact part of an
    MCAP file, in file order (a finished file's summary schemas and channels first).

    Parameters
    ----------
    path : str or os.PathLike
        An ``.mcap`` file.
    state : ScanState
        Filled in with what was found: damage, the chunk the file ends inside, whether the
        file is complete.
    parse : bool, optional
        False: only check and count (nothing inside a chunk is parsed or yielded).

    Yields
    ------
    Schema, Channel, Message or Metadata
        Records of intact chunks and intact top-level records.
    """
    path = Path(path)
    state.name = path.name
    with open(path, "rb") as fh:
        size = state.size = os.fstat(fh.fileno()).st_size
        if size < 8 or fh.read(8) != MAGIC:
            state.stop_reason = f"{path.name}: not an MCAP file (bad magic)"
            return
        state.good_until = 8
        if size == 8:
            state.stop_reason = f"{path.name}: ends at byte 8 without a footer"
            return
        with mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as mm:
            yield from _walk(mm, size, state, parse)


#: records a data section may hold, and a summary section (after the data end record)
_DATA = frozenset({Opcode.SCHEMA, Opcode.CHANNEL, Opcode.MESSAGE, Opcode.CHUNK,
                   Opcode.MESSAGE_INDEX, Opcode.ATTACHMENT, Opcode.METADATA, Opcode.DATA_END})
_SUMMARY = frozenset({Opcode.SCHEMA, Opcode.CHANNEL, Opcode.CHUNK_INDEX,
                      Opcode.ATTACHMENT_INDEX, Opcode.STATISTICS, Opcode.METADATA_INDEX,
                      Opcode.SUMMARY_OFFSET})


def _problem(opcode: int, length: int, pos: int, end: int, size: int, mm: mmap.mmap,
             in_summary: bool) -> str:
    """Why the top-level record at ``pos`` cannot be what its opcode says ("" if it can)."""
    if opcode < 0x80 and opcode not in (_SUMMARY if in_summary else _DATA | {Opcode.HEADER}):
        where = "the summary section" if in_summary else "the data section"
        return (f"unknown record opcode {opcode:#04x}" if opcode not in _KNOWN else
                f"a record of kind {opcode:#04x} cannot be in {where}")
    if end > size:
        return f"its length ({length} bytes) runs past the end of the file"
    if opcode == Opcode.HEADER and pos != 8:
        return "a second header record"
    if opcode == Opcode.DATA_END and length != 4:
        return "a data end record of the wrong length"
    if opcode == Opcode.MESSAGE_INDEX:
        (nbytes,) = _U32.unpack_from(mm, pos + 9 + 2) if length >= 6 else (-1,)
        if nbytes < 0 or nbytes % 16 or 6 + nbytes != length:
            return "a message index record whose entries do not fill it"
    return ""


def _walk(mm: mmap.mmap, size: int, state: ScanState, parse: bool) -> Iterator[Record]:
    name = state.name
    summary, summary_problem, chunked = summary_records(mm, size)
    yield from summary
    finished = mm[size - 8:size] == MAGIC  # such a file was not cut: an overrun is damage
    # records outside chunks prove nothing: after one with a damaged length field, the
    # framing goes wrong only at a later record. Resynchronisation therefore searches from
    # the first record read since the last one that proved itself (a chunk, by its CRC).
    pos, suspect, in_summary = 8, 8, False
    foot = size - 8 - FOOTER
    summary_at = (_U64.unpack_from(mm, foot + 9)[0] or size) if finished and foot > 8 \
        and mm[foot] == Opcode.FOOTER else size
    seen: set[int] = set()  # top-level records yielded
    visited: set[int] = set()  # record starts read since ``suspect``
    while True:
        if pos == size:
            state.stop_reason = f"{name}: ends at byte {pos} without a footer"
            return
        if pos + 9 > size:
            state.stop_reason = f"{name}: truncated record header at byte {pos}"
            return
        opcode, length = HEAD.unpack_from(mm, pos)
        end = pos + 9 + length
        visited.add(pos)
        in_summary = in_summary or pos >= summary_at  # a resync may skip the data end
        if opcode == Opcode.FOOTER and end + 8 == size and mm[end:size] == MAGIC:
            state.good_until = size
            if summary_problem:
                state.damage.append(Damage(name, pos, size, "summary", summary_problem))
            state.complete = not state.damage and state.cut is None
            return
        pr = None
        if opcode == Opcode.CHUNK or (not in_summary and chunk_like(mm, pos, size)):
            pr = probe_chunk(mm, pos, size, proof=opcode != Opcode.CHUNK)
        if pr is not None and pr.ok:
            yield from _take_chunk(pr, mm, pos, opcode, length, state, parse)
            pos = suspect = pr.end
            visited.clear()
            continue
        if opcode == Opcode.CHUNK:
            assert pr is not None
            nxt = _resync(mm, suspect + 1, size, visited)
            if nxt is None and not finished and (pr.past_end or end > size):
                state.stop_reason = (f"{name}: chunk at byte {pos} is cut short (the file "
                                     "ends inside it; truncated)")
                if not pr.header:
                    state.stop_reason += ("; the cut is inside the chunk's header: nothing "
                                          "of it is readable")
                else:
                    yield from _cut_chunk(mm[pr.data_at:size], pr, name, pos, state, parse)
                return
            state.damage.append(_damage(mm, pos, suspect, nxt, size, opcode, length,
                                        pr.reason or "damaged", pr, name))
            if nxt is None:
                state.stop_reason = f"{name}: nothing readable after byte {pos}"
                return
            if nxt > pos:
                visited.clear()
            pos = suspect = nxt
            continue
        problem = _problem(opcode, length, pos, end, size, mm, in_summary)
        rec = None
        if not problem:
            try:
                rec = _strict(opcode, mm[pos + 9:end])
            except Exception as exc:
                problem = f"does not parse ({exc or type(exc).__name__})"
                if _framed(mm, end, size):  # its content is damaged, its framing holds
                    state.damage.append(Damage(name, pos, end, _what(opcode), problem))
                    pos = end
                    continue
        if not problem and isinstance(rec, Message) and (chunked or state.chunks):
            state.damage.append(Damage(name, pos, end, "message record", "outside a chunk, "
                                       "in a file whose writer chunks (summary_records)"))
            pos = end
            continue
        if not problem:
            if rec is not None and pos not in seen:
                seen.add(pos)
                if isinstance(rec, Message):
                    state.messages += 1
                yield rec
            in_summary = in_summary or opcode == Opcode.DATA_END
            pos = state.good_until = end
            continue
        nxt = _resync(mm, suspect + 1, size, visited)
        if nxt is None and end > size and opcode in _KNOWN and not finished:
            state.stop_reason = (f"{name}: record (opcode {opcode:#04x}) at byte {pos} is "
                                 f"cut short ({size - pos - 9} of {length} bytes; truncated)")
            return
        state.damage.append(_damage(mm, pos, suspect, nxt, size, opcode, length, problem, pr,
                                    name))
        if nxt is None:
            state.stop_reason = f"{name}: nothing readable after byte {pos}"
            return
        if nxt > pos:
            visited.clear()
        pos = suspect = nxt


def _damage(mm: mmap.mmap, pos: int, suspect: int, nxt: int | None, size: int, opcode: int,
            length: int, problem: str, pr: Probe | None, name: str) -> Damage:
    """What was skipped from ``pos`` (or from ``suspect``, when the framing went wrong
    there) to ``nxt``."""
    end = nxt if nxt is not None else size
    if opcode == Opcode.CHUNK and pr is not None:
        declared = pos + 9 + length
        index = _indexed_messages(mm, declared, size) if declared <= size else None
        t0, t1 = (pr.start_ns, pr.end_ns) if pr.header else index[1:] if index else (None,
                                                                                      None)
        return Damage(name, pos, end, "chunk", problem, t0, t1, index[0] if index else None)
    if suspect < pos:
        return Damage(name, suspect, end, "records", f"misframed from byte {suspect} on (a "
                      f"length field is damaged); at byte {pos}: {problem}")
    return Damage(name, pos, end, _what(opcode), problem)


def _what(opcode: int) -> str:
    return {Opcode.METADATA: "metadata record", Opcode.SCHEMA: "schema record",
            Opcode.CHANNEL: "channel record"}.get(opcode, f"record (opcode {opcode:#04x})")


def _take_chunk(pr: Probe, mm: mmap.mmap, pos: int, opcode: int, length: int,
                state: ScanState, parse: bool) -> Iterator[Record]:
    """The records of a chunk its CRC proved, noting any framing field that was wrong."""
    wrong = [f"{what} says {says} bytes" for what, says, real in (
        ("its record length field", length, pr.end - pos - 9),
        ("its compressed-size field", pr.declared - pr.data_at, pr.end - pr.data_at))
        if says != real]
    if opcode != Opcode.CHUNK:
        wrong.insert(0, f"its opcode byte reads {opcode:#04x} (a chunk's is 0x06)")
    if wrong:
        state.damage.append(Damage(
            state.name, pos, pr.end, "chunk", " and ".join(wrong) + f", its data ends after "
            f"{pr.end - pr.data_at} bytes", pr.start_ns, pr.end_ns, kept=True))
    yield from _chunk_yield(pr.plain, state.name, pos, state, parse)
    state.chunks += 1
    state.good_until = pr.end


def _chunk_yield(plain: bytes, name: str, offset: int, state: ScanState,
                 parse: bool) -> Iterator[Record]:
    """The records of an intact chunk (its CRC held, so a parse failure is not expected;
    should one happen the chunk's remaining records are dropped and named)."""
    try:
        for opcode, a, b in chunk_records(plain):
            if opcode == Opcode.MESSAGE:
                state.messages += 1
            if parse:
                rec = _record(opcode, plain[a:b])
                if rec is not None:
                    yield rec
    except Exception as exc:
        state.damage.append(Damage(name, offset, offset, "chunk", f"a record inside does "
                                   f"not parse ({exc})"))


def _cut_chunk(data: bytes, pr: Probe, name: str, offset: int, state: ScanState,
               parse: bool) -> Iterator[Record]:
    """The records of a chunk cut short that are complete before the cut."""
    cut = CutChunk(name, offset, pr.start_ns, pr.end_ns, pr.usize,
                   reason="the file ends inside the chunk")
    state.cut = cut
    try:
        plain = decompress_prefix(pr.compression, data)
    except Exception as exc:  # corrupt compressed data: nothing of the chunk is trusted
        cut.reason = f"its compressed data does not decompress ({exc})"
        return
    plain = plain[:pr.usize]
    pos = 0
    while pos + HEAD.size <= len(plain):
        opcode, length = HEAD.unpack_from(plain, pos)
        end_at = pos + HEAD.size + length
        if end_at > len(plain):
            break
        try:
            record = _record(opcode, plain[pos + HEAD.size:end_at])
        except Exception as exc:
            cut.reason = f"corrupt record at uncompressed byte {pos} ({exc})"
            break
        pos = end_at
        cut.salvaged_bytes = pos
        if isinstance(record, Message):
            cut.salvaged_messages += 1
            state.messages += 1
        if record is not None and parse:
            yield record


def damage_line(path: str | os.PathLike[str]) -> str | None:
    """One line saying what is damaged in an MCAP file and what is intact, or None if the
    whole file reads back intact. For readers that found a problem in a finished file."""
    state = ScanState()
    for _ in scan(path, state, parse=False):
        pass
    if state.complete:
        return None
    intact = (f"{state.chunks} intact chunk{'s' * (state.chunks != 1)} ({state.messages} "
              "messages) can be salvaged")
    name = Path(path).name
    if not state.damage:
        return (f"{path} is not a finished MCAP file ({state.stop_reason or 'no footer'}); "
                f"{intact}")
    parts = [d.text() for d in state.damage]
    if state.cut is not None:
        parts.append(f"the file ends inside the chunk at byte {state.cut.offset}")
    return f"{path} is damaged: " + "; ".join(parts).replace(f" of {name}", "") + f"; {intact}"
