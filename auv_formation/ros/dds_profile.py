"""The DDS profile of every node: ``auv_formation/data/fastdds.xml`` (Fast DDS, the ROS 2
Jazzy default middleware), made the process's default profile before rclpy creates its first
participant, unless the user names a profile of their own.

Why a profile (docs/ros.md, "DDS profile"): every topic of the graph is reliable, and a
reliable reader delivers in order, so one lost sample holds every later one until the
writer's next heartbeat repairs the gap. Fast DDS's default heartbeat period is 3 s; a
free-running plant stopped for 3 s then received 150 steps of wrenches in one burst 1.5 s late.
The profile sets it to 50 ms. Other middlewares ignore the variable.
"""

from __future__ import annotations

import os
from collections.abc import MutableMapping
from pathlib import Path

__all__ = ["HEARTBEAT_PERIOD_S", "PROFILE", "PROFILE_ENV", "USER_PROFILE_ENVS", "use_profile"]

#: the profile shipped with the package
PROFILE = Path(__file__).resolve().parents[1] / "data" / "fastdds.xml"
#: the variable Fast DDS 2.x (Jazzy) reads its default profile file from
PROFILE_ENV = "FASTRTPS_DEFAULT_PROFILES_FILE"
#: either of these set by the user: their profile is used, not ours
USER_PROFILE_ENVS = (PROFILE_ENV, "FASTDDS_DEFAULT_PROFILES_FILE")
#: the heartbeat period the profile sets (s)
HEARTBEAT_PERIOD_S = 0.05


def use_profile(environ: MutableMapping[str, str] | None = None) -> str:
    """Make :data:`PROFILE` the default profile of this process (and of the processes it
    starts) by setting :data:`PROFILE_ENV` in ``environ`` (default ``os.environ``), unless one
    of :data:`USER_PROFILE_ENVS` is already set (non-empty). Returns the profile in use (the
    user's or ours). Call before the first ``rclpy.init`` of the process: Fast DDS reads the
    file when it creates its first participant."""
    env = os.environ if environ is None else environ
    for name in USER_PROFILE_ENVS:
        if env.get(name, "").strip():
            return env[name]
    env[PROFILE_ENV] = str(PROFILE)
    return str(PROFILE)
