"""A chunked MCAP writer whose chunks lose at most one record to a cut.

What :class:`~auv_formation.bag.writer.BagWriter` writes with. It differs from the ``mcap``
library's writer in two ways, both for what a damaged or cut file still holds:

* **One compressed block per record.** Each record of a chunk is compressed as it arrives
  and the compressor is flushed at its end (zstd ``FLUSH_BLOCK``; lz4 frames with
  ``auto_flush``), so every record ends a block. The chunk is still one ordinary zstd (or
  lz4) frame that every MCAP reader decompresses whole; a stream decompressor given the
  first bytes of it returns every block complete in them, which is every record complete
  before a cut. (One frame of 128 KiB blocks, as the ``mcap`` writer makes, loses the whole
  block a cut falls in: 34 messages of a complete-looking chunk were measured lost, and a
  cut one byte before a chunk's end saved nothing of it.)
* **Schemas and channels outside chunks**, written when they are registered, so a lost
  chunk never takes the channel declarations of later chunks with it.

The rest is the MCAP format as the ``mcap`` library writes it: chunk and message index
records after each chunk, a summary (schemas, channels, statistics, chunk and metadata
indexes, summary offsets) and a footer with the summary's CRC. The uncompressed data of each
chunk carries its CRC.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Callable
from typing import Any

from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

__all__ = ["COMPRESSIONS", "McapWriter"]

MAGIC = b"\x89MCAP0\r\n"
COMPRESSIONS = ("zstd", "lz4", "")
#: opcode, record length, channel id, sequence, log time, publish time of a message record
_MESSAGE = struct.Struct("<BQHIQQ")
_MESSAGE_BODY = 2 + 4 + 8 + 8
_HEAD = struct.Struct("<BQ")


class _Blocks:
    """Compresses the records of one chunk, one block per record."""

    def __init__(self, compression: str, level: int) -> None:
        self.parts: list[bytes] = []
        self.size = 0
        if compression == "zstd":
            import zstandard

            self._c: Any = zstandard.ZstdCompressor(level=level).compressobj()
            flush = zstandard.COMPRESSOBJ_FLUSH_BLOCK
            self._end: Callable[[], bytes] = lambda: self._c.flush(flush)
        elif compression == "lz4":
            import lz4.frame

            self._c = lz4.frame.LZ4FrameCompressor(auto_flush=True)
            self._add(self._c.begin())
            self._end = bytes
        else:
            self._c = None
            self._end = bytes

    def _add(self, data: bytes) -> None:
        if data:
            self.parts.append(data)
            self.size += len(data)

    def add(self, record: bytes) -> None:
        """Compress one record and end the block with it."""
        if self._c is None:
            self._add(record)
            return
        self._add(self._c.compress(record))
        self._add(self._end())

    def finish(self) -> bytes:
        """The whole compressed stream (the frame closed)."""
        if self._c is not None:
            self._add(self._c.flush())
        return b"".join(self.parts)


class McapWriter:
    """Write a chunked MCAP file to ``sink`` (anything with ``write`` and ``tell``).

    Parameters
    ----------
    sink : object
        Output stream; everything is handed to it in whole records (a chunk with its message
        indexes in one ``write`` call).
    chunk_size : int
        Uncompressed chunk size (bytes) at which a chunk is closed and written.
    compression : {"zstd", "lz4", ""}
        Chunk compression.
    level : int, optional
        zstd level (default -1, zstd's first fast level: one block per record of a run's
        varying payloads costs 2.7 us at -1 against 4.6 us at zstd's default 3, for a
        compression ratio of 5.9 against 6.1; docs/performance.md, "Composed graph, part 2").
    """

    def __init__(self, sink: Any, chunk_size: int, compression: str, level: int = -1) -> None:
        if compression not in COMPRESSIONS:
            raise ValueError(f"compression must be one of {COMPRESSIONS}, got {compression!r}")
        self._sink = sink
        self._chunk_size = chunk_size
        self._compression = compression
        self._level = level
        self._schemas: dict[int, Schema] = {}
        self._channels: dict[int, Channel] = {}
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._counts: dict[int, int] = {}
        self._messages = 0
        self._metadata = 0
        self._start = self._end = 0
        self._new_chunk()

    # ------------------------------------------------------------------ records

    def _write(self, data: bytes) -> None:
        self._sink.write(data)

    def _record(self, record: Any) -> bytes:
        builder = RecordBuilder()
        record.write(builder)
        return builder.end()

    def start(self, profile: str, library: str) -> None:
        """Magic and header record."""
        self._write(MAGIC + self._record(Header(profile=profile, library=library)))

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        """Write a schema record at once (outside any chunk); return its id."""
        schema = Schema(id=len(self._schemas) + 1, name=name, encoding=encoding, data=data)
        self._schemas[schema.id] = schema
        self._write(self._record(schema))
        return schema.id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int,
                         metadata: dict[str, str]) -> int:
        """Write a channel record at once (outside any chunk); return its id."""
        channel = Channel(id=len(self._channels) + 1, topic=topic, schema_id=schema_id,
                          message_encoding=message_encoding, metadata=dict(metadata))
        self._channels[channel.id] = channel
        self._counts[channel.id] = 0
        self._write(self._record(channel))
        return channel.id

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """Write a metadata record at once (between chunks)."""
        record = self._record(Metadata(name=name, metadata=data))
        self._metadata_indexes.append(MetadataIndex(offset=self._sink.tell(),
                                                    length=len(record), name=name))
        self._metadata += 1
        self._write(record)

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int,
                    sequence: int = 0) -> None:
        """Add a message to the chunk in progress (written once the chunk is full)."""
        record = _MESSAGE.pack(Opcode.MESSAGE, _MESSAGE_BODY + len(data), channel_id,
                               sequence, log_time, publish_time) + data
        index = self._index.get(channel_id)
        if index is None:
            index = self._index[channel_id] = []
        index.append((log_time, self._usize))
        self._usize += len(record)
        self._crc = zlib.crc32(record, self._crc)
        self._blocks.add(record)
        if self._chunk_messages == 0:
            self._chunk_start = self._chunk_end = log_time
        else:
            self._chunk_start = min(self._chunk_start, log_time)
            self._chunk_end = max(self._chunk_end, log_time)
        if self._messages == 0:
            self._start = self._end = log_time
        else:
            self._start, self._end = min(self._start, log_time), max(self._end, log_time)
        self._chunk_messages += 1
        self._messages += 1
        self._counts[channel_id] += 1
        if self._usize >= self._chunk_size:
            self.flush()

    # ------------------------------------------------------------------ chunks

    def _new_chunk(self) -> None:
        self._blocks = _Blocks(self._compression, self._level)
        self._index: dict[int, list[tuple[int, int]]] = {}
        self._usize = 0
        self._crc = 0
        self._chunk_messages = 0
        self._chunk_start = self._chunk_end = 0

    def flush(self) -> None:
        """Close the chunk in progress (if it holds a message) and write it with its message
        indexes, in one write."""
        if self._chunk_messages == 0:
            return
        data = self._blocks.finish()
        name = self._compression.encode()
        body = struct.pack("<QQQII", self._chunk_start, self._chunk_end, self._usize,
                           self._crc, len(name)) + name + struct.pack("<Q", len(data))
        chunk = _HEAD.pack(Opcode.CHUNK, len(body) + len(data)) + body
        start = self._sink.tell()
        index_at = start + len(chunk) + len(data)
        offsets, indexes = {}, []
        for cid, entries in self._index.items():
            offsets[cid] = index_at + sum(map(len, indexes))
            flat = struct.pack(f"<{2 * len(entries)}Q", *(x for e in entries for x in e))
            indexes.append(_HEAD.pack(Opcode.MESSAGE_INDEX, 6 + len(flat))
                           + struct.pack("<HI", cid, len(flat)) + flat)
        tail = b"".join(indexes)
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=self._chunk_start, message_end_time=self._chunk_end,
            chunk_start_offset=start, chunk_length=len(chunk) + len(data),
            message_index_offsets=offsets, message_index_length=len(tail),
            compression=self._compression, compressed_size=len(data),
            uncompressed_size=self._usize))
        self._new_chunk()
        self._write(b"".join((chunk, data, tail)))

    # ------------------------------------------------------------------ summary

    def finish(self) -> None:
        """Close the last chunk, write the data end record, the summary and the footer."""
        self.flush()
        self._write(self._record(DataEnd(data_section_crc=0)))
        summary_start = self._sink.tell()
        groups: list[tuple[int, list[Any]]] = [
            (Opcode.SCHEMA, list(self._schemas.values())),
            (Opcode.CHANNEL, list(self._channels.values())),
            (Opcode.STATISTICS, [Statistics(
                attachment_count=0, channel_count=len(self._channels),
                channel_message_counts=dict(self._counts), chunk_count=len(self._chunk_indexes),
                message_count=self._messages, message_end_time=self._end,
                message_start_time=self._start, metadata_count=self._metadata,
                schema_count=len(self._schemas))]),
            (Opcode.CHUNK_INDEX, self._chunk_indexes),
            (Opcode.METADATA_INDEX, self._metadata_indexes),
        ]
        builder = RecordBuilder()
        offsets = []
        for opcode, records in groups:
            if not records:
                continue
            at = builder.count
            for r in records:
                r.write(builder)
            offsets.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + at,
                                         group_length=builder.count - at))
        offsets_start = summary_start + builder.count
        for o in offsets:
            o.write(builder)
        summary = builder.end()
        head = struct.pack("<BQQQ", Opcode.FOOTER, 8 + 8 + 4, summary_start, offsets_start)
        crc = zlib.crc32(head, zlib.crc32(summary))
        footer = self._record(Footer(summary_start=summary_start,
                                     summary_offset_start=offsets_start, summary_crc=crc))
        self._write(summary + footer + MAGIC)
