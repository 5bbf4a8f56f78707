"""Salvage what a bag whose writer never finished still holds.

A recorder killed before :meth:`BagWriter.close` leaves an MCAP file with no summary and no
footer; a copy cut short (disk full, a truncated transfer) may end inside a chunk. Readers
that seek to the footer refuse both. This module reads the file front to back, record by
record, and keeps every schema, channel, metadata record and message it can prove intact:
every message of each complete chunk whose CRC checks out, and, in a chunk cut short, every
record that is complete before the cut (the chunk's compressed data is decompressed as a
stream, zstd or lz4, up to the cut: a stream decompressor returns every complete block it
was given). It then writes what it kept as a new, finished bag with :class:`BagWriter` and
says what was lost: the part of a cut chunk after its last complete record, in uncompressed
bytes, in (estimated) messages and in log time, from the chunk's own header.

A file that does not start with the MCAP magic is refused (:class:`NotMcapError`) before
anything is written; when nothing at all can be salvaged (:class:`NothingSavedError`) nothing
is written either.
"""

from __future__ import annotations

import io
import os
import re
import shutil
import struct
import tempfile
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.reader import SeekingReader
from mcap.records import Channel, Chunk, Message, Metadata, Schema

from .metadata import FileEntry, TopicEntry, bag_metadata_yaml
from .qos import to_v9_profile
from .reader import BagError
from .writer import BagWriter

__all__ = ["NotMcapError", "NothingSavedError", "RecoverReport", "is_complete", "recover"]

_MAGIC = b"\x89MCAP0\r\n"
_HEAD = struct.Struct("<BQ")
#: a chunk record's fixed header: start, end, uncompressed size, CRC, compression length
_CHUNK_HEAD = struct.Struct("<QQQII")


class NotMcapError(BagError):
    """The input is not an MCAP file (no MCAP magic at its start); nothing was touched."""


class NothingSavedError(BagError):
    """Not one message could be salvaged; nothing was written or moved."""

    def __init__(self, message: str, report: RecoverReport) -> None:
        super().__init__(message)
        self.report = report


@dataclass
class CutChunk:
    """A chunk the file ends inside (or whose data is corrupt), and what was read of it.

    Attributes
    ----------
    file : str
        Name of the MCAP file.
    offset : int
        Byte offset of the chunk record in that file.
    start_ns, end_ns : int
        The chunk's message log-time range, from its header.
    uncompressed_size : int
        Uncompressed size of the whole chunk, from its header (bytes).
    salvaged_bytes : int
        Uncompressed bytes of the complete records read before the cut.
    salvaged_messages : int
        Messages among those records.
    reason : str
        Why the chunk could not be read whole.
    """

    file: str
    offset: int
    start_ns: int
    end_ns: int
    uncompressed_size: int
    salvaged_bytes: int = 0
    salvaged_messages: int = 0
    reason: str = ""

    @property
    def lost_bytes(self) -> int:
        """Uncompressed bytes of the chunk after its last complete record."""
        return max(self.uncompressed_size - self.salvaged_bytes, 0)


