"""``auv-formation report`` on a real bag: figures exist and show something, and the numbers
of report.md equal the counts an independent reader gets from the bag."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread
from mcap_ros2.reader import read_ros2_messages
from rosbags.highlevel import AnyReader

from auv_formation.cli import main
from auv_formation.report import default_out
from tests.conftest import paper_config
from tests.ros.helpers import isolated_ros_env

STEPS = 300
PNG = b"\x89PNG\r\n\x1a\n"
FIGURES = ("fig01_trajectories.png", "fig02-06_e1.png", "fig07-11_velocity.png",
           "fig12-16_inputs.png", "wrench.png", "fig17-21_observer_x.png",
           "fig22-24_velocity_estimate.png", "fig25-29_intervals.png", "fig30_updates.png",
           "observers_replay.png", "fig31-33_observers_auv1.png",
           "fig31-33_observers_auv2.png", "observers_chatter_auv1.png",
           "observers_chatter_auv2.png")


#: what ``report`` draws without ``--all`` (auv_formation.report.DEFAULT_FIGURES)
DEFAULT = ("fig01_trajectories.png", "fig02-06_e1.png", "fig30_updates.png")


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """A 300-step composed ROS run recorded to a bag, and its report made by the CLI with
    every figure (``--all``); the default report of the same bag is beside it
    (``default``).

    Its tests' timeouts leave this set-up out (``func_only``): under a 2-process CPU hog it
    took over 230 s (the --all report alone 187.6 s) and was charged to whichever test came
    first, which timed out in its own cheap body. The set-up ends by itself: the run by its
    step and discovery timeouts, the report when its figures are drawn."""
    from auv_formation.ros.launch import launch

    tmp = tmp_path_factory.mktemp("report")
    cfg = paper_config(f"simulation.duration={STEPS * 0.01}", "ros.step_timeout=10",
                       "ros.discovery_timeout=30")
    bag = tmp / "bag"
    with isolated_ros_env():
        res = launch(cfg, str(bag), composed=True, quiet=True)
    assert res.code == 0, res
    out = tmp / "out"
    assert main(["report", str(bag), "--out", str(out), "--jobs", "1", "--all"]) == 0
    assert main(["report", str(bag), "--out", str(tmp / "default"), "--jobs", "1"]) == 0
    return bag, out


@pytest.mark.ros
@pytest.mark.timeout(240, func_only=True)
def test_every_figure_is_a_non_trivial_png(report_dir) -> None:
    _, out = report_dir
    for name in FIGURES:
        p = out / name
        assert p.exists(), name
        assert p.read_bytes()[:8] == PNG, name
        assert p.stat().st_size > 20_000, name
        img = imread(p)
        assert img.ndim == 3 and img.shape[0] > 300 and img.shape[1] > 300, name
        assert float(np.var(img[..., :3])) > 1e-3, name  # not a blank canvas
    assert (out / "report.md").stat().st_size > 2000
    assert (out / "report.json").exists()


@pytest.mark.ros
@pytest.mark.timeout(240, func_only=True)
def test_the_default_report_draws_the_headline_figures_with_the_same_numbers(
        report_dir) -> None:
    """Without --all: the headline figures only (no GIF), the same report.json, and
    report.md says how to draw the rest."""
    import json

    _, out = report_dir
    default = out.parent / "default"
    drawn = sorted(p.name for p in default.iterdir() if p.suffix in (".png", ".gif"))
    assert drawn == sorted(DEFAULT)
    assert set(DEFAULT) < set(FIGURES)
    for name in DEFAULT:  # the same figure as the one --all draws
        assert (default / name).read_bytes() == (out / name).read_bytes(), name
    assert json.loads((default / "report.json").read_text()) == \
        json.loads((out / "report.json").read_text())
    md = (default / "report.md").read_text()
    assert "report --all" in md and "formation.gif" not in md
    assert "report --all" not in (out / "report.md").read_text()


def _independent_counts(bag: Path) -> tuple[dict[str, int], dict[str, list[int]]]:
    """Wrench-topic messages (rosbags) and per-channel updates from the ack fired masks
    (mcap_ros2), without any code of this project."""
    with AnyReader([bag]) as reader:
        wrench = {c.topic.split("/")[1]: c.msgcount for c in reader.connections
                  if c.topic.endswith("/wrench")}
    updates: dict[str, list[int]] = {}
    with next(bag.glob("*.mcap")).open("rb") as fh:
        for m in read_ros2_messages(fh, topics=["/auv1/ack", "/auv2/ack"]):
            name = m.channel.topic.split("/")[1]
            mask = int(m.ros_msg.data[1])
            counts = updates.setdefault(name, [0] * 5)
            for j in range(5):
                counts[j] += (mask >> j) & 1
    return wrench, updates


def _table1_rows(md: str) -> dict[str, tuple[list[int], int]]:
    rows = {}
    for line in md.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 8 and cells[1] == "ours":
            nums = [int(re.match(r"(\d+)", c).group(1)) for c in cells[2:]]
            rows[cells[0]] = (nums[:5], nums[5])
    return rows


@pytest.mark.ros
@pytest.mark.timeout(240, func_only=True)
def test_table1_in_report_md_equals_an_independent_reader(report_dir) -> None:
    bag, out = report_dir
    rows = _table1_rows((out / "report.md").read_text())
    wrench, updates = _independent_counts(bag)
    assert set(rows) == set(wrench) == set(updates) == {"auv1", "auv2"}
    for name, (channels, msgs) in rows.items():
        assert channels == updates[name], name
        assert msgs == wrench[name], name
        assert 0 < msgs < STEPS


@pytest.mark.ros
@pytest.mark.timeout(240, func_only=True)
def test_report_states_both_reductions_and_the_theorem_bound(report_dir) -> None:
    """The numbers in the sentences, not just the words: the savings from the independent
    counts of the bag, and Theorem 1's bound from the hand-solved Lyapunov matrix."""
    from tests.test_theory import XI_PAPER, _t1_by_hand

    bag, out = report_dir
    md = (out / "report.md").read_text()
    wrench, updates = _independent_counts(bag)
    per = [100.0 * (1 - u / STEPS) for ups in updates.values() for u in ups]
    wr = [100.0 * (1 - n / STEPS) for n in wrench.values()]
    m = re.search(r"Per channel we save ([\d.]+)-([\d.]+) % of the updates", md)
    assert m and (m[1], m[2]) == (f"{min(per):.1f}", f"{max(per):.1f}"), m
    m = re.search(r"\*\*On the wire that is ([\d.]+)-([\d.]+) % fewer wrench messages\*\*", md)
    assert m and (m[1], m[2]) == (f"{min(wr):.1f}", f"{max(wr):.1f}"), m
    assert max(wr) < min(per)  # the wire saves less than any one channel
    printed, deriv, _ = _t1_by_hand(XI_PAPER, XI_PAPER, 0.8, 1.2, 1.0)
    bounds = re.findall(r"\*\*T1 ≤ ([\d.e+-]+) s\*\*", md)
    assert bounds == [f"{printed:.3g}", f"{deriv:.3g}"], bounds
    assert "Pareto" not in md  # the sweep is a separate command
    for name in FIGURES:
        assert f"({name})" in md, name


