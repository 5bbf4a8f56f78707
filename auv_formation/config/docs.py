"""``docs/config.md``: every configuration key with its type, default, unit, meaning and what
the loader refuses, generated from the code so that it cannot drift from it.

* Keys, types and defaults come from the frozen dataclasses of :mod:`auv_formation.config`
  (and :class:`plant_sim.model.AUVParams` for ``model``).
* Unit and meaning come from the field's own line in the source: the trailing comment
  (``dt: float = 0.01  # s``) and the ``#:`` comment lines above it. A field without a unit
  comment takes it from :data:`UNITS` here; ``tests/test_docs.py`` fails on a key that has
  neither, so a new key cannot arrive undocumented.
* "Refused" is not written by hand: each key is set, one at a time, on ``config/paper.yaml``
  to a few probe values of its type (for a number: -1, 0, 1e300, a string), and whatever
  :func:`auv_formation.config.load_config` says is quoted. It is therefore the validator's own
  wording, as true as the validator.

Regenerate with ``python -m auv_formation.config.docs > docs/config.md``.
"""

from __future__ import annotations

import dataclasses
import inspect
import io
import re
import sys
import tokenize
import typing
from pathlib import Path
from typing import Any, Literal, get_args, get_origin

from auv_formation.config import FollowerConfig, ScenarioConfig, load_config
from auv_formation.config.parsing import ConfigError

__all__ = ["UNITS", "KeyDoc", "config_keys", "config_markdown"]

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "config" / "paper.yaml"

#: Units of fields whose source line carries none ("-" = dimensionless, "" = not a quantity).
UNITS: dict[str, str] = {
    "name": "",
    "simulation.plant_substeps": "-",
    "disturbance.kind": "",
    "disturbance.scale": "-",
    "leader.kind": "",
    "observer.kind": "",
    "observer.a_bar": "-",
    "observer.b_bar": "-",
    "observer.mu": "gains of Eq. (11) (fractional powers)",
    "observer.eps": "gains of Eq. (11) (fractional powers)",
    "observer.gamma": "m/s^3, rad/s^3",
    "observer.switch": "",
    "observer.L": "m/s^3",
    "observer.fdo_lambda": "1/s",
    "observer.ftdo_k": "gains (docs/equations.md §6)",
    "observer.ftdo_h": "gain (docs/equations.md §6)",
    "controller.alpha": "-",
    "controller.beta": "-",
    "controller.b1": "1/s",
    "controller.c1": "1/s",
    "controller.b2": "1/s",
    "controller.c2": "1/s",
    "controller.vd_dot": "",
    "controller.pose": "",
    "controller.on_violation": "",
    "controller.saturation_margin": "-",
    "controller.hold": "s",
    "controller.hold_terms": "",
    "controller.coupling_rate": "1/s",
    "controller.drift_filter": "s",
    "controller.link_delay_steps": "steps",
    "trigger.mode": "",
    "trigger.delta": "-",
    "trigger.ell": "-",
    "trigger.chi": "m/s^2, rad/s^2",
    "trigger.s1": "m/s^2, rad/s^2",
    "trigger.s2": "m/s^2, rad/s^2",
    "trigger.dwell_steps": "steps",
    "trigger.sigma": "-",
    "trigger.eta0": "-",
    "trigger.integral_reference": "",
    "transport.mode": "",
    "transport.drop_probability": "-",
    "transport.delay_steps": "steps",
    "transport.seed": "",
    "transport.resend": "",
    "followers[].name": "",
    "followers[].offset": "m, rad",
    "followers[].kappa1": "m, rad",
    "followers[].kappa2": "m/s, rad/s",
    "followers[].initial_error": "m, rad",
    "followers[].initial_velocity": "m/s, rad/s (body frame)",
    "metrics.observer_band_x": "m, rad",
    "metrics.observer_band_v": "m/s, rad/s",
    "metrics.tail_fraction": "-",
    "sensors.pose_noise_std": "m, rad",
    "sensors.seed": "",
    "ros.publish_truth": "",
    "ros.clock": "",
    "ros.on_intruder": "",
    "ros.frames": "",
    "thrusters.enabled": "",
    "thrusters.layout": "",
    "thrusters.per_follower": "",
    "thrusters.layouts": "",
    "thrusters.law": "",
    "thrusters.budget": "-",
    "thrusters.room": "-",
    "thrusters.layouts[].name": "",
    "thrusters.layouts[].thrusters": "",
    "thrusters.layouts[].thrusters[].name": "",
    "thrusters.layouts[].thrusters[].position": "m (body frame: x forward, y starboard, z down)",
    "thrusters.layouts[].thrusters[].direction": "- (unit vector, body frame)",
}

