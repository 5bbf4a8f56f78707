"""Salvage the complete chunks of an MCAP bag whose writer never finished.

A recorder killed before :meth:`BagWriter.close` leaves an MCAP file with no summary and no
footer, possibly ending inside a chunk. Readers that seek to the footer refuse it. This
module reads the file front to back (the non-seeking way), record by record, keeps every
schema, channel, metadata record and every message of each chunk that is complete and whose
CRC checks out, stops cleanly at the first truncated or corrupt record, and writes what it
kept as a new, finished bag with :class:`BagWriter` (same topics, schemas and channel
metadata; ``metadata.yaml`` included).
"""

from __future__ import annotations

import io
import os
import shutil
import struct
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.reader import SeekingReader
from mcap.records import Channel, Chunk, Message, Metadata, Schema
from mcap.stream_reader import breakup_chunk

from .metadata import FileEntry, TopicEntry, bag_metadata_yaml
from .qos import to_v9_profile
from .writer import BagWriter

__all__ = ["RecoverReport", "is_complete", "recover"]

_MAGIC = b"\x89MCAP0\r\n"
_HEAD = struct.Struct("<BQ")


@dataclass
class RecoverReport:
    """What :func:`recover` found and kept.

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
    bytes_discarded : int
        Bytes after the last good record (the truncated or corrupt tail), over all files.
    stop_reason : str
        Why reading stopped early ("" if every file ended with a valid footer).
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
    bytes_discarded: int = 0
    stop_reason: str = ""
    output_dir: Path | None = None
    output_file: Path | None = None
    damaged_backups: list[Path] = field(default_factory=list)

    @property
    def total_messages(self) -> int:
        """Messages kept in total."""
        return sum(self.messages_per_topic.values())


@dataclass
class _ScanState:
    complete: bool = False
    stop_reason: str = ""
    good_until: int = 0
    size: int = 0
    chunks: int = 0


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
    """Yield the records of every intact part of an MCAP file, in file order."""
    with open(path, "rb") as fh:
        state.size = fh.seek(0, os.SEEK_END)
        fh.seek(0)
        if fh.read(8) != _MAGIC:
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
                    f"{path.name}: record (opcode {opcode:#04x}) at byte {offset} is truncated"
                )
                return
            body = fh.read(length)
            try:
                records = _parse(opcode, body)
            except Exception as exc:  # a corrupt record ends the salvage
                state.stop_reason = (
                    f"{path.name}: corrupt record (opcode {opcode:#04x}) at byte {offset}: {exc}"
                )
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


def _parse(opcode: int, body: bytes) -> list[Schema | Channel | Message | Metadata]:
    stream = ReadDataStream(io.BytesIO(body))
    if opcode == Opcode.CHUNK:
        chunk = Chunk.read(stream)
        return [
            r
            for r in breakup_chunk(chunk, validate_crc=True)
            if isinstance(r, Schema | Channel | Message)
        ]
    if opcode == Opcode.SCHEMA:
        return [Schema.read(stream)]
    if opcode == Opcode.CHANNEL:
        return [Channel.read(stream)]
    if opcode == Opcode.MESSAGE:
        return [Message.read(stream, len(body))]
    if opcode == Opcode.METADATA:
        return [Metadata.read(stream)]
    return []


def _source_files(path: Path) -> tuple[Path, list[Path], dict | None]:
    """(bag directory, MCAP files, parsed metadata.yaml info or None)."""
    if path.is_file():
        return path.parent, [path], None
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
    if not found:
        raise FileNotFoundError(f"no .mcap file in {path}")
    return path, found, info


def _unique(path: Path) -> Path:
    candidate, n = path, 0
    while candidate.exists():
        n += 1
        candidate = path.with_name(f"{path.name}.{n}")
    return candidate


def _copy_into(writer: BagWriter, files: list[Path], report: RecoverReport) -> None:
    reasons: list[str] = []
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
            elif isinstance(record, Channel):
                _add_channel(writer, record, schemas, topic_of, index, reasons)
            elif isinstance(record, Schema):
                schemas.setdefault(record.id, record)
            elif record.name != "rosbag2":
                writer.add_metadata(record.name, dict(record.metadata))
        report.chunks_recovered += state.chunks
        report.bytes_discarded += max(state.size - state.good_until, 0)
        if not state.complete:
            reasons.append(state.stop_reason)
    report.stop_reason = "; ".join(r for r in reasons if r)
    report.messages_per_topic = writer.message_counts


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
        Messages kept per topic, whether the input was complete, where the results are.
    """
    src = Path(directory_or_file)
    bag_dir, files, info = _source_files(src)
    custom = (info or {}).get("custom_data") or None
    report = RecoverReport(source_files=list(files), already_complete=all(map(is_complete, files)))

    if out_dir is None and report.already_complete:
        return _complete_in_place(src, bag_dir, files, custom, report)

    if out_dir is not None:
        target = Path(out_dir)
        if target.exists() and any(target.iterdir()):
            raise FileExistsError(f"{target} exists and is not empty")
        with _SalvageWriter(target, chunk_size, None, custom) as writer:
            _copy_into(writer, files, report)
        report.output_dir, report.output_file = target, writer.path
        return report

    tmp_root = Path(tempfile.mkdtemp(prefix=f".{bag_dir.name}.recover-", dir=bag_dir.parent))
    try:
        file_name = src.name if src.is_file() else None
        with _SalvageWriter(tmp_root / bag_dir.name, chunk_size, file_name, custom) as writer:
            _copy_into(writer, files, report)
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
    """A recovered single file may own ``metadata.yaml`` unless it describes other files."""
    meta = bag_dir / "metadata.yaml"
    if src.is_dir() or not meta.exists():
        return True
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