@dataclass
class RecoverReport:
    """What :func:`recover` found, kept and lost.

    Attributes
    ----------
    source_files : list of pathlib.Path
        The MCAP files read.
    already_complete : bool
        True if every input file was a finished MCAP file (nothing had to be salvaged).
    messages_per_topic : dict of str to int
        Messages kept per topic (topics whose channel survived but kept no message: 0).
    chunks_recovered : int
        Complete chunks read.
    cut_chunks : list of CutChunk
        Chunks the file ends inside (salvaged up to the cut) or that were corrupt.
    bytes_discarded : int
        Bytes after the last complete record of the file (the unfinished tail), over all files.
    stop_reason : str
        Why reading stopped early ("" if every file ended with a valid footer).
    first_log_ns, last_log_ns : int or None
        Log-time range of the messages kept.
    metadata_records : dict of str to dict of str to str
        The MCAP metadata records kept, by name.
    output_dir : pathlib.Path or None
        The bag directory written, None if nothing was written.
    output_file : pathlib.Path or None
        The MCAP file written.
    damaged_backups : list of pathlib.Path
        Where the original files were kept (in-place recovery).
    """

    source_files: list[Path]
    already_complete: bool
    messages_per_topic: dict[str, int] = field(default_factory=dict)
    chunks_recovered: int = 0
    cut_chunks: list[CutChunk] = field(default_factory=list)
    bytes_discarded: int = 0
    stop_reason: str = ""
    first_log_ns: int | None = None
    last_log_ns: int | None = None
    message_record_bytes: int = 0  # uncompressed bytes of the message records kept
    metadata_records: dict[str, dict[str, str]] = field(default_factory=dict)
    output_dir: Path | None = None
    output_file: Path | None = None
    damaged_backups: list[Path] = field(default_factory=list)

    @property
    def total_messages(self) -> int:
        """Messages kept in total."""
        return sum(self.messages_per_topic.values())

    @property
    def messages_from_cut_chunks(self) -> int:
        """Messages kept from chunks the file ends inside."""
        return sum(c.salvaged_messages for c in self.cut_chunks)

    @property
    def lost_bytes(self) -> int:
        """Uncompressed bytes known lost: the unread part of every cut chunk."""
        return sum(c.lost_bytes for c in self.cut_chunks)

    @property
    def lost_messages_estimate(self) -> int:
        """Messages in the unread part of the cut chunks, estimated at the mean size of the
        message records kept (exact when every message has the same size)."""
        if not self.lost_bytes:
            return 0
        if not self.total_messages:
            return 0
        mean = self.message_record_bytes / self.total_messages
        return round(self.lost_bytes / mean) if mean > 0 else 0

    @property
    def lost_window_ns(self) -> tuple[int, int] | None:
        """Log-time range known lost: from the last message kept to the end of the last cut
        chunk (from its header); None if no chunk was cut."""
        cut = [c for c in self.cut_chunks if c.lost_bytes]
        if not cut:
            return None
        end = max(c.end_ns for c in cut)
        start = self.last_log_ns if self.last_log_ns is not None else min(c.start_ns for c in cut)
        return min(start, end), end


@dataclass
class _ScanState:
    name: str = ""
    complete: bool = False
    stop_reason: str = ""
    good_until: int = 0
    size: int = 0
    chunks: int = 0
    cut: CutChunk | None = None


def is_complete(path: str | os.PathLike[str]) -> bool:
    """Whether an MCAP file is finished (footer, trailing magic and readable summary).

    Parameters
    ----------
    path : str or os.PathLike
        An ``.mcap`` file.

    Returns
    -------
    bool
        False for a file a writer never finished.
    """
    try:
        with open(path, "rb") as fh:
            if fh.read(8) != _MAGIC:
                return False
            fh.seek(-8, os.SEEK_END)
            if fh.read(8) != _MAGIC:
                return False
            fh.seek(0)
            SeekingReader(fh).get_summary()
    except Exception:  # any failure means "not a finished file"
        return False
    return True


def _scan(path: Path, state: _ScanState) -> Iterator[Schema | Channel | Message | Metadata]:
    """Yield the records of every intact part of an MCAP file, in file order; a chunk the
    file ends inside yields its records that are complete before the cut."""
    state.name = path.name
    with open(path, "rb") as fh:
        state.size = fh.seek(0, os.SEEK_END)
        fh.seek(0)
        if fh.read(8) != _MAGIC:  # checked before, by _check_magic
            state.stop_reason = f"{path.name}: not an MCAP file (bad magic)"
            return
        offset = 8
        state.good_until = offset
        while True:
            head = fh.read(_HEAD.size)
            if not head:
                state.stop_reason = f"{path.name}: ends at byte {offset} without a footer"
                return
            if len(head) < _HEAD.size:
                state.stop_reason = f"{path.name}: truncated record header at byte {offset}"
                return
            opcode, length = _HEAD.unpack(head)
            if length > state.size - offset - _HEAD.size:
                state.stop_reason = (
                    f"{path.name}: record (opcode {opcode:#04x}) at byte {offset} is cut "
                    f"short ({state.size - offset - _HEAD.size} of {length} bytes; truncated)"
                )
                if opcode == Opcode.CHUNK:
                    yield from _cut_chunk(fh.read(), path.name, offset, state)
                return
            body = fh.read(length)
            try:
                records = _parse(opcode, body)
            except Exception as exc:  # a corrupt record ends the salvage
                state.stop_reason = (
                    f"{path.name}: corrupt record (opcode {opcode:#04x}) at byte {offset}: {exc}"
                )
                if opcode == Opcode.CHUNK:
                    _note_lost_chunk(body, path.name, offset, state, str(exc))
                return
            offset += _HEAD.size + length
            state.good_until = offset
            if opcode == Opcode.CHUNK:
                state.chunks += 1
            if opcode == Opcode.FOOTER:
                if fh.read(8) == _MAGIC:
                    state.complete = True
                    state.good_until = offset + 8
                else:
                    state.stop_reason = f"{path.name}: footer without trailing magic"
                return
            yield from records


