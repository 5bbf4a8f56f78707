"""The sweep's grid: every run of ``auv-formation sweep`` (mode, threshold factor, design)
as a validated configuration, and the defaults of the grid (:mod:`auv_formation.sweep`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from auv_formation.config import ScenarioConfig, load_config, steps_override
from auv_formation.config.parsing import ConfigError
from auv_formation.triggers.registry import ALL_MODES

__all__ = ["DEFAULT_FACTORS", "DEFAULT_MESSAGE_DESIGN", "DEFAULT_MODES", "DEFAULT_STEPS",
           "DEFAULT_TOLERANCE_FACTORS", "PAPER_LAW", "SCALABLE", "SweepPoint", "build_points",
           "check_grid", "fmt_threshold"]

DEFAULT_MODES: tuple[str, ...] = ALL_MODES
DEFAULT_FACTORS: tuple[float, ...] = (0.25, 1.0, 4.0, 16.0, 64.0)
#: factors on trigger.tolerance for the whole-message modes
DEFAULT_TOLERANCE_FACTORS: tuple[float, ...] = (0.25, 0.5, 1.0, 2.0, 4.0)
#: the observer, law and trigger settings the whole-message modes are swept with
#: (config/efficient.yaml's; the tolerance is the grid's factor 1)
DEFAULT_MESSAGE_DESIGN: tuple[str, ...] = (
    "observer.switch=implicit_zoh", "controller.hold=0.25", "controller.hold_terms=alpha",
    "controller.coupling_rate=1.0", "trigger.cap=20.0", "trigger.tolerance=0.0001")
#: the paper's law (19), (23): what a fair baseline runs with, whatever the design holds
PAPER_LAW: tuple[str, ...] = ("controller.hold=0.0", "controller.hold_terms=both",
                              "controller.coupling_rate=0.0")
DEFAULT_STEPS = 10_000
SCALABLE: tuple[str, ...] = ("s1", "s2", "chi", "ell")


@dataclass(frozen=True)
class SweepPoint:
    """One run of the grid: its mode, factor and the validated config."""

    mode: str
    factor: float | None
    scaled: tuple[str, ...]
    config: ScenarioConfig
    design: tuple[str, ...] = ()
    fair_baseline: bool = False


def fmt_threshold(value: float | tuple[float, ...]) -> str:
    """A threshold as the CSV shows it (five values joined by ``;`` when per-channel)."""
    if isinstance(value, tuple):
        return ";".join(f"{v:g}" for v in value)
    return f"{value:g}"


def _scaled_value(value: float | tuple[float, ...], factor: float) -> str:
    """YAML text of ``value * factor`` (a number or a list of five)."""
    if isinstance(value, tuple):
        return "[" + ", ".join(repr(float(v) * factor) for v in value) + "]"
    return repr(float(value) * factor)


def check_grid(scale: Sequence[str], factors: Sequence[float],
               tolerance_factors: Sequence[float]) -> None:
    """Refuse a bad grid (:class:`ConfigError` naming the flag): called by :func:`build_points`
    and by the command before it compiles anything, so a typo costs no compilation."""
    for key in scale:
        if key not in SCALABLE:
            raise ConfigError("--scale", key, f"must be one of {', '.join(SCALABLE)}")
    if not factors:
        raise ConfigError("--grid", "", "at least one factor is required")
    for f in factors:
        if not f > 0:
            raise ConfigError("--grid", f, "factors must be > 0")
    for f in tolerance_factors:
        if not f > 0:
            raise ConfigError("--tolerance-grid", f, "factors must be > 0")


def build_points(config: str | Path, overrides: Sequence[str] = (),
                 modes: Sequence[str] = DEFAULT_MODES,
                 factors: Sequence[float] = DEFAULT_FACTORS,
                 scale: Sequence[str] = ("s1", "s2"),
                 steps: int | None = DEFAULT_STEPS,
                 tolerance_factors: Sequence[float] = DEFAULT_TOLERANCE_FACTORS,
                 message_design: Sequence[str] = DEFAULT_MESSAGE_DESIGN) -> list[SweepPoint]:
    """Every run of the grid, each config loaded and validated up front (a bad value fails
    here, before any run, with :class:`ConfigError`). The whole-message modes get
    ``message_design`` and ``tolerance_factors`` times its ``trigger.tolerance`` (the
    config's when the design sets none); with any of them, one fair baseline: time-triggered
    with the design's observer and the paper's law (:data:`PAPER_LAW` after the design). A
    time-triggered run of the paper's family is the config's own fair baseline when the
    config runs the paper's law."""
    from auv_formation.triggers import MESSAGE_MODES

    check_grid(scale, factors, tolerance_factors)
    base_over = list(overrides)
    if steps is not None:  # before the config is validated: the rules see the swept horizon
        if steps < 1:
            raise ConfigError("--steps", steps, "must be >= 1")
        base_over.append(steps_override(config, base_over, steps))
    base = load_config(config, base_over)
    design = tuple(message_design)
    points = []
    for mode in modes:
        if mode == "time":
            cfg = load_config(config, [*base_over, "trigger.mode=time"])
            c = cfg.controller
            paper_law = c.hold == 0.0 and c.coupling_rate == 0.0
            points.append(SweepPoint("time", None, (), cfg, fair_baseline=paper_law))
            continue
        if mode in MESSAGE_MODES:
            continue
        for f in factors:
            over = [*base_over, f"trigger.mode={mode}"]
            over += [f"trigger.{k}={_scaled_value(getattr(base.trigger, k), f)}" for k in scale]
            points.append(SweepPoint(mode, float(f), tuple(scale), load_config(config, over)))
    message = [m for m in modes if m in MESSAGE_MODES]
    tol = load_config(config, [*base_over, *design]).trigger.tolerance
    if message and design:  # the fair baseline: the design's observer, the paper's law
        cfg = load_config(config, [*base_over, *design, *PAPER_LAW, "trigger.mode=time"])
        shown = (*(d for d in design if d.startswith("observer.")), *PAPER_LAW)
        points.append(SweepPoint("time", None, (), cfg, shown, fair_baseline=True))
    for mode in message:
        for f in tolerance_factors:
            over = [*base_over, *design, f"trigger.mode={mode}",
                    f"trigger.tolerance={_scaled_value(tol, f)}"]
            points.append(SweepPoint(mode, float(f), ("tolerance",), load_config(config, over),
                                     design))
    return points
