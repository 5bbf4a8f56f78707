"""CDR payloads of a bag turned into rclpy messages (rclpy is imported only here, on first
use)."""

from __future__ import annotations

import importlib
from functools import lru_cache
from typing import Any

__all__ = ["decode", "message_class"]


@lru_cache(maxsize=128)
def message_class(type_name: str) -> type:
    """The rclpy message class of ``pkg/msg/Type`` (imports the package lazily).

    Parameters
    ----------
    type_name : str
        E.g. ``"geometry_msgs/msg/WrenchStamped"``.

    Returns
    -------
    type
        E.g. ``geometry_msgs.msg.WrenchStamped``.
    """
    parts = type_name.split("/")
    if len(parts) == 2:
        parts.insert(1, "msg")
    if len(parts) != 3 or not all(parts):
        raise ValueError(f"not a ROS 2 type name: {type_name!r}")
    package, namespace, name = parts
    try:
        return getattr(importlib.import_module(f"{package}.{namespace}"), name)
    except (ImportError, AttributeError) as exc:
        raise LookupError(f"message type {type_name} is not installed: {exc}") from exc


def decode(type_name: str, data: bytes) -> Any:
    """Deserialise a CDR payload with rclpy.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type``.
    data : bytes
        The CDR payload.

    Returns
    -------
    object
        The rclpy message.
    """
    from rclpy.serialization import deserialize_message

    return deserialize_message(bytes(data), message_class(type_name))
