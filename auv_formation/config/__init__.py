"""Scenario configuration: one YAML file -> frozen dataclasses, validated at load time.

==================  ===========================================================================
``schema``          the dataclasses: sections, fields, defaults, units (docs/config.md)
``rules``           every rule a value must satisfy, ``validate`` (docs/equations.md §§1-7)
``limits``          this implementation's ranges (names, magnitudes, waits) and why
``overrides``       the ``--set section.key=value`` language
``parsing``         safe YAML reading, ``ConfigError`` (one line: key, value, rule)
``thrusters``      the ``thrusters:`` section and its feasibility rules
``loader``          file + overrides -> validated ``ScenarioConfig`` (``load_config``)
``dump``            a configuration back to YAML (what the nodes and the bag receive)
``docs``            the generator of docs/config.md
==================  ===========================================================================

Every public name of those modules is importable from here (``from auv_formation.config
import load_config, ScenarioConfig``); a module is imported on first use, so importing
``auv_formation.config.parsing`` alone (the command line's error type) loads no numerical code.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from auv_formation.config.limits import *  # noqa: F403
    from auv_formation.config.loader import *  # noqa: F403
    from auv_formation.config.overrides import *  # noqa: F403
    from auv_formation.config.parsing import *  # noqa: F403
    from auv_formation.config.rules import *  # noqa: F403
    from auv_formation.config.schema import *  # noqa: F403
    from auv_formation.config.thrusters import *  # noqa: F403

#: The modules whose public names this package hands on, searched in this order.
_MODULES = ("schema", "loader", "rules", "limits", "overrides", "parsing", "thrusters")

#: Public name -> its module (the union of the modules' ``__all__``; tests/test_config_package.py
#: checks it).
_HOME: dict[str, str] = {
    **dict.fromkeys(("ControllerConfig", "DisturbanceConfig", "FollowerConfig", "LeaderConfig",
                     "MetricsConfig", "ObserverConfig", "PerChannel", "RosConfig",
                     "ScenarioConfig", "SensorsConfig", "SimulationConfig", "TransportConfig",
                     "TriggerConfig", "Vec3", "Vec5"), "schema"),
    **dict.fromkeys(("load_config", "parse_config", "read_yaml", "steps_override",
                     "with_changes"), "loader"),
    "validate": "rules",
    **dict.fromkeys(("COLUMN_SUFFIXES", "MAX_DISTURBANCE_SCALE", "MAX_DRIFT_FILTER_S",
                     "MAX_DURATION_S", "MAX_GAIN", "MAX_MODEL_COEFFICIENT", "MAX_NAME_LENGTH",
                     "MAX_SPEED", "MAX_SUBSTEPS",
                     "MAX_WAIT_S", "MIN_DISCOVERY_S", "MIN_INPUT_WATCHDOG_S",
                     "MIN_INPUT_WATCHDOG_STEPS", "MIN_MASS", "MIN_STEP_TIMEOUT_S",
                     "POSITION_LIMIT", "RESERVED_NAMES", "RESOLUTION", "ROS_NAME"), "limits"),
    "apply_overrides": "overrides",
    **dict.fromkeys(("LayoutConfig", "ThrusterConfig", "ThrustersConfig", "follower_layouts",
                     "layout_from_config", "validate_thrusters"), "thrusters"),
    **dict.fromkeys(("ConfigError", "NO_VALUE", "MAX_FILE_BYTES", "MAX_NODES",
                     "load_dataclass", "parse_yaml", "read_text_file", "read_yaml_file"),
                    "parsing"),
}

__all__ = sorted(_HOME)


def __getattr__(name: str) -> Any:
    """Import a public name's module on first use (PEP 562)."""
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module 'auv_formation.config' has no attribute {name!r}")
    value = getattr(import_module(f"auv_formation.config.{home}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