_SECTION_KEYS = ("simulation", "model", "disturbance", "leader", "observer", "controller",
                 "trigger", "transport", "metrics", "sensors", "ros", "thrusters")
#: the sections of list items inside a section: (key prefix, the item class's owner field)
_NESTED = (("thrusters.layouts[]", "thrusters", "layouts"),
           ("thrusters.layouts[].thrusters[]", "thrusters.layouts[]", "thrusters"))


@dataclasses.dataclass(frozen=True)
class KeyDoc:
    """One configuration key: ``key`` as written in an override (``followers[].kappa1`` for a
    follower's), its type, default, unit, meaning and the loader's answers to the probes."""

    key: str
    type: str
    default: str
    unit: str
    meaning: str
    refused: tuple[tuple[str, str], ...]


def _field_comments(cls: type) -> dict[str, tuple[str, str]]:
    """``{field: (trailing comment, '#:' comment above)}`` from the class's source."""
    src = inspect.getsource(cls)
    out: dict[str, tuple[str, str]] = {}
    pending: list[str] = []
    line_field: dict[int, str] = {}
    for lineno, line in enumerate(src.splitlines(), 1):
        m = re.match(r"\s+([A-Za-z_][A-Za-z0-9_]*)\s*:\s*[^=]+?(=|$)", line)
        if m and not line.strip().startswith("#"):
            line_field[lineno] = m.group(1)
    trailing: dict[int, str] = {}
    for tok in tokenize.generate_tokens(io.StringIO(src).readline):
        if tok.type == tokenize.COMMENT:
            trailing[tok.start[0]] = tok.string
    for lineno, line in enumerate(src.splitlines(), 1):
        stripped = line.strip()
        if stripped.startswith("#:"):
            pending.append(stripped[2:].strip())
            continue
        name = line_field.get(lineno)
        if name is not None:
            comment = trailing.get(lineno, "")
            comment = comment[1:].strip() if comment and not stripped.startswith("#") else ""
            out[name] = (comment, " ".join(pending))
        pending = [] if not stripped.startswith("#") else pending
    return out


def _type_name(tp: Any) -> str:
    if get_origin(tp) is Literal:
        return " \\| ".join(f"`{a}`" for a in get_args(tp))
    if tp is float:
        return "number"
    if tp is int:
        return "integer"
    if tp is bool:
        return "true \\| false"
    if tp is str:
        return "string"
    origin = get_origin(tp)
    if origin is tuple and len(get_args(tp)) == 2 and get_args(tp)[1] is Ellipsis:
        item = get_args(tp)[0]
        return "list of " + ("strings" if item is str else f"`{item.__name__}` items")
    if origin is tuple:
        return f"list of {len(get_args(tp))} numbers"
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        names = [_type_name(a) for a in get_args(tp)]
        return "number or list of 5" if names[0] == "number" else " or ".join(names)
    return getattr(tp, "__name__", str(tp))


def _probes(tp: Any) -> list[Any]:
    if get_origin(tp) is Literal:
        return ["bogus"]
    if tp is bool:
        return ["maybe"]
    if tp is int:
        return [-1, 0, 1.5, 2**64]
    if tp is str:
        return ["", "has space"]
    origin = get_origin(tp)
    if origin is tuple:
        n = len(get_args(tp))
        return [[1.0], [-1.0] * n, [1e300] * n]
    return [-1.0, 0.0, 1e300, "abc"]


def _yaml_value(v: Any) -> str:
    if isinstance(v, str):
        return repr(v) if v == "" or " " in v else v
    return str(v)


#: overrides a key's probes are made with (a section that is checked only when it is on)
PROBE_WITH: dict[str, tuple[str, ...]] = {"thrusters.": ("thrusters.enabled=true",)}


def _refusals(key: str, tp: Any) -> tuple[tuple[str, str], ...]:
    out = []
    base = next((list(v) for k, v in PROBE_WITH.items()
                 if key.startswith(k) and key != "thrusters.enabled"), [])
    for probe in _probes(tp):
        override = f"{key}={_yaml_value(probe)}"
        try:
            load_config(PAPER, [*base, override])
        except ConfigError as exc:
            out.append((_yaml_value(probe), str(exc)))
        else:
            out.append((_yaml_value(probe), "accepted"))
    return tuple(out)


