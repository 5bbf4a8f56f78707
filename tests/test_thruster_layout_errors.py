"""A bad thruster of a layout written in the configuration is refused at load in one line
that names it: ``thrusters.layouts[i].thrusters[k].<field> = value: rule``
(auv_formation/config/thrusters.py, ``validate_thrusters``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml

from auv_formation.config import ConfigError, load_config, read_yaml
from plant_sim.thrusters import builtin_layout
from tests.conftest import ROOT

THR = ROOT / "config" / "thrusters.yaml"


def _layout_config(tmp_path: Path, k: int, **bad: Any) -> Path:
    """config/thrusters.yaml on a written copy of the hover6 layout, thruster ``k`` changed."""
    data = read_yaml(THR)
    lay = builtin_layout("hover6")
    thrusters = [{"name": n, "position": [float(v) for v in p],
                  "direction": [float(v) for v in d], "limit": 250.0, "time_constant": 0.0}
                 for n, p, d in zip(lay.names, lay.position, lay.direction, strict=True)]
    thrusters[k].update(bad)
    data["thrusters"].update(layout="written", layouts=[{"name": "written",
                                                         "thrusters": thrusters}])
    path = tmp_path / "written.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_the_written_layout_itself_loads(tmp_path: Path) -> None:
    load_config(_layout_config(tmp_path, 0), ["simulation.duration=1.0"])


@pytest.mark.parametrize(("field", "value", "rule"), [
    ("direction", [1.5, 0.0, 0.0], "must be a unit vector (its norm is 1.5)"),
    ("limit", -1.0, "must be >= 0 N (0 = failed)"),
    ("time_constant", -0.1, "must be >= 0 s (0 = no lag)"),
])
def test_a_bad_thruster_is_named_by_its_key(tmp_path: Path, field: str, value: Any,
                                            rule: str) -> None:
    with pytest.raises(ConfigError) as exc:
        load_config(_layout_config(tmp_path, 2, **{field: value}), ["simulation.duration=1.0"])
    msg = str(exc.value)
    assert len(msg.splitlines()) == 1
    assert msg.startswith(f"thrusters.layouts[0].thrusters[2].{field} = "), msg
    assert msg.endswith(rule), msg
