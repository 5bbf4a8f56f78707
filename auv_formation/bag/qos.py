"""Offered-QoS profiles in the YAML form rosbag2 (Jazzy, bag metadata version 9) stores.

rosbag2 keeps each topic's offered QoS profiles twice: as a YAML *string* in the MCAP channel
metadata key ``offered_qos_profiles`` and as a nested YAML list in ``metadata.yaml``. From
metadata version 9 on (Jazzy) the policies are written as lower-case names (``reliable``,
``keep_last``, ...); older bags (the Foxy fixture) carry the integer enum values. The text is
emitted with pyyaml; what stays hand-written is the v9 encoding itself (enum names, key order,
the infinite duration), which no library provides outside rosbag2's C++. Durations are
``{sec, nsec}``; an infinite duration is ``RMW_DURATION_INFINITE`` = 9223372036 s 854775807 ns.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import yaml

__all__ = [
    "INFINITE",
    "QOS_KEYS",
    "dump_qos_yaml",
    "offered_qos_yaml",
    "qos_profile",
    "to_v9_profile",
]

#: ``RMW_DURATION_INFINITE`` as rosbag2 writes it (``{sec, nsec}``).
INFINITE: tuple[int, int] = (9223372036, 854775807)

#: Keys of one profile, in the order rosbag2 writes them.
QOS_KEYS = (
    "history",
    "depth",
    "reliability",
    "durability",
    "deadline",
    "lifespan",
    "liveliness",
    "liveliness_lease_duration",
    "avoid_ros_namespace_conventions",
)

# rmw enum values (rmw/types.h) -> the names rmw_qos_*_policy_to_str returns.
_HISTORY = {0: "system_default", 1: "keep_last", 2: "keep_all", 3: "unknown"}
_RELIABILITY = {
    0: "system_default", 1: "reliable", 2: "best_effort", 3: "unknown", 4: "best_available",
}  # fmt: skip
_DURABILITY = {
    0: "system_default", 1: "transient_local", 2: "volatile", 3: "unknown", 4: "best_available",
}  # fmt: skip
_LIVELINESS = {
    0: "system_default", 1: "automatic", 2: "manual_by_node", 3: "manual_by_topic",
    4: "unknown", 5: "best_available",
}  # fmt: skip
_POLICIES = {
    "history": _HISTORY,
    "reliability": _RELIABILITY,
    "durability": _DURABILITY,
    "liveliness": _LIVELINESS,
}


def _policy(kind: str, value: str | int) -> str:
    names = _POLICIES[kind]
    if isinstance(value, bool):
        raise ValueError(f"{kind} must be a policy name, got {value!r}")
    if isinstance(value, int):
        if value not in names:
            raise ValueError(f"unknown {kind} enum value {value}")
        return names[value]
    text = str(getattr(value, "name", value)).strip().lower().replace("-", "_")
    text = text.removeprefix(f"rmw_qos_policy_{kind}_")
    if text not in names.values():
        choices = ", ".join(sorted(set(names.values())))
        raise ValueError(f"unknown {kind} policy {value!r} (one of: {choices})")
    return text


def _duration(value: tuple[int, int] | Mapping[str, int] | None) -> dict[str, int]:
    if value is None:
        sec, nsec = INFINITE
    elif isinstance(value, Mapping):
        sec, nsec = int(value["sec"]), int(value["nsec"])
    else:
        sec, nsec = (int(v) for v in value)
    return {"sec": sec, "nsec": nsec}


def qos_profile(
    reliability: str,
    durability: str,
    history: str,
    depth: int,
    *,
    deadline: tuple[int, int] | None = None,
    lifespan: tuple[int, int] | None = None,
    liveliness: str = "automatic",
    liveliness_lease_duration: tuple[int, int] | None = None,
    avoid_ros_namespace_conventions: bool = False,
) -> dict[str, Any]:
    """One offered QoS profile as a mapping in rosbag2's key order and v9 value encoding.

    Parameters
    ----------
    reliability, durability, history : str
        Policy names, case-insensitive (``"reliable"``, ``"best_effort"``, ``"volatile"``,
        ``"transient_local"``, ``"keep_last"``, ``"keep_all"``, ``"system_default"``,
        ``"unknown"``, ...). rclpy enum members and rmw integer values are accepted too.
    depth : int
        History depth (rosbag2 records 0 for what DDS discovery does not report).
    deadline, lifespan, liveliness_lease_duration : tuple of int, optional
        ``(sec, nsec)``; default infinite.
    liveliness : str, optional
        Liveliness policy name, default ``"automatic"``.
    avoid_ros_namespace_conventions : bool, optional
        Default False.

    Returns
    -------
    dict
        Keys :data:`QOS_KEYS`.
    """
    if int(depth) < 0:
        raise ValueError(f"depth must be >= 0, got {depth}")
    return {
        "history": _policy("history", history),
        "depth": int(depth),
        "reliability": _policy("reliability", reliability),
        "durability": _policy("durability", durability),
        "deadline": _duration(deadline),
        "lifespan": _duration(lifespan),
        "liveliness": _policy("liveliness", liveliness),
        "liveliness_lease_duration": _duration(liveliness_lease_duration),
        "avoid_ros_namespace_conventions": bool(avoid_ros_namespace_conventions),
    }


def to_v9_profile(profile: Mapping[str, Any]) -> dict[str, Any]:
    """Normalise a parsed profile (integer or name enums) to the v9 encoding.

    Parameters
    ----------
    profile : Mapping
        One profile as parsed from YAML, e.g. from a Foxy-era bag with integer enums.

    Returns
    -------
    dict
        The profile with policy names and rosbag2's key order.
    """
    return {
        "history": _policy("history", profile["history"]),
        "depth": int(profile["depth"]),
        "reliability": _policy("reliability", profile["reliability"]),
        "durability": _policy("durability", profile["durability"]),
        "deadline": _duration(profile["deadline"]),
        "lifespan": _duration(profile["lifespan"]),
        "liveliness": _policy("liveliness", profile["liveliness"]),
        "liveliness_lease_duration": _duration(profile["liveliness_lease_duration"]),
        "avoid_ros_namespace_conventions": bool(profile["avoid_ros_namespace_conventions"]),
    }


def dump_qos_yaml(profiles: list[Mapping[str, Any]]) -> str:
    """Emit profiles as a YAML block sequence (pyyaml), in rosbag2's key order.

    Parameters
    ----------
    profiles : list of Mapping
        Profiles with the keys :data:`QOS_KEYS` (see :func:`qos_profile`).

    Returns
    -------
    str
        Lines joined by ``"\\n"``, without a trailing newline; ``"[]"`` for no profiles.
    """
    doc = [{key: dict(p[key]) if isinstance(p[key], Mapping) else p[key] for key in QOS_KEYS}
           for p in profiles]
    return yaml.safe_dump(doc, sort_keys=False, default_flow_style=False).rstrip("\n")


def offered_qos_yaml(reliability: str, durability: str, history: str, depth: int) -> str:
    """The ``offered_qos_profiles`` string rosbag2 (Jazzy) puts in MCAP channel metadata.

    Parameters
    ----------
    reliability : str
        ``"reliable"``, ``"best_effort"``, ``"system_default"`` or ``"best_available"``.
    durability : str
        ``"volatile"``, ``"transient_local"``, ``"system_default"`` or ``"best_available"``.
    history : str
        ``"keep_last"``, ``"keep_all"``, ``"system_default"`` or ``"unknown"``.
    depth : int
        History depth.

    Returns
    -------
    str
        A one-profile YAML list, e.g. ``"- history: keep_all\\n  depth: 0\\n  reliability:
        reliable\\n ..."`` with infinite deadline, lifespan and lease duration, automatic
        liveliness, no trailing newline.

    Examples
    --------
    >>> print(offered_qos_yaml("reliable", "volatile", "keep_last", 10).splitlines()[0])
    - history: keep_last
    """
    return dump_qos_yaml([qos_profile(reliability, durability, history, depth)])
