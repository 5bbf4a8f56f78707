"""The summary section of a finished MCAP file: whether the footer's CRC proves it, and the
schemas and channels it repeats (so they are known even when the chunk or record that
declared them is lost)."""

from __future__ import annotations

import io
import mmap
import os
import struct
import zlib
from typing import IO

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Schema

from .chunks import HEAD, MAGIC

__all__ = ["FOOTER", "summary_problem", "summary_records"]

#: bytes of the footer record (opcode, length, summary start, summary offset start, crc)
FOOTER = 1 + 8 + 8 + 8 + 4
_U64 = struct.Struct("<Q")


def summary_problem(fh: IO[bytes] | mmap.mmap) -> str:
    """Why the summary section of a finished MCAP file cannot be trusted (the footer points
    outside the file, or the summary fails the footer's CRC), "" if it can or if the file
    is not finished (no footer to check against). Leaves ``fh`` at offset 0."""
    try:
        fh.seek(0, os.SEEK_END)  # mmap.seek returns None
        size = fh.tell()
        foot = size - 8 - FOOTER
        if foot < 8:
            return ""
        fh.seek(foot)
        tail = fh.read(FOOTER + 8)
        if tail[-8:] != MAGIC or tail[0] != Opcode.FOOTER:
            return ""
        start, _offsets, crc = struct.unpack_from("<QQI", tail, 9)
        if start == 0:
            return ""
        if not 8 <= start <= foot:
            return "the footer points outside the file"
        if not crc:
            return ""
        fh.seek(start)
        if zlib.crc32(tail[:9 + 16], zlib.crc32(fh.read(foot - start))) != crc:
            return "the summary section fails its CRC"
        return ""
    finally:
        fh.seek(0)


def summary_records(mm: mmap.mmap, size: int) -> tuple[list[Schema | Channel], str, bool]:
    """(schemas and channels of a finished file's summary, "" or why the summary is
    damaged, whether the summary indexes chunks); nothing for an unfinished file.

    A summary that indexes chunks was written by a writer that chunks, and such a writer
    (this project's, the ``mcap`` libraries', rosbag2's with chunking on) puts every message
    in a chunk: :func:`auv_formation.bag.scan.scan` then takes a message record outside a
    chunk for damage (a flipped bit turns a channel record, opcode 0x04, into one, 0x05)."""
    problem = summary_problem(mm)
    foot = size - 8 - FOOTER
    if problem or foot < 8 or mm[size - 8:] != MAGIC or mm[foot] != Opcode.FOOTER:
        return [], problem, False
    (start,) = _U64.unpack_from(mm, foot + 9)
    out: list[Schema | Channel] = []
    chunked = False
    pos = start
    while 0 < pos < foot:
        opcode, length = HEAD.unpack_from(mm, pos)
        end = pos + 9 + length
        if end > foot:
            return out, "the summary section is misframed", False
        chunked = chunked or opcode == Opcode.CHUNK_INDEX
        if opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
            stream = ReadDataStream(io.BytesIO(mm[pos + 9:end]))
            try:
                out.append(Schema.read(stream) if opcode == Opcode.SCHEMA
                           else Channel.read(stream))
            except Exception:  # a summary without a CRC can be damaged unseen
                return out, "the summary section does not parse", False
        pos = end
    return out, "", chunked
