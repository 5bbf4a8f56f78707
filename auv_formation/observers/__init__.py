"""Observers of pose, velocity and lumped disturbance from pose measurements only.

``rsdaso`` is the paper's (Eq. (11)); ``fdo`` and ``ftdo`` are the baselines of Figs. 31-33.
"""

from auv_formation.observers.base import Observer, ObserverOutput, ObserverState
from auv_formation.observers.levant import FDO, FTDO
from auv_formation.observers.rsdaso import RSDASO

__all__ = ["FDO", "FTDO", "RSDASO", "Observer", "ObserverOutput", "ObserverState"]
