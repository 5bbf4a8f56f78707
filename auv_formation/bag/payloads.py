"""The fast path over a finished bag's chunks: every payload of some topics, in file order,
for columnar decoding (:func:`read_payloads`), and each topic's message count and payload
bytes (:func:`topic_stats`, cached per file). Record framing only: nothing is decoded."""

from __future__ import annotations

import os
import struct
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .chunks import HEAD, verified_plain
from .reader import BagLike, finished_reader, open_bag, read_errors

__all__ = ["TopicStats", "read_payloads", "topic_stats"]


@dataclass(frozen=True, slots=True)
class TopicStats:
    """Per-topic totals.

    Attributes
    ----------
    type : str
        ``pkg/msg/Type``.
    count : int
        Number of messages.
    bytes : int
        Total payload size.
    """

    type: str
    count: int
    bytes: int


_MESSAGE_OPCODE = 0x05
_U16 = struct.Struct("<H")
#: a record's opcode and length, and the channel id a message record starts with
_REC = struct.Struct("<BQH")
#: channel_id, sequence, log_time, publish_time before a message record's data
_MESSAGE_HEAD = 22


def _chunk_records(fh: Any, index: Any) -> bytes:
    """The verified uncompressed records of one chunk (located by its chunk index):
    :class:`ValueError` if they do not decompress to the size its header gives or fail its
    CRC."""
    from mcap.data_stream import ReadDataStream
    from mcap.records import Chunk

    fh.seek(index.chunk_start_offset)
    opcode = fh.read(1)
    if opcode != b"\x06":
        raise ValueError(f"no chunk at byte {index.chunk_start_offset} (the chunk index "
                         "points elsewhere)")
    fh.seek(8, os.SEEK_CUR)  # the record length
    chunk = Chunk.read(ReadDataStream(fh))
    return verified_plain(chunk.compression, chunk.data, chunk.uncompressed_size,
                          chunk.uncompressed_crc)


def _scan(path: Path, wanted: set[str]) -> tuple[dict[str, TopicStats],
                                                 dict[str, tuple[str, list[bytes]]]]:
    """One pass over a finished file's chunks: stats of every topic, payloads of ``wanted``
    (file order). Record framing only; nothing is decoded."""
    with open(path, "rb") as fh, read_errors(path):
        _, summary = finished_reader(fh, path)
        topic_of = {cid: ch.topic for cid, ch in summary.channels.items()}
        type_of = {cid: (summary.schemas[ch.schema_id].name
                         if ch.schema_id in summary.schemas else "")
                   for cid, ch in summary.channels.items()}
        counts = dict.fromkeys(topic_of, 0)
        sizes = dict.fromkeys(topic_of, 0)
        keep: dict[int, list[bytes]] = {cid: [] for cid, t in topic_of.items() if t in wanted}
        for index in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
            _scan_chunk(_chunk_records(fh, index), counts, sizes, keep)
    stats: dict[str, TopicStats] = {}
    for cid, topic in topic_of.items():
        old = stats.get(topic)
        stats[topic] = TopicStats(type_of[cid], counts[cid] + (old.count if old else 0),
                                  sizes[cid] + (old.bytes if old else 0))
    payloads: dict[str, tuple[str, list[bytes]]] = {}
    for cid, box in keep.items():
        t = topic_of[cid]
        if t in payloads:
            payloads[t][1].extend(box)
        else:
            payloads[t] = (type_of[cid], box)
    return stats, payloads


def _scan_chunk(data: bytes, counts: dict[int, int], sizes: dict[int, int],
                keep: dict[int, list[bytes]]) -> None:
    """Count (and keep, for the channels in ``keep``) the message records of one chunk's
    uncompressed data: the framing walk of :func:`~.chunks.chunk_records`, with the same
    errors, written out here because the report's bag read spends most of its time in it
    (~450,000 records in the paper bag; one unpack reads a record's opcode, length and
    channel id)."""
    pos, n = 0, len(data)
    unpack_rec, unpack_head = _REC.unpack_from, HEAD.unpack_from
    while pos < n:
        if pos + 11 <= n:
            opcode, length, cid = unpack_rec(data, pos)
        elif pos + 9 <= n:
            opcode, length = unpack_head(data, pos)
            cid = -1
        else:
            raise ValueError(f"record header cut at uncompressed byte {pos}")
        a = pos + 9
        b = a + length
        if b > n:
            raise ValueError(f"record at uncompressed byte {pos} overruns the chunk")
        if opcode == _MESSAGE_OPCODE:
            if cid < 0:  # a message record too short for its channel id
                cid = _U16.unpack_from(data, a)[0]
            counts[cid] += 1  # KeyError: a channel the summary does not know
            sizes[cid] += length - _MESSAGE_HEAD
            box = keep.get(cid)
            if box is not None:
                box.append(data[a + _MESSAGE_HEAD:b])
        pos = b


def read_payloads(path: BagLike, topics: Iterable[str]) -> dict[str, tuple[str, list[bytes]]]:
    """Every payload of each of ``topics``, in file order: ``topic -> (type, [bytes, ...])``
    (one pass over the chunks, no per-message objects beyond the bytes; for columnar
    decoding). Topics without messages are left out.

    Parameters
    ----------
    path : str, os.PathLike or Bag
        See :func:`open_bag`.
    topics : iterable of str
        Topics to read.
    """
    wanted = set(topics)
    out: dict[str, tuple[str, list[bytes]]] = {}
    for f in open_bag(path).files:
        stats, payloads = _scan(f, wanted)
        _STATS_CACHE[_file_key(f)] = stats
        for t, (typ, box) in payloads.items():
            if t in out:
                out[t][1].extend(box)
            elif box:
                out[t] = (typ, box)
    return out


_STATS_CACHE: dict[tuple[str, int, int], dict[str, TopicStats]] = {}


def _file_key(f: Path) -> tuple[str, int, int]:
    st = f.stat()
    return (str(f.resolve()), st.st_size, st.st_mtime_ns)


def topic_stats(path: BagLike) -> dict[str, TopicStats]:
    """Message count and payload bytes per topic, including topics without messages.

    Parameters
    ----------
    path : str, os.PathLike or Bag
        See :func:`open_bag`.

    Returns
    -------
    dict of str to TopicStats
        Keyed by topic, in channel order (cached per file size and modification time).
    """
    total: dict[str, TopicStats] = {}
    for f in open_bag(path).files:
        key = _file_key(f)
        stats = _STATS_CACHE.get(key)
        if stats is None:
            stats = _STATS_CACHE[key] = _scan(f, set())[0]
        for t, st in stats.items():
            old = total.get(t)
            total[t] = st if old is None else TopicStats(st.type, old.count + st.count,
                                                         old.bytes + st.bytes)
    return total
