"""A rosbag2-compatible MCAP bag writer for already-serialised CDR messages.

A bag is a directory ``NAME/`` with ``NAME_0.mcap`` (profile ``ros2``, ``ros2msg`` schemas,
``cdr`` channels carrying ``offered_qos_profiles`` and ``topic_type_hash``) and, written at
:meth:`BagWriter.close`, ``metadata.yaml`` (``rosbag2_bagfile_information`` version 9).

The file is chunked and every finished chunk is handed to the operating system at once (the
output stream is unbuffered), so a writer killed with SIGKILL leaves every finished chunk
intact on disk, and each record of a chunk ends a compressed block
(:mod:`auv_formation.bag.mcap_writer`), so a file cut inside a chunk (a full disk, a
truncated copy) keeps every record before the cut: :func:`auv_formation.bag.recover.recover`
salvages them. A write that fails (a full disk) raises :class:`BagWriteError` saying which
file to recover, and the writer writes nothing more (both in :mod:`auv_formation.bag.sink`).

One file: it holds one class, :class:`BagWriter` (and the counts of a topic it keeps), whose
methods share one open MCAP stream, its topic table and the age of the chunk in progress;
about half of its lines are the numpydoc documentation of that public class.
"""

from __future__ import annotations

import os
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

import yaml

from .atomic import write_text
from .mcap_writer import McapWriter
from .metadata import FileEntry, TopicEntry, bag_metadata_yaml
from .qos import to_v9_profile
from .schema import message_definition, normalize_type_name, type_hash
from .sink import BagWriteError, UnbufferedSink

__all__ = ["LIBRARY", "BagWriteError", "BagWriter", "TopicInfo"]


def _library() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        ours = version("auv-formation")
    except PackageNotFoundError:
        ours = "0+unknown"
    try:
        theirs = version("mcap")
    except PackageNotFoundError:
        theirs = "unknown"
    return f"auv-formation/{ours} auv_formation.bag (mcap-python/{theirs})"


#: The MCAP header ``library`` string of bags written here.
LIBRARY = _library()

_COMPRESSION = {"zstd": "zstd", "lz4": "lz4", "none": "", "": ""}


@dataclass(slots=True)
class TopicInfo:
    """A topic of a bag being written, with running counts.

    Attributes
    ----------
    name, type_name : str
        Topic and ``pkg/msg/Type``.
    channel_id, schema_id : int
        MCAP record ids.
    qos_yaml : str
        The channel's ``offered_qos_profiles`` string.
    type_hash : str
        The channel's ``topic_type_hash``.
    message_count, byte_count : int
        Messages written so far and their total payload size.
    next_sequence : int
        Sequence number the next message gets (per channel, starting at 1).
    """

    name: str
    type_name: str
    channel_id: int
    schema_id: int
    qos_yaml: str
    type_hash: str
    message_count: int = 0
    byte_count: int = 0
    next_sequence: int = 1


