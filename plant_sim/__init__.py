"""5-DOF AUV plant: Table A1 model, Section 4 disturbance and fixed-step RK4.

Pure numpy, no ROS. Arrays are shaped ``(N, 5)``: one row per vehicle, columns in the
order of :data:`plant_sim.model.DOF_NAMES` (surge/x, sway/y, heave/z, pitch/theta, yaw/psi).

The names below are imported from their modules on first use (PEP 562), so importing a
module of this package that needs no kernels (:mod:`plant_sim.params`,
:mod:`plant_sim.thruster_layout`) does not load numba.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

#: Public name -> the module that defines it.
_HOME: dict[str, str] = {
    "paper_disturbance": "disturbance",
    "zero_disturbance": "disturbance",
    "rk4_step": "integrate",
    **dict.fromkeys(("DOF_NAMES", "THETA_LIMIT", "AUVParams", "SingularAttitudeError"),
                    "params"),
    **dict.fromkeys(("body_acceleration", "coriolis_times_velocity", "damping_times_velocity",
                     "kinematics", "kinematics_inverse", "restoring"), "model"),
}

__all__ = [
    "DOF_NAMES",
    "THETA_LIMIT",
    "AUVParams",
    "SingularAttitudeError",
    "body_acceleration",
    "coriolis_times_velocity",
    "damping_times_velocity",
    "kinematics",
    "kinematics_inverse",
    "paper_disturbance",
    "restoring",
    "rk4_step",
    "zero_disturbance",
]


def __getattr__(name: str) -> Any:
    """Import a public name's module on first use (PEP 562)."""
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module 'plant_sim' has no attribute {name!r}")
    value = getattr(import_module(f"plant_sim.{home}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