def _chunk_head(body: bytes) -> tuple[int, int, int, int, str, int, int] | None:
    """(start, end, uncompressed size, crc, compression, data length, data offset) of a
    chunk record body, or None if even that header is cut."""
    if len(body) < _CHUNK_HEAD.size:
        return None
    start, end, usize, crc, clen = _CHUNK_HEAD.unpack_from(body)
    at = _CHUNK_HEAD.size
    if len(body) < at + clen + 8:
        return None
    compression = body[at : at + clen].decode("utf-8", "replace")
    (dlen,) = struct.unpack_from("<Q", body, at + clen)
    return start, end, usize, crc, compression, dlen, at + clen + 8


def _note_lost_chunk(body: bytes, name: str, offset: int, state: _ScanState,
                     reason: str) -> None:
    head = _chunk_head(body)
    if head is not None:
        start, end, usize = head[0], head[1], head[2]
        state.cut = CutChunk(name, offset, start, end, usize, reason=reason)


def _decompress_prefix(compression: str, data: bytes) -> bytes:
    """Every byte a stream decompressor can produce from the start of a compressed chunk."""
    if compression == "zstd":
        import zstandard

        return zstandard.ZstdDecompressor().decompressobj().decompress(data)
    if compression == "lz4":
        import lz4.frame

        return lz4.frame.LZ4FrameDecompressor().decompress(data)
    if compression == "":
        return data
    raise ValueError(f"unsupported chunk compression {compression!r}")


def _cut_chunk(body: bytes, name: str, offset: int,
               state: _ScanState) -> Iterator[Schema | Channel | Message]:
    """The records of a chunk cut short that are complete before the cut."""
    head = _chunk_head(body)
    if head is None:
        state.stop_reason += "; the cut is inside the chunk's header: nothing of it is readable"
        return
    start, end, usize, _crc, compression, _dlen, data_at = head
    cut = CutChunk(name, offset, start, end, usize, reason="the file ends inside the chunk")
    state.cut = cut
    try:
        plain = _decompress_prefix(compression, body[data_at:])
    except Exception as exc:  # corrupt compressed data: nothing of the chunk is trusted
        cut.reason = f"its compressed data does not decompress ({exc})"
        return
    plain = plain[:usize]
    pos = 0
    while pos + _HEAD.size <= len(plain):
        opcode, length = _HEAD.unpack_from(plain, pos)
        end_at = pos + _HEAD.size + length
        if end_at > len(plain):
            break
        try:
            record = _chunk_record(opcode, plain[pos + _HEAD.size : end_at])
        except Exception as exc:
            cut.reason = f"corrupt record at uncompressed byte {pos} ({exc})"
            break
        pos = end_at
        cut.salvaged_bytes = pos
        if record is not None:
            if isinstance(record, Message):
                cut.salvaged_messages += 1
            yield record


def _chunk_record(opcode: int, body: bytes) -> Schema | Channel | Message | None:
    stream = ReadDataStream(io.BytesIO(body))
    if opcode == Opcode.MESSAGE:
        return Message.read(stream, len(body))
    if opcode == Opcode.CHANNEL:
        return Channel.read(stream)
    if opcode == Opcode.SCHEMA:
        return Schema.read(stream)
    return None