class BagWriter:
    """Write a rosbag2 (Jazzy) MCAP bag directory from serialised CDR messages.

    Parameters
    ----------
    directory : str or pathlib.Path
        The bag directory; created if missing. The MCAP file inside must not exist yet.
    chunk_size : int, optional
        Uncompressed chunk size in bytes at which a chunk is closed and written (default 1 MiB).
        A killed writer loses at most the chunk in progress.
    max_chunk_age_s : float, optional
        Also close the chunk in progress once its first message is this old (wall-clock
        seconds, checked at every :meth:`write` and by :meth:`flush_if_older`), so a killed
        writer loses at most about that much recording time. Default: no age limit.
    compression : {"zstd", "lz4", "none"}, optional
        Chunk compression (default ``"zstd"``).
    file_name : str, optional
        Name of the MCAP file, default ``<directory name>_0.mcap`` (rosbag2's naming).
    custom_data : Mapping of str to str, optional
        rosbag2 ``custom_data`` written into ``metadata.yaml``.

    Notes
    -----
    Not thread-safe: call from one thread (e.g. a single-threaded executor's callbacks).
    Message payloads are stored as given; time stamps are integer nanoseconds (pass simulated
    time as ``log_time_ns``; ``publish_time_ns`` defaults to it).

    Examples
    --------
    >>> with BagWriter(tmp / "run") as bag:  # doctest: +SKIP
    ...     bag.add_topic("/clock", "rosgraph_msgs/msg/Clock", qos_yaml)
    ...     bag.write("/clock", cdr_bytes, log_time_ns=t_ns)
    """

    def __init__(
        self,
        directory: str | os.PathLike[str],
        chunk_size: int = 1 << 20,
        *,
        compression: str = "zstd",
        file_name: str | None = None,
        custom_data: Mapping[str, str] | None = None,
        max_chunk_age_s: float | None = None,
    ) -> None:
        if max_chunk_age_s is not None and not max_chunk_age_s > 0:
            raise ValueError(f"max_chunk_age_s must be positive, got {max_chunk_age_s}")
        if compression not in _COMPRESSION:
            raise ValueError(f"compression must be one of {sorted(_COMPRESSION)}")
        if chunk_size <= 0:
            raise ValueError(f"chunk_size must be positive, got {chunk_size}")
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.path = self.directory / (file_name or f"{self.directory.name}_0.mcap")
        self.metadata_path = self.directory / "metadata.yaml"
        self.custom_data: dict[str, str] = dict(custom_data or {})
        self._sink = UnbufferedSink(self.path)
        self._writer = McapWriter(self._sink, chunk_size, _COMPRESSION[compression])
        self._writer.start(profile="ros2", library=LIBRARY)
        self._add_message = self._writer.add_message
        self._topics: dict[str, TopicInfo] = {}
        self._qos_profiles: dict[str, list[dict[str, Any]]] = {}
        self._schemas: dict[str, int] = {}
        self._start_ns = 2**63 - 1
        self._end_ns = -1
        self._closed = False
        self._max_age = max_chunk_age_s
        #: wall time of the first message not yet on disk, and the file size at that moment
        #: (the sink is unbuffered: the size grows exactly when the MCAP writer closes a chunk)
        self._chunk_t0: float | None = None
        self._chunk_t0_pos = 0

    # ------------------------------------------------------------------ topics

    def add_topic(self, name: str, type_name: str, qos_yaml: str) -> int:
        """Declare a topic; its schema is built from the installed ``.msg`` files.

        Parameters
        ----------
        name : str
            Topic name, e.g. ``"/auv1/wrench"``.
        type_name : str
            ``pkg/msg/Type``.
        qos_yaml : str
            The ``offered_qos_profiles`` string (see
            :func:`auv_formation.bag.qos.offered_qos_yaml`).

        Returns
        -------
        int
            The MCAP channel id. Declaring the same topic again with the same type returns
            the existing id.

        Raises
        ------
        ValueError
            If the topic exists with another type or ``qos_yaml`` is not a profile list.
        """
        package, namespace, typ = normalize_type_name(type_name)
        full = f"{package}/{namespace}/{typ}"
        existing = self._topics.get(name)
        if existing is not None:
            if existing.type_name != full:
                raise ValueError(f"topic {name} already has type {existing.type_name}")
            return existing.channel_id
        schema = message_definition(full).encode("utf-8") if full not in self._schemas else b""
        return self.add_raw_topic(
            name,
            full,
            schema_encoding="ros2msg",
            schema_data=schema,
            channel_metadata={"offered_qos_profiles": qos_yaml, "topic_type_hash": type_hash(full)},
        )

    def add_raw_topic(
        self,
        name: str,
        type_name: str,
        *,
        schema_encoding: str,
        schema_data: bytes,
        channel_metadata: Mapping[str, str],
        message_encoding: str = "cdr",
    ) -> int:
        """Declare a topic with an explicit schema and channel metadata (used by recovery).

        Parameters
        ----------
        name, type_name : str
            Topic and schema name.
        schema_encoding : str
            ``"ros2msg"`` or ``"ros2idl"``.
        schema_data : bytes
            The schema text; ignored if a schema of this name was registered already.
        channel_metadata : Mapping of str to str
            Usually ``offered_qos_profiles`` and ``topic_type_hash``.
        message_encoding : str, optional
            ``"cdr"``.

        Returns
        -------
        int
            The MCAP channel id.
        """
        self._check_open()
        if name in self._topics:
            raise ValueError(f"topic {name} was already added")
        qos_text = channel_metadata.get("offered_qos_profiles", "")
        try:
            parsed = yaml.safe_load(qos_text) if qos_text else []
            profiles = [to_v9_profile(p) for p in parsed or []]
        except (yaml.YAMLError, KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"offered_qos_profiles of {name} is not a QoS list: {exc}") from exc
        schema_id = self._schemas.get(type_name)
        if schema_id is None:
            schema_id = self._writer.register_schema(type_name, schema_encoding, schema_data)
            self._schemas[type_name] = schema_id
        channel_id = self._writer.register_channel(
            name, message_encoding, schema_id, dict(channel_metadata)
        )
        self._topics[name] = TopicInfo(
            name=name,
            type_name=type_name,
            channel_id=channel_id,
            schema_id=schema_id,
            qos_yaml=qos_text,
            type_hash=channel_metadata.get("topic_type_hash", ""),
        )
        self._qos_profiles[name] = profiles
        return channel_id

    # ---------------------------------------------------------------- messages

    def write(
        self,
        topic: str,
        data: bytes,
        log_time_ns: int,
        publish_time_ns: int | None = None,
        sequence: int | None = None,
    ) -> None:
        """Append one serialised message.

        Parameters
        ----------
        topic : str
            A topic declared with :meth:`add_topic`.
        data : bytes
            The CDR payload (e.g. from ``create_subscription(..., raw=True)``).
        log_time_ns : int
            Record time in nanoseconds (simulated time), >= 0.
        publish_time_ns : int, optional
            Publish time; defaults to ``log_time_ns``.
        sequence : int, optional
            MCAP sequence number; defaults to the topic's own counter (1, 2, ...).
        """
        if self._closed:
            raise ValueError(f"bag {self.path} is closed")
        info = self._topics.get(topic)
        if info is None:
            raise KeyError(f"topic {topic!r} was not added to {self.path} (call add_topic)")
        if sequence is None:
            sequence = info.next_sequence
        info.next_sequence = sequence + 1
        if log_time_ns < self._start_ns:
            if log_time_ns < 0:
                raise ValueError(f"log_time_ns must be >= 0, got {log_time_ns}")
            self._start_ns = log_time_ns
        if log_time_ns > self._end_ns:
            self._end_ns = log_time_ns
        self._add_message(
            info.channel_id,
            log_time_ns,
            data,
            log_time_ns if publish_time_ns is None else publish_time_ns,
            sequence & 0xFFFFFFFF,
        )
        info.message_count += 1
        info.byte_count += len(data)
        pos = self._sink.tell()
        if self._chunk_t0 is None or pos != self._chunk_t0_pos:
            # first message since a chunk was written (this one may have closed a chunk by
            # size and opened the next: its own age starts now either way)
            self._chunk_t0, self._chunk_t0_pos = time.monotonic(), pos
        elif self._max_age is not None and time.monotonic() - self._chunk_t0 > self._max_age:
            self.flush()

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """Store an MCAP metadata record (e.g. the scenario configuration).

        Parameters
        ----------
        name : str
            Record name; ``"rosbag2"`` is reserved for the bag metadata written at close.
        data : dict of str to str
            Key-value pairs.
        """
        self._check_open()
        if name == "rosbag2":
            raise ValueError("the metadata record name 'rosbag2' is reserved")
        bad = [k for k, v in data.items() if not isinstance(k, str) or not isinstance(v, str)]
        if bad:
            raise TypeError(f"metadata {name!r}: keys and values must be str ({bad[:3]})")
        self._writer.add_metadata(name, dict(data))

    def flush(self) -> None:
        """Close the chunk in progress (if it has messages) and hand it to the OS."""
        self._check_open()
        self._chunk_t0 = None
        self._writer.flush()

    def flush_if_older(self, age_s: float | None = None) -> bool:
        """Close the chunk in progress if its first message is older than ``age_s`` seconds
        of wall time (default: ``max_chunk_age_s``); for a periodic timer, so an idle writer
        does not hold messages in memory. Returns whether a chunk was closed."""
        limit = self._max_age if age_s is None else age_s
        if self._closed or self._chunk_t0 is None or limit is None:
            return False
        if time.monotonic() - self._chunk_t0 <= limit:
            return False
        self.flush()
        return True

    # ---------------------------------------------------------------- counts

    @property
    def topics(self) -> dict[str, TopicInfo]:
        """Declared topics by name (live objects; do not modify)."""
        return dict(self._topics)

    @property
    def message_counts(self) -> dict[str, int]:
        """Messages written per topic (topics without messages included)."""
        return {n: t.message_count for n, t in self._topics.items()}

    @property
    def byte_counts(self) -> dict[str, int]:
        """Payload bytes written per topic."""
        return {n: t.byte_count for n, t in self._topics.items()}

    @property
    def message_count(self) -> int:
        """Messages written in total."""
        return sum(t.message_count for t in self._topics.values())

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` has run."""
        return self._closed

    @property
    def failed(self) -> BagWriteError | None:
        """The write error that stopped this writer (None while writing works)."""
        return self._sink.failed

    # ---------------------------------------------------------------- closing

    def metadata_yaml(self, *, wrapped: bool = True) -> str:
        """The bag metadata for what has been written so far.

        Parameters
        ----------
        wrapped : bool, optional
            True for the ``metadata.yaml`` document, False for the ``serialized_metadata``
            stored in the MCAP file.

        Returns
        -------
        str
            YAML text.
        """
        count = self.message_count
        start = self._start_ns if count else 0
        entry = FileEntry(self.path.name, start, max(self._end_ns - start, 0), count)
        topics = [
            TopicEntry(
                name=t.name,
                type=t.type_name,
                offered_qos_profiles=self._qos_profiles[t.name],
                type_description_hash=t.type_hash,
                message_count=t.message_count,
            )
            for t in self._topics.values()
        ]
        return bag_metadata_yaml(topics, [entry], self.custom_data, wrapped=wrapped)

    def close(self) -> None:
        """Finish the MCAP file (summary, indexes, footer) and write ``metadata.yaml``.

        Idempotent. The MCAP file also receives a ``rosbag2`` metadata record holding the
        serialised bag metadata, as rosbag2 does.
        """
        if self._closed:
            return
        self._closed = True
        if self._sink.failed is not None:  # nothing more can be written: leave it to recover
            self._sink.close()
            raise self._sink.failed
        try:
            self._writer.add_metadata(
                "rosbag2", {"serialized_metadata": self.metadata_yaml(wrapped=False)}
            )
            self._writer.finish()
            self._sink.fsync()
        finally:
            self._sink.close()
        try:
            write_text(self.metadata_path, self.metadata_yaml())
        except OSError as exc:
            raise BagWriteError(self.metadata_path, exc) from exc

    def abort(self) -> None:
        """Close the file without finishing it (what a killed writer leaves; no metadata.yaml)."""
        if self._closed:
            return
        self._closed = True
        self._sink.close()

    def _check_open(self) -> None:
        if self._closed:
            raise ValueError(f"bag {self.path} is closed")

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self._closed else "open"
        return f"BagWriter({str(self.directory)!r}, {state}, {self.message_count} messages)"
