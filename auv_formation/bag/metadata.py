"""rosbag2 bag metadata (``metadata.yaml``, version 9) emitted the way rosbag2 Jazzy does.

rosbag2 serialises :code:`rosbag2_storage::BagMetadata` with yaml-cpp: block style, two-space
indentation, sequences indented under their key, empty strings as ``""``, an empty
``custom_data`` as ``~``. The same document without the ``rosbag2_bagfile_information`` wrapper
is stored in the MCAP file itself, as a metadata record named ``rosbag2`` with the key
``serialized_metadata`` (rosbag2 reads the metadata version from it when it opens a bare
``.mcap``).
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from .qos import dump_qos_yaml

__all__ = [
    "METADATA_VERSION",
    "ROS_DISTRO",
    "FileEntry",
    "TopicEntry",
    "bag_metadata_yaml",
    "yaml_scalar",
]

METADATA_VERSION = 9
ROS_DISTRO = "jazzy"
#: The starting time rosbag2 reports for a bag without messages (``time_point::max()``).
NO_MESSAGES_START = 2**63 - 1

_PLAIN = re.compile(r"[A-Za-z0-9_/][A-Za-z0-9_/.\-]*")
_NUMBER = re.compile(r"[-+]?(?:[0-9][0-9_]*)?(?:\.[0-9_]*)?(?:[eE][-+]?[0-9]+)?")
_RADIX = re.compile(r"[-+]?0[xob][0-9a-fA-F_]+")
_KEYWORDS = frozenset({"true", "false", "yes", "no", "on", "off", "null", "y", "n"})


def yaml_scalar(value: Any) -> str:
    """One YAML scalar as yaml-cpp would emit it (plain when safe, else double-quoted).

    Parameters
    ----------
    value : Any
        A string, integer or boolean.

    Returns
    -------
    str
        The scalar text.
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    text = str(value)
    if (
        _PLAIN.fullmatch(text)
        and not _NUMBER.fullmatch(text)
        and not _RADIX.fullmatch(text)
        and text.lower() not in _KEYWORDS
    ):
        return text
    return json.dumps(text)


@dataclass
class TopicEntry:
    """One entry of ``topics_with_message_count``.

    Attributes
    ----------
    name, type : str
        Topic name and ``pkg/msg/Type``.
    offered_qos_profiles : list of dict
        Profiles in v9 encoding (see :func:`auv_formation.bag.qos.qos_profile`).
    type_description_hash : str
        ``RIHS01_...`` (empty if unknown).
    message_count : int
        Messages recorded on the topic.
    serialization_format : str
        Always ``"cdr"`` here.
    """

    name: str
    type: str
    offered_qos_profiles: list[dict[str, Any]]
    type_description_hash: str
    message_count: int
    serialization_format: str = "cdr"


@dataclass
class FileEntry:
    """One entry of ``files``: a storage file of the bag.

    Attributes
    ----------
    path : str
        File name relative to the bag directory.
    starting_time_ns, duration_ns : int
        Earliest log time and span of the file's messages.
    message_count : int
        Messages in the file.
    """

    path: str
    starting_time_ns: int
    duration_ns: int
    message_count: int


@dataclass
class _Lines:
    lines: list[str] = field(default_factory=list)

    def add(self, indent: int, text: str) -> None:
        self.lines.append(" " * indent + text)


def bag_metadata_yaml(
    topics: Sequence[TopicEntry],
    files: Sequence[FileEntry],
    custom_data: Mapping[str, str] | None = None,
    *,
    wrapped: bool = True,
) -> str:
    """The ``metadata.yaml`` text of a single- or multi-file MCAP bag.

    Parameters
    ----------
    topics : sequence of TopicEntry
        Every topic of the bag, with or without messages.
    files : sequence of FileEntry
        The storage files, in order.
    custom_data : Mapping of str to str, optional
        rosbag2's ``custom_data`` (``~`` when empty).
    wrapped : bool, optional
        True (default) for the ``metadata.yaml`` file (under ``rosbag2_bagfile_information``,
        with a trailing newline); False for the ``serialized_metadata`` stored inside MCAP.

    Returns
    -------
    str
        The YAML document.
    """
    total = sum(f.message_count for f in files)
    with_messages = [f for f in files if f.message_count]
    if with_messages:
        start = min(f.starting_time_ns for f in with_messages)
        end = max(f.starting_time_ns + f.duration_ns for f in with_messages)
        duration = end - start
    else:
        start, duration = NO_MESSAGES_START, 0

    out = _Lines()
    base = 0
    if wrapped:
        out.add(0, "rosbag2_bagfile_information:")
        base = 2
    out.add(base, f"version: {METADATA_VERSION}")
    out.add(base, "storage_identifier: mcap")
    out.add(base, "duration:")
    out.add(base + 2, f"nanoseconds: {duration}")
    out.add(base, "starting_time:")
    out.add(base + 2, f"nanoseconds_since_epoch: {start}")
    out.add(base, f"message_count: {total}")
    if topics:
        out.add(base, "topics_with_message_count:")
        for topic in topics:
            item = base + 2
            meta = item + 4
            out.add(item, "- topic_metadata:")
            out.add(meta, f"name: {yaml_scalar(topic.name)}")
            out.add(meta, f"type: {yaml_scalar(topic.type)}")
            out.add(meta, f"serialization_format: {yaml_scalar(topic.serialization_format)}")
            if topic.offered_qos_profiles:
                out.add(meta, "offered_qos_profiles:")
                out.lines.append(dump_qos_yaml(topic.offered_qos_profiles, indent=meta + 2))
            else:
                out.add(meta, "offered_qos_profiles: []")
            out.add(meta, f"type_description_hash: {yaml_scalar(topic.type_description_hash)}")
            out.add(item + 2, f"message_count: {topic.message_count}")
    else:
        out.add(base, "topics_with_message_count: []")
    out.add(base, 'compression_format: ""')
    out.add(base, 'compression_mode: ""')
    if files:
        out.add(base, "relative_file_paths:")
        for entry in files:
            out.add(base + 2, f"- {yaml_scalar(entry.path)}")
        out.add(base, "files:")
        for entry in files:
            out.add(base + 2, f"- path: {yaml_scalar(entry.path)}")
            out.add(base + 4, "starting_time:")
            file_start = entry.starting_time_ns if entry.message_count else NO_MESSAGES_START
            out.add(base + 6, f"nanoseconds_since_epoch: {file_start}")
            out.add(base + 4, "duration:")
            out.add(base + 6, f"nanoseconds: {entry.duration_ns if entry.message_count else 0}")
            out.add(base + 4, f"message_count: {entry.message_count}")
    else:
        out.add(base, "relative_file_paths: []")
        out.add(base, "files: []")
    if custom_data:
        out.add(base, "custom_data:")
        for key in sorted(custom_data):
            out.add(base + 2, f"{yaml_scalar(key)}: {yaml_scalar(custom_data[key])}")
    else:
        out.add(base, "custom_data: ~")
    out.add(base, f"ros_distro: {ROS_DISTRO}")
    text = "\n".join(out.lines)
    return text + "\n" if wrapped else text