def _parse(opcode: int, body: bytes) -> list[Schema | Channel | Message | Metadata]:
    stream = ReadDataStream(io.BytesIO(body))
    if opcode == Opcode.CHUNK:
        chunk = Chunk.read(stream)
        plain = _decompress_prefix(chunk.compression, chunk.data)
        if len(plain) != chunk.uncompressed_size:
            raise ValueError(f"chunk decompresses to {len(plain)} bytes, its header says "
                             f"{chunk.uncompressed_size}")
        if chunk.uncompressed_crc and zlib.crc32(plain) != chunk.uncompressed_crc:
            raise ValueError("chunk CRC mismatch")
        out: list[Schema | Channel | Message | Metadata] = []
        pos = 0
        while pos < len(plain):
            op, length = _HEAD.unpack_from(plain, pos)
            record = _chunk_record(op, plain[pos + _HEAD.size : pos + _HEAD.size + length])
            pos += _HEAD.size + length
            if record is not None:
                out.append(record)
        return out
    if opcode == Opcode.SCHEMA:
        return [Schema.read(stream)]
    if opcode == Opcode.CHANNEL:
        return [Channel.read(stream)]
    if opcode == Opcode.MESSAGE:
        return [Message.read(stream, len(body))]
    if opcode == Opcode.METADATA:
        return [Metadata.read(stream)]
    return []


def _check_magic(files: list[Path]) -> None:
    """Refuse (before anything is written) any input that is not an MCAP file."""
    for f in files:
        try:
            with open(f, "rb") as fh:
                head = fh.read(8)
        except OSError as exc:
            raise BagError(f"{f}: cannot read ({exc.strerror})") from None
        if head != _MAGIC:
            what = "an empty file" if not head else f"starts with {head[:8]!r}"
            raise NotMcapError(f"{f} is not an MCAP file ({what}; an MCAP file starts with "
                               f"the bytes {_MAGIC!r}); nothing was changed")


def _source_files(path: Path) -> tuple[Path, list[Path], dict | None]:
    """(bag directory, MCAP files, parsed metadata.yaml info or None)."""
    if path.is_file():
        return path.parent, [path], None
    if path.exists() and not path.is_dir():
        raise BagError(f"{path} is not a bag: neither a directory nor a regular file")
    if not path.is_dir():
        raise FileNotFoundError(f"no bag at {path}")
    info = None
    meta = path / "metadata.yaml"
    if meta.is_file():
        try:
            info = yaml.safe_load(meta.read_text(encoding="utf-8"))["rosbag2_bagfile_information"]
            listed = [path / Path(str(x)).name for x in info["relative_file_paths"]]
        except (yaml.YAMLError, KeyError, TypeError):
            info, listed = None, []
        if listed and all(f.is_file() for f in listed):
            return path, listed, info
    found = sorted(path.glob("*.mcap"))
    odd = [str(f) for f in found if not f.is_file()]
    if odd:  # a FIFO or a device would block the reader
        raise BagError(f"{path}: not regular files: {odd}")
    if not found:
        raise FileNotFoundError(f"no .mcap file in {path}")
    return path, found, info


def _unique(path: Path) -> Path:
    candidate, n = path, 0
    while candidate.exists():
        n += 1
        candidate = path.with_name(f"{path.name}.{n}")
    return candidate


#: bytes of a message record in a chunk besides its payload (opcode, length, channel id,
#: sequence, log and publish time)
_MESSAGE_OVERHEAD = 1 + 8 + 2 + 4 + 8 + 8


def _copy_into(writer: BagWriter, files: list[Path], report: RecoverReport) -> None:
    reasons: list[str] = []
    first, last, record_bytes = None, None, 0
    for index, path in enumerate(files):
        state = _ScanState()
        schemas: dict[int, Schema] = {}
        topic_of: dict[int, str] = {}
        write = writer.write
        for record in _scan(path, state):
            if isinstance(record, Message):
                topic = topic_of.get(record.channel_id)
                if topic is not None:
                    write(topic, record.data, record.log_time, record.publish_time, record.sequence)
                    t = record.log_time
                    first = t if first is None or t < first else first
                    last = t if last is None or t > last else last
                    record_bytes += _MESSAGE_OVERHEAD + len(record.data)
            elif isinstance(record, Channel):
                _add_channel(writer, record, schemas, topic_of, index, reasons)
            elif isinstance(record, Schema):
                schemas.setdefault(record.id, record)
            elif record.name != "rosbag2":
                writer.add_metadata(record.name, dict(record.metadata))
                report.metadata_records[record.name] = dict(record.metadata)
        report.chunks_recovered += state.chunks
        report.bytes_discarded += max(state.size - state.good_until, 0)
        if state.cut is not None:
            report.cut_chunks.append(state.cut)
        if not state.complete:
            reasons.append(state.stop_reason)
    report.stop_reason = "; ".join(r for r in reasons if r)
    report.messages_per_topic = writer.message_counts
    report.first_log_ns, report.last_log_ns = first, last
    report.message_record_bytes = record_bytes


