"""rosbag2 bag metadata (``metadata.yaml``, version 9), the document rosbag2 Jazzy writes.

The YAML is emitted with pyyaml (rosbag2 reads any valid YAML with yaml-cpp); what stays
hand-written here is the *schema*: rosbag2_storage::BagMetadata's keys, their order and
nesting, and the conventions rosbag2 applies (a bag without messages starts at
``time_point::max()``; empty ``custom_data`` is null). The same document without the
``rosbag2_bagfile_information`` wrapper
is stored in the MCAP file itself, as a metadata record named ``rosbag2`` with the key
``serialized_metadata`` (rosbag2 reads the metadata version from it when it opens a bare
``.mcap``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import yaml

from .qos import QOS_KEYS

__all__ = [
    "METADATA_VERSION",
    "ROS_DISTRO",
    "FileEntry",
    "TopicEntry",
    "bag_metadata_yaml",
]

METADATA_VERSION = 9
ROS_DISTRO = "jazzy"
#: The starting time rosbag2 reports for a bag without messages (``time_point::max()``).
NO_MESSAGES_START = 2**63 - 1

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
    info: dict[str, Any] = {
        "version": METADATA_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": total,
        "topics_with_message_count": [
            {"topic_metadata": {
                "name": t.name, "type": t.type, "serialization_format": t.serialization_format,
                "offered_qos_profiles": [{k: dict(p[k]) if isinstance(p[k], Mapping) else p[k]
                                          for k in QOS_KEYS} for p in t.offered_qos_profiles],
                "type_description_hash": t.type_description_hash},
             "message_count": t.message_count}
            for t in topics],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [f.path for f in files],
        "files": [
            {"path": f.path,
             "starting_time": {"nanoseconds_since_epoch":
                               f.starting_time_ns if f.message_count else NO_MESSAGES_START},
             "duration": {"nanoseconds": f.duration_ns if f.message_count else 0},
             "message_count": f.message_count}
            for f in files],
        "custom_data": dict(sorted(custom_data.items())) if custom_data else None,
        "ros_distro": ROS_DISTRO,
    }
    doc = {"rosbag2_bagfile_information": info} if wrapped else info
    text = yaml.safe_dump(doc, sort_keys=False, default_flow_style=False, width=2**31,
                          allow_unicode=True)
    return text if wrapped else text.rstrip("\n")
