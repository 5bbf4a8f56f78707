"""Frame names and the degree-of-freedom order every 5-DOF message uses.

Marine convention (Fossen): earth frame NED, body frame forward-starboard-down (REP-156 style
suffix ``_fsd``).
"""

from __future__ import annotations

__all__ = ["DOF", "WORLD_FRAME", "body_frame"]

#: joint_names of every 5-DOF message, in column order.
DOF: list[str] = ["x", "y", "z", "theta", "psi"]
WORLD_FRAME = "world_ned"


def body_frame(vehicle: str) -> str:
    """Body frame of a vehicle (forward-starboard-down)."""
    return f"{vehicle}/base_link_fsd"