def _add_channel(
    writer: BagWriter,
    channel: Channel,
    schemas: dict[int, Schema],
    topic_of: dict[int, str],
    index: int,
    reasons: list[str],
) -> None:
    if channel.id in topic_of:
        return
    schema = schemas.get(channel.schema_id)
    if schema is None:
        reasons.append(f"file {index}: channel {channel.topic} has no schema; skipped")
        return
    known = writer.topics.get(channel.topic)
    if known is None:
        writer.add_raw_topic(
            channel.topic,
            schema.name,
            schema_encoding=schema.encoding,
            schema_data=schema.data,
            channel_metadata=dict(channel.metadata),
            message_encoding=channel.message_encoding,
        )
    elif known.type_name != schema.name:
        reasons.append(f"file {index}: {channel.topic} changes type; later channel skipped")
        return
    topic_of[channel.id] = channel.topic


def _summary_metadata_yaml(path: Path, custom: dict[str, str] | None) -> tuple[str, dict]:
    """metadata.yaml text and per-topic counts of a finished MCAP file, from its summary."""
    with open(path, "rb") as fh:
        summary = SeekingReader(fh).get_summary()
    if summary is None or summary.statistics is None:
        raise ValueError(f"{path} has no statistics; cannot build metadata.yaml")
    stats = summary.statistics
    topics: list[TopicEntry] = []
    counts: dict[str, int] = {}
    for channel in summary.channels.values():
        schema = summary.schemas.get(channel.schema_id)
        qos_text = channel.metadata.get("offered_qos_profiles", "")
        profiles = [to_v9_profile(p) for p in (yaml.safe_load(qos_text) if qos_text else []) or []]
        count = stats.channel_message_counts.get(channel.id, 0)
        counts[channel.topic] = counts.get(channel.topic, 0) + count
        topics.append(
            TopicEntry(
                name=channel.topic,
                type=schema.name if schema is not None else "",
                offered_qos_profiles=profiles,
                type_description_hash=channel.metadata.get("topic_type_hash", ""),
                message_count=count,
                serialization_format=channel.message_encoding,
            )
        )
    start = stats.message_start_time
    entry = FileEntry(path.name, start, stats.message_end_time - start, stats.message_count)
    return bag_metadata_yaml(topics, [entry], custom), counts


