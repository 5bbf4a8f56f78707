"""A scenario file to a validated :class:`~auv_formation.config.schema.ScenarioConfig`: read the
YAML safely, apply the overrides, load the dataclasses, check every rule."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from auv_formation.config.limits import (
    MAX_DURATION_S,
)
from auv_formation.config.overrides import apply_overrides
from auv_formation.config.parsing import (
    ConfigError,
    load_dataclass,
    read_yaml_file,
)
from auv_formation.config.rules import validate
from auv_formation.config.schema import (
    ScenarioConfig,
)

__all__ = ["load_config", "parse_config", "read_yaml", "steps_override", "with_changes"]


def parse_config(data: Any, source: str = "config", kernels: bool = True) -> ScenarioConfig:
    """Mapping (parsed YAML) -> validated :class:`ScenarioConfig` (``kernels``: see
    :func:`auv_formation.config.rules.validate`)."""
    if not isinstance(data, dict):
        raise ConfigError(source, type(data).__name__, "the top level must be a mapping")
    cfg = load_dataclass(ScenarioConfig, data)
    return validate(cfg, kernels)



def read_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping; problems (unreadable, not a regular file, not UTF-8, not YAML,
    duplicate keys) become :class:`ConfigError`."""
    data = read_yaml_file(path)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(str(path), type(data).__name__, "the top level must be a mapping")
    return data


def load_config(path: str | Path, overrides: list[str] | None = None,
                kernels: bool = True) -> ScenarioConfig:
    """Load, override and validate a scenario YAML file. ``kernels=False``: without the rules
    that run the compiled core (:func:`auv_formation.config.rules.validate`), for a process
    that computes nothing."""
    data = apply_overrides(read_yaml(path), overrides or [])
    return parse_config(data, str(path), kernels)


def steps_override(path: str | Path, overrides: list[str], steps: int) -> str:
    """The override ``simulation.duration=...`` that gives ``steps`` steps of the scenario's
    dt (the file with ``overrides``), read before the whole configuration is validated: a rule
    that depends on the horizon (``controller.link_delay_steps``, ``transport.delay_steps``,
    ...) is then checked against the ``steps`` asked for, not against the file's own
    duration. A dt that is not a number is reported here; any other problem when the result
    is loaded."""
    data = apply_overrides(read_yaml(path), list(overrides))
    dt = load_dataclass(ScenarioConfig, data).simulation.dt
    duration = steps * dt
    if dt > 0 and not duration <= MAX_DURATION_S:
        raise ConfigError("--steps", steps, f"gives a horizon of {steps} x dt = {steps} x "
                          f"{dt!r} s = {duration:.4g} s; it must be <= {MAX_DURATION_S} s "
                          "(68 years): ROS time stamps count seconds in 32 bits")
    return f"simulation.duration={duration!r}"


def with_changes(cfg: ScenarioConfig, **sections: Any) -> ScenarioConfig:
    """A copy of ``cfg`` with whole sections replaced, validated again."""
    return validate(replace(cfg, **sections))
