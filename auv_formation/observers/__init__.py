"""Observers of pose, velocity and lumped disturbance from pose measurements only.

``rsdaso`` is the paper's (Eq. (11)); ``fdo`` and ``ftdo`` are the baselines of Figs. 31-33.
An observer is a :class:`KernelObserver` made of one of the gain sets :class:`RSDASO`,
:class:`FDO`, :class:`FTDO`, e.g. ``KernelObserver(RSDASO())``. Modules, bottom up:
:mod:`~auv_formation.observers.kinds` (the kernels' kind codes), ``rsdaso`` and ``levant``
(kernels and gains), :mod:`~auv_formation.observers.dispatch` (one entry for every kernel),
:mod:`~auv_formation.observers.base` (states, outputs, the array runner).

The names below are imported from their modules on first use (PEP 562), so a module of this
package without kernels (``kinds``, ``exponents``) loads no compiler.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

#: Public name -> the module that defines it.
_HOME: dict[str, str] = {
    **dict.fromkeys(("KernelObserver", "Observer", "ObserverOutput", "ObserverParams",
                     "ObserverState"), "base"),
    "FDO": "levant",
    "FTDO": "levant",
    "RSDASO": "rsdaso",
}

__all__ = ["FDO", "FTDO", "RSDASO", "KernelObserver", "Observer", "ObserverOutput",
           "ObserverParams", "ObserverState"]


def __getattr__(name: str) -> Any:
    """Import a public name's module on first use (PEP 562)."""
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module 'auv_formation.observers' has no attribute {name!r}")
    value = getattr(import_module(f"auv_formation.observers.{home}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