def _fmt_default(v: Any) -> str:
    if v is dataclasses.MISSING:
        return "required"
    if isinstance(v, tuple):
        return "[" + ", ".join(_fmt_default(x) for x in v) + "]"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _docs_of(prefix: str, cls: type, probe_prefix: str | None) -> list[KeyDoc]:
    """The keys of the dataclass ``cls``; ``probe_prefix`` None: not probed (the items of a
    list the paper scenario does not have)."""
    hints = typing.get_type_hints(cls)
    comments = _field_comments(cls)
    rows = []
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        key = f"{prefix}{f.name}"
        tp = hints[f.name]
        trailing, above = comments.get(f.name, ("", ""))
        unit = UNITS.get(key)
        meaning = above
        if unit is None:
            unit, _, rest = trailing.partition(",")
            unit = unit.strip()
            meaning = " ".join(x for x in (above, rest.strip()) if x)
        elif trailing:
            meaning = " ".join(x for x in (above, trailing) if x)
        default = f.default
        if default is dataclasses.MISSING and f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        refused = (() if probe_prefix is None
                   else _refusals(f"{probe_prefix}{f.name}", tp))
        rows.append(KeyDoc(key, _type_name(tp), _fmt_default(default), unit, meaning,
                           refused))
    return rows


def config_keys() -> dict[str, tuple[str, list[KeyDoc]]]:
    """``{section: (its docstring, its keys)}`` in the order of a YAML file."""
    hints = typing.get_type_hints(ScenarioConfig)
    out: dict[str, tuple[str, list[KeyDoc]]] = {}
    top = [d for d in _docs_of("", ScenarioConfig, "")
           if d.key not in _SECTION_KEYS and d.key != "followers"]
    out["(top level)"] = ("The scenario's name: a label printed in summaries and study "
                          "titles.", top)
    for name in _SECTION_KEYS:
        cls = hints[name]
        out[name] = (inspect.getdoc(cls) or "", _docs_of(f"{name}.", cls, f"{name}."))
    out["followers"] = (inspect.getdoc(FollowerConfig) or "",
                        _docs_of("followers[].", FollowerConfig, "followers[0]."))
    classes = {name: hints[name] for name in _SECTION_KEYS}
    for key, owner, fld in _NESTED:
        item = get_args(typing.get_type_hints(classes[owner])[fld])[0]
        classes[key] = item
        out[key] = (inspect.getdoc(item) or "", _docs_of(f"{key}.", item, None))
    return out


def _cell(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|")


def config_markdown() -> str:
    """The whole of ``docs/config.md``."""
    sections = config_keys()
    n = sum(len(rows) for _, rows in sections.values())
    lines = [
        "# Configuration keys",
        "",
        "<!-- generated by `python -m auv_formation.config.docs > docs/config.md`; "
        "tests/test_docs.py checks it -->",
        "",
        f"Every key a scenario file may set ({n} keys), with its type, its default (what a key "
        "left out of the file takes), its unit and what it means. Set any of them on the "
        "command line with `--set key=value` (a follower's key as `followers[0].kappa1`). "
        "The column *refused* is the loader's own answer when the key alone is set, on "
        "`config/paper.yaml`, to each probe value shown (a number key is probed with -1, 0, "
        "1e300 and a string; a `thrusters` key with `thrusters.enabled=true` beside it, "
        "since the section is checked only when it is on); `accepted` means the loader "
        "took it. Rules that tie several "
        "keys together (the initial state inside the barriers, T/dt an integer, ...) appear "
        "where a probe meets them; docs/equations.md gives the theory behind each rule.",
        "",
    ]
    for section, (doc, rows) in sections.items():
        lines += [f"## {section}", "", _cell(doc), "",
                  "| key | type | default | unit | meaning | refused |",
                  "|---|---|---|---|---|---|"]
        for r in rows:
            refused = ("<br>".join(f"`{p}`: {_cell(msg)}" for p, msg in r.refused)
                       or "not probed (an item of a list; its rules apply when it is given)")
            lines.append(f"| `{r.key}` | {r.type} | `{_cell(r.default)}` | {_cell(r.unit)} | "
                         f"{_cell(r.meaning)} | {refused} |")
        lines.append("")
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover - the generator's command line
    sys.stdout.write(config_markdown())
