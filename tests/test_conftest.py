"""What tests/conftest.py promises every test: no property test depends on how fast the
machine is (no hypothesis deadline), whatever its own ``@settings`` say about examples."""

from __future__ import annotations

from types import SimpleNamespace

from hypothesis import given, settings
from hypothesis import strategies as st


def test_property_tests_have_no_wall_clock_deadline() -> None:
    assert settings().deadline is None
    assert settings(max_examples=7).deadline is None  # a test's own settings keep it


@given(st.integers())
def test_a_property_test_runs_under_the_suite_profile(_x: int) -> None:
    assert settings.default is not None and settings.default.deadline is None


class _Item:
    def __init__(self, ros: bool) -> None:
        self.ros = ros

    def get_closest_marker(self, name: str) -> object | None:
        return object() if name == "ros" and self.ros else None


def test_ros_kernels_are_compiled_after_collection_not_inside_a_test(monkeypatch) -> None:
    # a cold cache is compiled by the collection hook (outside every test's timeout), only
    # when a ROS test is selected, and not at all when the cache is warm
    import auv_formation.compile as comp
    from tests import conftest

    calls: list[tuple[str, ...]] = []
    cold: list[str] = ["plant"]
    monkeypatch.setattr(comp, "cold_stages", lambda names: list(cold))
    monkeypatch.setattr(comp, "ensure_compiled", lambda *names: calls.append(names))
    assert {"plant", "follower", "engine", "replay", "kinematics"} <= set(conftest.ROS_STAGES)
    conftest.pytest_collection_finish(SimpleNamespace(items=[_Item(False)]))
    assert calls == []
    conftest.pytest_collection_finish(SimpleNamespace(items=[_Item(False), _Item(True)]))
    assert calls == [conftest.ROS_STAGES]
    cold.clear()
    conftest.pytest_collection_finish(SimpleNamespace(items=[_Item(True)]))
    assert calls == [conftest.ROS_STAGES]
