"""Read MCAP bags: rosbag2 bag directories (with or without ``metadata.yaml``) or bare files.

Built on the ``mcap`` library's reader; reads bags written by :class:`BagWriter` and by
rosbag2: which files make a bag (:func:`open_bag`), its messages in log-time order
(:func:`iter_messages`) and metadata records, every finished file opened through
:func:`finished_reader` (one-line errors naming the damage and the salvage command). Payloads
stay CDR bytes: the columnar fast path and per-topic counts are
:mod:`auv_formation.bag.payloads`, and :func:`auv_formation.bag.decode.decode` turns one
payload into an rclpy message (rclpy is imported only there).
"""

from __future__ import annotations

import heapq
import os
import struct
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from mcap.exceptions import McapError
from mcap.reader import SeekingReader
from mcap.summary import Summary

from .chunks import MAGIC
from .scan import damage_line
from .summary import summary_problem

try:
    from zstandard import ZstdError as _DecompressError
except ImportError:  # pragma: no cover - zstandard comes with mcap
    _DecompressError = OSError

__all__ = [
    "Bag",
    "BagError",
    "BagLike",
    "BagMessage",
    "finished_reader",
    "iter_messages",
    "open_bag",
    "read_errors",
    "read_metadata_records",
]


#: libyaml's loader where pyyaml was built with it (5x faster on metadata.yaml)
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class BagError(RuntimeError):
    """A bag cannot be opened or read (missing files, unfinished MCAP, ...)."""


@dataclass(frozen=True, slots=True)
class BagMessage:
    """One recorded message.

    Attributes
    ----------
    topic, type_name : str
        Topic and ``pkg/msg/Type``.
    log_time_ns, publish_time_ns : int
        MCAP log and publish times (nanoseconds).
    data : bytes
        The CDR payload.
    sequence : int
        MCAP sequence number (0 if the writer set none).
    """

    topic: str
    type_name: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes
    sequence: int = 0


@dataclass(frozen=True)
class Bag:
    """An opened bag: where its files are and what ``metadata.yaml`` says.

    Attributes
    ----------
    path : pathlib.Path
        What was opened (directory or file).
    files : tuple of pathlib.Path
        The MCAP files, in order.
    metadata : dict or None
        ``rosbag2_bagfile_information`` from ``metadata.yaml``, if there is one.
    """

    path: Path
    files: tuple[Path, ...]
    metadata: dict[str, Any] | None = field(default=None, compare=False)


BagLike = str | os.PathLike[str] | Bag


def open_bag(path: BagLike) -> Bag:
    """Locate the MCAP file(s) of a bag.

    Parameters
    ----------
    path : str, os.PathLike or Bag
        A bag directory (its ``metadata.yaml`` lists the files; without one, the directory
        must hold exactly one ``*.mcap``) or a plain ``.mcap`` file.

    Returns
    -------
    Bag
        The files to read.

    Raises
    ------
    BagError
        If the path is missing or the files cannot be determined.
    """
    if isinstance(path, Bag):
        return path
    p = Path(path)
    if p.is_file():
        return Bag(p, (p,), None)
    if p.exists() and not p.is_dir():
        raise BagError(f"{p} is not a bag: neither a directory nor a regular file")
    if not p.is_dir():
        raise BagError(f"no bag at {p}")
    meta_path = p / "metadata.yaml"
    if meta_path.is_file():
        try:
            doc = yaml.load(meta_path.read_text(encoding="utf-8"), Loader=_LOADER)
            info = doc["rosbag2_bagfile_information"]
            names = [Path(str(x)).name for x in info["relative_file_paths"]]
        except (yaml.YAMLError, KeyError, TypeError) as exc:
            raise BagError(f"unreadable {meta_path}: {exc}") from exc
        if info.get("storage_identifier", "mcap") != "mcap":
            raise BagError(f"{p}: storage {info.get('storage_identifier')!r} is not mcap")
        files = tuple(p / n for n in names)
        missing = [str(f) for f in files if not f.is_file()]
        if missing:
            raise BagError(f"{p}: files listed in metadata.yaml are missing: {missing}")
        return Bag(p, files, info)
    found = sorted(p.glob("*.mcap"))
    odd = [str(f) for f in found if not f.is_file()]
    if odd:  # a FIFO or a device would block the reader
        raise BagError(f"{p}: not regular files: {odd}")
    if len(found) != 1:
        raise BagError(f"{p} has no metadata.yaml and {len(found)} .mcap files (need exactly 1)")
    return Bag(p, (found[0],), None)


