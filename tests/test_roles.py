"""One class per role and timing policy, picked in one place (auv_formation/ros/roles.py): the
node processes and the composed launch both build through it; no node branches on the clock;
topic names come from topics.py only. No DDS here: the ROS tests run the classes."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from auv_formation.ros import entry, roles
from auv_formation.ros.base import GraphNode
from auv_formation.ros.timing import FREE_GRACE_S, FreeRunning
from tests.conftest import paper_config

ROS = Path(__file__).resolve().parents[1] / "auv_formation" / "ros"
ADAPTERS = Path(__file__).resolve().parents[1] / "msgs_adapters"
NODE_FILES = ("plant_node.py", "plant_lockstep.py", "plant_free.py", "plant_viewer.py",
              "plant_guard.py", "guard.py", "controller_node.py", "observer_node.py",
              "leader_node.py", "roles.py", "timing.py")


@pytest.mark.parametrize("role", ["plant", "leader", "observer", "controller"])
def test_each_role_has_a_lockstep_and_a_free_running_class(role: str) -> None:
    lock, free = roles.node_class(role, False), roles.node_class(role, True)
    assert lock is not free
    assert issubclass(lock, GraphNode) and issubclass(free, GraphNode)
    assert issubclass(free, FreeRunning) and not issubclass(lock, FreeRunning)
    # the free-running class is not a lockstep one with a flag: neither derives from the other
    assert not issubclass(free, lock) and not issubclass(lock, free)
    assert lock.HOLDS_REFUSED and not free.HOLDS_REFUSED


def test_only_free_running_followers_and_leader_start_with_one_peer_after_a_grace() -> None:
    for role in ("leader", "observer", "controller"):
        cls = roles.node_class(role, True)
        assert not cls.peers_relaxed(cls, FREE_GRACE_S)
        assert cls.peers_relaxed(cls, FREE_GRACE_S + 0.1)
    for cls in (roles.node_class("plant", True),
                *(roles.node_class(r, False) for r in ("plant", "leader", "controller"))):
        assert not cls.peers_relaxed(cls, 1e9)


def test_the_floor_is_lockstep_and_unknown_roles_are_refused() -> None:
    from auv_formation.ros.floor import FloorPlant

    assert roles.node_class("plant", False, floor=True) is FloorPlant
    assert issubclass(FloorPlant, roles.node_class("plant", False))
    assert roles.node_class("recorder", False, floor=True) is roles.node_class("recorder", False)
    with pytest.raises(ValueError, match="lockstep only"):
        roles.node_class("plant", True, floor=True)
    with pytest.raises(ValueError, match="unknown role 'pilot'"):
        roles.node_class("pilot", False)


class _Made:
    def __init__(self, *args: object, **kwargs: object) -> None:
        self.args, self.kwargs = args, kwargs


@pytest.mark.parametrize("clock", ["sim", "wall"])
def test_node_processes_and_the_composed_launch_pick_classes_in_roles_only(
        monkeypatch: pytest.MonkeyPatch, clock: str) -> None:
    picked: list[tuple[str, bool, bool]] = []

    def fake(role: str, free: bool, floor: bool = False) -> type:
        picked.append((role, free, floor))
        return _Made

    monkeypatch.setattr(roles, "node_class", fake)
    cfg = paper_config(f"ros.clock={clock}")
    free = clock == "wall"
    n = entry.build_node("controller", cfg, follower="auv2")
    assert picked == [("controller", free, False)]
    assert n.args[2] == "auv2" and n.args[0] is cfg
    entry.build_node("recorder", cfg, bag="/nowhere")
    entry.build_node("plant", cfg)
    entry.build_node("leader", cfg, floor=True)
    assert picked[1:] == [("recorder", free, False), ("plant", free, False),
                          ("leader", free, True)]
    # the composed launch builds its nodes with the same call
    assert "from auv_formation.ros.entry import build_node" in (ROS / "launch.py").read_text()


def _sources() -> list[Path]:
    return [p for p in (*ROS.glob("*.py"), *ADAPTERS.glob("*.py")) if p.name != "topics.py"]


def test_no_node_branches_on_the_clock() -> None:
    offenders = [f"{p.name}:{i}" for p in ROS.glob("*.py")
                 for i, line in enumerate(p.read_text().splitlines(), 1)
                 if re.search(r"\bself\.free\b", line)]
    assert offenders == []


#: f-strings that spell a follower's topic instead of calling a topics.py helper
TOPIC_FSTRING = re.compile(r"""f["']/\{[^}]+\}/(pose|truth|path|estimate|disturbance|wrench|"""
                           r"""thrusters|ack|input|u_eq|tf|tf_static)\b""")


def test_topic_names_come_from_topics_py_only() -> None:
    offenders = [f"{p.name}:{i}: {line.strip()}" for p in _sources()
                 for i, line in enumerate(p.read_text().splitlines(), 1)
                 if TOPIC_FSTRING.search(line)]
    assert offenders == []


def test_no_node_changes_its_observers_step_length() -> None:
    """dt is passed to the observer's step (ObserverStepper.advance(u, h)), never set on it
    and reset afterwards."""
    offenders = [f"{p.name}:{i}" for p in ROS.glob("*.py")
                 for i, line in enumerate(p.read_text().splitlines(), 1)
                 if re.search(r"\.dt\s*=[^=]", line) and "self.dt, self.dt_ns" not in line]
    assert offenders == []


@pytest.mark.parametrize("name", NODE_FILES)
def test_node_modules_hold_one_job_each(name: str) -> None:
    assert len((ROS / name).read_text().splitlines()) <= 400


def test_the_chooser_and_the_guard_import_without_rclpy() -> None:
    """They are plain data and rules: a tool (or a test) can use them with no ROS install."""
    import subprocess
    import sys

    code = ("import sys; import auv_formation.ros.guard, auv_formation.ros.roles, "
            "auv_formation.ros.timing; assert 'rclpy' not in sys.modules, 'rclpy imported'")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120,
                   cwd=Path(__file__).resolve().parents[1])
