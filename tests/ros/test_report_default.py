"""The default report (issue 23: <= 10 s at load 4): the headline figures, the GIF on request,
the bag read once.

A short composed ROS run is recorded to a bag; ``report --gif`` must draw the default figures
and the formation's animation from that bag, and read the bag's messages once (the command's
check and the report share one reading).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from PIL import Image

from auv_formation.cli import main
from auv_formation.report import DEFAULT_FIGURES
from tests.conftest import paper_config
from tests.ros.helpers import isolated_ros_env

STEPS = 120


@pytest.fixture(scope="module")
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from auv_formation.ros.launch import launch

    tmp = tmp_path_factory.mktemp("report_default")
    cfg = paper_config(f"simulation.duration={STEPS * 0.01}", "ros.step_timeout=10",
                       "ros.discovery_timeout=30")
    with isolated_ros_env():
        res = launch(cfg, str(tmp / "bag"), composed=True, quiet=True)
    assert res.code == 0, res
    return tmp / "bag"


@pytest.mark.ros
@pytest.mark.timeout(240)
def test_gif_adds_the_animation_to_the_default_figures_and_the_bag_is_read_once(
        bag: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import auv_formation.recording as recording

    reads: list[tuple[str, bool]] = []
    real = recording._read_run

    def counted(path: Path, signals: bool):
        reads.append((str(path), signals))
        return real(path, signals)

    recording._RUNS.clear()  # nothing read before this command
    monkeypatch.setattr(recording, "_read_run", counted)
    out = tmp_path / "out"
    assert main(["report", str(bag), "--out", str(out), "--jobs", "1", "--gif"]) == 0
    assert reads == [(str(bag), True)]
    drawn = sorted(p.name for p in out.iterdir() if p.suffix in (".png", ".gif"))
    assert drawn == ["fig01_trajectories.png", "fig02-06_e1.png", "fig30_updates.png",
                     "formation.gif"]
    with Image.open(out / "formation.gif") as im:
        assert im.n_frames == 30  # frames spread over the bag's 120 steps
        assert im.size == (512, 416)
    md = (out / "report.md").read_text()
    assert "(formation.gif)" in md and "(fig30_updates.png)" in md
    assert "(fig12-16_inputs.png)" not in md


def test_the_default_set_is_the_light_one() -> None:
    """The heavy figures (Figs. 12-16: 20 axes, 25-29: 10 log axes) are drawn with --all."""
    assert DEFAULT_FIGURES == {"Fig. 1", "Figs. 2-6", "Fig. 30",
                               "Thruster commands against their limits (N)"}
