"""Thruster layouts without the allocation kernels: the packed array's layout (its row and
column constants), :class:`Layout` and the built-in layouts (docs/choices.md, "Thrusters";
the allocation, :func:`~plant_sim.thrusters.pack`, :func:`~plant_sim.thrusters.dof_max` and
:func:`~plant_sim.thrusters.inscribed_box`, which run it, are in :mod:`plant_sim.thrusters`).

Pure Python and numpy (no numba), so that a process that only reads a configuration (the
leader, the recorder, the command line) need not load the compiler.
:mod:`plant_sim.thrusters` hands every name on.
Listed in :data:`plant_sim.jit.KERNEL_MODULES` because the kernels compile its constants in.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "A_B",
    "A_FCMD",
    "A_GOV_D0",
    "A_GOV_K",
    "A_GOV_T",
    "A_GOV_V0",
    "A_HI",
    "A_INFO",
    "A_LO",
    "A_MODEL",
    "A_PINV",
    "A_ROWS",
    "A_SCRATCH",
    "A_TC",
    "A_W",
    "BUILTIN_LAYOUTS",
    "DEFAULT_LIMIT_N",
    "EPS_REL",
    "I_EPS",
    "I_LAW",
    "I_N",
    "LAW_CLIP",
    "LAW_GOVERNOR",
    "PRIORITY",
    "P_APPLIED",
    "P_CMD",
    "P_COUNT",
    "P_LAST",
    "P_PEAK",
    "P_ROWS",
    "P_THRUST",
    "SAT_TOL",
    "Layout",
    "builtin_layout",
    "no_thrusters",
    "plant_state",
]

#: Rows of the packed layout array: B (5 rows), B+ transposed (5 rows: ``B+[i, j]`` at
#: ``[A_PINV + j, i]``), lower and upper thrust limits (N), DOF weights (first 5 columns),
#: time constants (s), info (n thrusters, law code, eps), governor: start offset d0
#: (m, rad), start rate v0 (m/s, rad/s), duration T (s), the law's bound kappa1 - D during
#: it (m, rad) (first 5 columns each), the last commanded thrust (N; state), scratch rows.
A_B, A_PINV, A_LO, A_HI, A_W, A_TC, A_INFO = 0, 5, 10, 11, 12, 13, 14
A_GOV_D0, A_GOV_V0, A_GOV_T, A_GOV_K, A_FCMD = 15, 16, 17, 18, 19
A_SCRATCH = 20  # 3 rows of the governed reference, 6 rows of gains, 4 rows of wrench work
#: The controller's model of the plant's thruster state (P_ROWS rows, as
#: :func:`plant_state`): with a lag the observer integrates what it gives.
A_MODEL = A_SCRATCH + 13
#: Columns of the info row.
I_N, I_LAW, I_EPS = 0, 1, 2
#: Law codes: the paper's law clipped by the allocation, or the reference governor.
LAW_CLIP, LAW_GOVERNOR = 0, 1

#: Rows of the plant's thruster state: the plant's allocation of the held wrench (N), the
#: thrust given over the last step (N), the held wrench last allocated (first 5 columns), the
#: wrench applied (first 5), the peak |thrust| of each thruster (N), counters (steps, steps
#: with a thruster at its limit, allocations).
P_CMD, P_THRUST, P_LAST, P_APPLIED, P_PEAK, P_COUNT = range(6)
P_ROWS = 6
A_ROWS = A_MODEL + P_ROWS
#: Priority of each DOF (surge, sway, heave, pitch, yaw) when a demand is infeasible.
PRIORITY = (1.0, 10.0, 1000.0, 1000.0, 100.0)
#: Relative regularisation of the allocation programme (-).
EPS_REL = 1e-9
#: A thruster counts as saturated when |f| >= (1 - SAT_TOL) f_max.
SAT_TOL = 1e-6


@dataclass(frozen=True)
class Layout:
    """A thruster layout: ``names`` (n,), ``position`` (n, 3) m and ``direction`` (n, 3)
    (unit) in the body frame (x forward, y starboard, z down), ``limit`` (n,) N,
    ``time_constant`` (n,) s."""

    name: str
    names: tuple[str, ...]
    position: np.ndarray
    direction: np.ndarray
    limit: np.ndarray
    time_constant: np.ndarray

    @property
    def n(self) -> int:
        return len(self.names)

    def matrix(self) -> np.ndarray:
        """B (5, n): the body wrench of unit thrust of each thruster."""
        r, d = self.position, self.direction
        B = np.empty((5, self.n))
        B[0], B[1], B[2] = d[:, 0], d[:, 1], d[:, 2]
        B[3] = r[:, 2] * d[:, 0] - r[:, 0] * d[:, 2]
        B[4] = r[:, 0] * d[:, 1] - r[:, 1] * d[:, 0]
        return B

    def working(self) -> np.ndarray:
        """Which thrusters can give thrust (limit > 0)."""
        return self.limit > 0.0

    def rank(self) -> int:
        """Rank of B over the working thrusters (5 = every controlled DOF is actuated)."""
        B = self.matrix()[:, self.working()]
        return int(np.linalg.matrix_rank(B)) if B.size else 0



def no_thrusters() -> np.ndarray:
    """The packed array of a follower without thrusters (unlimited input)."""
    return np.zeros((0, 5))


def plant_state(act: np.ndarray) -> np.ndarray:
    """A fresh plant thruster state for a packed layout (``(P_ROWS, C)``; no rows without
    thrusters)."""
    if act.shape[0] == 0:
        return np.zeros((0, act.shape[1]))
    s = np.zeros((P_ROWS, act.shape[1]))
    s[P_LAST, :5] = np.nan  # nothing allocated yet
    return s


#: Thrust limit of the default layouts (N, symmetric): this project's choice from the size of
#: the Table A1 vehicle, not a cited rating (docs/choices.md, "Thrusters").
DEFAULT_LIMIT_N = 250.0

_HOVER6 = (  # name, position (m), direction (body frame: x forward, y starboard, z down)
    ("stern_port", (-1.0, -0.35, 0.0), (1.0, 0.0, 0.0)),
    ("stern_starboard", (-1.0, 0.35, 0.0), (1.0, 0.0, 0.0)),
    ("vertical_fore", (0.8, 0.0, 0.0), (0.0, 0.0, 1.0)),
    ("vertical_aft", (-0.8, 0.0, 0.0), (0.0, 0.0, 1.0)),
    ("lateral_fore", (0.7, 0.0, 0.0), (0.0, 1.0, 0.0)),
    ("lateral_aft", (-0.7, 0.0, 0.0), (0.0, 1.0, 0.0)),
)


def builtin_layout(name: str) -> Layout:
    """A built-in layout: ``hover6`` (six thrusters coupling the DOF: a stern pair for surge
    and yaw, a vertical pair for heave and pitch, a lateral pair for sway and yaw;
    :data:`DEFAULT_LIMIT_N` each) or ``hover6_stern_failed`` (the same with the starboard
    stern thruster failed: limit 0)."""
    if name not in BUILTIN_LAYOUTS:
        raise KeyError(name)
    limit = np.full(len(_HOVER6), DEFAULT_LIMIT_N)
    if name == "hover6_stern_failed":
        limit[1] = 0.0
    return Layout(name=name, names=tuple(t[0] for t in _HOVER6),
                  position=np.array([t[1] for t in _HOVER6], dtype=float),
                  direction=np.array([t[2] for t in _HOVER6], dtype=float),
                  limit=limit, time_constant=np.zeros(len(_HOVER6)))


#: Names of the built-in layouts.
BUILTIN_LAYOUTS = ("hover6", "hover6_stern_failed")