def test_default_output_directory_is_beside_the_bag(tmp_path: Path) -> None:
    assert default_out(tmp_path / "runs" / "c1") == tmp_path / "runs" / "c1_report"
    assert default_out(tmp_path / "x" / "b_0.mcap") == tmp_path / "x" / "b_0_report"


def test_report_of_something_that_is_not_a_bag_exits_2(tmp_path: Path, capsys) -> None:
    assert main(["report", str(tmp_path / "missing")]) == 2
    assert "report:" in capsys.readouterr().err
    assert not (tmp_path / "missing_report").exists()


@pytest.mark.ros
@pytest.mark.timeout(240, func_only=True)
def test_the_formation_animation_has_frames_that_move(report_dir) -> None:
    from PIL import Image

    _, out = report_dir
    gif = Image.open(out / "formation.gif")
    assert gif.format == "GIF" and gif.n_frames == 30
    frames = []
    for i in (0, gif.n_frames - 1):
        gif.seek(i)
        frames.append(np.asarray(gif.convert("RGB"), dtype=float))
    assert float(np.var(frames[0])) > 1e-3
    assert np.abs(frames[0] - frames[1]).mean() > 0.5  # the vehicles moved
    assert "formation.gif" in (out / "report.md").read_text()


@pytest.mark.ros
@pytest.mark.timeout(240)
def test_replay_of_a_free_running_bag_uses_the_held_wrench(tmp_path: Path) -> None:
    """A free-running run (no lockstep) leaves steps no controller acknowledged; the replay
    fed their NaN inputs and reported every observer "diverged" (issue 18). Now those steps
    take the held wrench's input: nothing diverges, RSDASO settles from every initial error
    within the recording, and the notes say how many steps were filled."""
    from auv_formation.report.data import run_view
    from auv_formation.report.replay import replay_observers
    from auv_formation.ros.launch import launch

    cfg = paper_config("ros.clock=wall", "simulation.duration=8.0", "ros.step_timeout=5",
                       "ros.discovery_timeout=30")
    bag = tmp_path / "bag"
    with isolated_ros_env():
        res = launch(cfg, str(bag), composed=True, quiet=True)
    assert res.code == 0, res
    view = run_view(bag)
    unacked = [int((~f.acked).sum()) for f in view.followers]
    rp = replay_observers(view)
    assert rp.impossible is None and len(rp.results) == 18
    assert not any(r.diverged for r in rp.results)
    assert all(r.settle_x_s is not None for r in rp.results if r.observer == "rsdaso")
    if any(unacked):
        assert rp.inputs.filled == unacked
        assert "without an acknowledgement" in rp.inputs.notes[0]