def recover(
    directory_or_file: str | os.PathLike[str],
    out_dir: str | os.PathLike[str] | None = None,
    *,
    chunk_size: int = 1 << 20,
) -> RecoverReport:
    """Salvage an unfinished MCAP bag into a finished one.

    Parameters
    ----------
    directory_or_file : str or os.PathLike
        A bag directory (the files its ``metadata.yaml`` lists, else every ``*.mcap`` in it)
        or one ``.mcap`` file.
    out_dir : str or os.PathLike, optional
        Write the salvaged bag here (a new or empty directory; its MCAP file is named
        ``<out_dir name>_0.mcap``) and leave the input untouched. By default the bag is
        repaired in place: the new bag is written to a temporary directory next to it, each
        original file is renamed to ``<name>.damaged`` and the new ``.mcap`` and
        ``metadata.yaml`` are moved in. An input that is already complete is then left as it
        is (only a missing ``metadata.yaml`` is added).
    chunk_size : int, optional
        Chunk size of the new file.

    Returns
    -------
    RecoverReport
        Messages kept per topic, what was lost, whether the input was complete, where the
        results are.

    Raises
    ------
    NotMcapError
        If an input file is not MCAP (checked first; nothing is touched).
    NothingSavedError
        If not one message could be salvaged (nothing is written or moved).
    FileExistsError
        If ``out_dir`` exists and is not empty.
    """
    src = Path(directory_or_file)
    bag_dir, files, info = _source_files(src)
    _check_magic(files)
    custom = (info or {}).get("custom_data") or None
    report = RecoverReport(source_files=list(files), already_complete=all(map(is_complete, files)))

    if out_dir is None and report.already_complete:
        return _complete_in_place(src, bag_dir, files, custom, report)

    target = Path(out_dir) if out_dir is not None else None
    if target is not None and target.exists() and (not target.is_dir() or any(target.iterdir())):
        raise FileExistsError(f"{target} exists and is not an empty directory")
    parent = (target.parent if target is not None else bag_dir.parent).resolve()
    if not parent.is_dir():
        raise FileNotFoundError(f"{parent} does not exist")
    tmp_root = Path(tempfile.mkdtemp(prefix=f".{bag_dir.name}.recover-", dir=parent))
    try:
        name = target.name if target is not None else bag_dir.name
        file_name = src.name if target is None and src.is_file() else None
        with _SalvageWriter(tmp_root / name, chunk_size, file_name, custom) as writer:
            _copy_into(writer, files, report)
        if report.total_messages == 0:
            raise NothingSavedError(
                f"nothing could be saved from {src}: not one complete message before "
                f"{report.stop_reason or 'the end'}; nothing was changed", report)
        if target is not None:
            if target.exists():
                target.rmdir()  # empty, checked above
            os.replace(tmp_root / name, target)
            report.output_dir, report.output_file = target, target / writer.path.name
            return report
        for original in files:
            backup = _unique(original.with_name(original.name + ".damaged"))
            os.replace(original, backup)
            report.damaged_backups.append(backup)
        final = bag_dir / writer.path.name
        os.replace(writer.path, final)
        if _may_write_metadata(src, bag_dir):
            os.replace(writer.metadata_path, bag_dir / "metadata.yaml")
        report.output_dir, report.output_file = bag_dir, final
    finally:
        shutil.rmtree(tmp_root, ignore_errors=True)
    return report


class _SalvageWriter:
    """BagWriter that is abandoned (file closed unfinished) if the salvage itself fails."""

    def __init__(self, path: Path, chunk_size: int, file_name: str | None, custom: dict | None):
        self.bag = BagWriter(path, chunk_size, file_name=file_name, custom_data=custom)

    def __enter__(self) -> BagWriter:
        return self.bag

    def __exit__(self, exc_type: type[BaseException] | None, *_: object) -> None:
        if exc_type is None:
            self.bag.close()
        else:
            self.bag.abort()


def _may_write_metadata(src: Path, bag_dir: Path) -> bool:
    """A recovered single file may own ``metadata.yaml`` unless it describes other files, or
    (with no ``metadata.yaml`` yet) unless the file is not named as a bag's file
    (``<directory>_<n>.mcap``): a lone file elsewhere does not turn its directory into a bag."""
    meta = bag_dir / "metadata.yaml"
    if src.is_dir():
        return True
    if not meta.exists():
        return re.fullmatch(re.escape(bag_dir.name) + r"_\d+\.mcap", src.name) is not None
    try:
        info = yaml.safe_load(meta.read_text(encoding="utf-8"))["rosbag2_bagfile_information"]
        listed = [Path(str(x)).name for x in info["relative_file_paths"]]
    except (yaml.YAMLError, KeyError, TypeError):
        return False
    return listed == [src.name]


def _complete_in_place(
    src: Path,
    bag_dir: Path,
    files: list[Path],
    custom: dict[str, str] | None,
    report: RecoverReport,
) -> RecoverReport:
    counts: dict[str, int] = {}
    texts: list[str] = []
    for path in files:
        text, file_counts = _summary_metadata_yaml(path, custom)
        texts.append(text)
        for topic, n in file_counts.items():
            counts[topic] = counts.get(topic, 0) + n
    report.messages_per_topic = counts
    meta = bag_dir / "metadata.yaml"
    if len(files) == 1 and not meta.exists() and _may_write_metadata(src, bag_dir):
        meta.write_text(texts[0], encoding="utf-8")
        report.output_dir, report.output_file = bag_dir, files[0]
    return report
