"""rosbag2-compatible MCAP bags: write, read, and salvage recordings.

Pure Python on top of the ``mcap`` library; rclpy is imported only by :func:`decode`. A bag is
a directory ``NAME/`` with ``NAME_0.mcap`` and ``metadata.yaml`` as rosbag2 (Jazzy) writes
them, readable by rosbag2, ``rosbags``, ``mcap-ros2-support``, Foxglove and PlotJuggler.

Modules: ``writer``, ``sink`` and ``mcap_writer`` (recording, one compressed block per
message), ``reader`` (reading finished bags, every chunk checked against its CRC),
``payloads`` (their payloads and counts per topic, undecoded), ``decode`` (a payload as an
rclpy message), ``chunks``, ``summary`` and ``scan`` (the tolerant front-to-back reader of
damaged or unfinished files), ``recover`` (salvage into a finished bag), ``damage`` (what was
found and lost), ``sources`` (which files make a bag), ``atomic`` (whole-or-absent files),
``metadata``, ``qos``, ``schema``.
"""

from __future__ import annotations

from .damage import Damage, RecoverReport
from .decode import decode, message_class
from .metadata import METADATA_VERSION, ROS_DISTRO, bag_metadata_yaml
from .payloads import TopicStats, read_payloads, topic_stats
from .qos import INFINITE, offered_qos_yaml, qos_profile
from .reader import Bag, BagError, BagMessage, iter_messages, open_bag, read_metadata_records
from .recover import is_complete, recover
from .schema import DefinitionNotFoundError, message_definition, type_hash
from .writer import LIBRARY, BagWriteError, BagWriter, TopicInfo

__all__ = [
    "INFINITE",
    "LIBRARY",
    "METADATA_VERSION",
    "ROS_DISTRO",
    "Bag",
    "BagError",
    "BagMessage",
    "BagWriteError",
    "BagWriter",
    "Damage",
    "DefinitionNotFoundError",
    "RecoverReport",
    "TopicInfo",
    "TopicStats",
    "bag_metadata_yaml",
    "decode",
    "is_complete",
    "iter_messages",
    "message_class",
    "message_definition",
    "offered_qos_yaml",
    "open_bag",
    "qos_profile",
    "read_metadata_records",
    "read_payloads",
    "recover",
    "topic_stats",
    "type_hash",
]