_MAGIC = MAGIC


def _recover_hint(path: Path) -> str:
    bag = path.parent if path.parent.joinpath("metadata.yaml").exists() or \
        path.name.startswith(path.parent.name + "_") else path
    return f"salvage it with: auv-formation recover {bag}"


def finished_reader(fh: Any, path: Path) -> tuple[SeekingReader, Summary]:
    """A seeking reader and the summary of an open MCAP file, or :class:`BagError` saying
    in one line why not (not MCAP at all, or an MCAP file its writer never finished)."""
    head = fh.read(8)
    if head != _MAGIC:
        what = "it is empty" if not head else f"it starts with {head!r}"
        raise BagError(f"{path} is not an MCAP file ({what})")
    fh.seek(0)
    try:
        problem = summary_problem(fh)
        reader = SeekingReader(fh, validate_crcs=True)
        summary = reader.get_summary() if not problem else None
    except (McapError, ValueError, OSError, EOFError, struct.error) as exc:
        problem = str(exc)
    if problem:
        raise _damaged(path, problem, f"{path} is not a finished MCAP file ({problem})")
    if summary is None:
        raise BagError(f"{path} has no summary section; {_recover_hint(path)}")
    return reader, summary


def _damaged(path: Path, problem: object, fallback: str | None = None) -> BagError:
    """A :class:`BagError` saying in one line what is damaged in ``path`` (from a full
    tolerant scan) and how to salvage the rest."""
    try:
        line = damage_line(path)
    except Exception:  # the scan itself failing must not hide the first problem
        line = None
    if line is None:
        line = fallback or f"{path}: corrupt data ({problem})"
    return BagError(f"{line}; {_recover_hint(path)}")


def read_errors(path: Path) -> Any:
    """Turn a failure while reading records of a finished file into :class:`BagError`."""
    import contextlib

    @contextlib.contextmanager
    def guard() -> Iterator[None]:
        try:
            yield
        except BagError:
            raise
        except (McapError, ValueError, EOFError, struct.error, KeyError, IndexError,
                _DecompressError) as exc:
            raise _damaged(path, exc) from exc

    return guard()


def _file_messages(path: Path, topics: list[str] | None) -> Iterator[BagMessage]:
    with open(path, "rb") as fh, read_errors(path):
        reader, _ = finished_reader(fh, path)
        for schema, channel, message in reader.iter_messages(topics=topics, log_time_order=True):
            yield BagMessage(
                channel.topic,
                schema.name if schema is not None else "",
                message.log_time,
                message.publish_time,
                message.data,
                message.sequence,
            )


def iter_messages(path: BagLike, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
    """Iterate over a bag's messages in log-time order.

    Parameters
    ----------
    path : str, os.PathLike or Bag
        See :func:`open_bag`.
    topics : iterable of str, optional
        Only these topics (default: all).

    Yields
    ------
    BagMessage
        Messages ordered by log time (stable across files of a multi-file bag).

    Raises
    ------
    BagError
        If a file is not a finished MCAP file.
    """
    bag = open_bag(path)
    wanted = None if topics is None else list(topics)
    streams = [_file_messages(f, wanted) for f in bag.files]
    if len(streams) == 1:
        yield from streams[0]
    else:
        yield from heapq.merge(*streams, key=lambda m: m.log_time_ns)


def read_metadata_records(path: BagLike) -> dict[str, dict[str, str]]:
    """The MCAP metadata records of a bag, by name.

    Parameters
    ----------
    path : str, os.PathLike or Bag
        See :func:`open_bag`.

    Returns
    -------
    dict of str to dict of str to str
        Record name to its key-value map (a later record of the same name wins). Bags
        written by rosbag2 or :class:`BagWriter` have a ``"rosbag2"`` record.
    """
    out: dict[str, dict[str, str]] = {}
    for f in open_bag(path).files:
        with open(f, "rb") as fh, read_errors(f):
            reader, _ = finished_reader(fh, f)
            for record in reader.iter_metadata():
                out[record.name] = dict(record.metadata)
    return out
