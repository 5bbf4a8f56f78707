"""Isolation for tests that start real ROS 2 nodes: own domain id, localhost discovery."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator

from domain_coordinator import domain_id


@contextlib.contextmanager
def isolated_ros_env() -> Iterator[int]:
    """A free ROS_DOMAIN_ID (held for the duration) and localhost-only discovery, set in
    this process's environment (inherited by every node process it starts)."""
    saved = {k: os.environ.get(k) for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE",
                                           "ROS_LOCALHOST_ONLY")}
    with domain_id() as did:
        os.environ["ROS_DOMAIN_ID"] = str(did)
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        os.environ.pop("ROS_LOCALHOST_ONLY", None)
        try:
            yield did
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
