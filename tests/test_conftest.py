"""What tests/conftest.py promises every test: no property test depends on how fast the
machine is (no hypothesis deadline), whatever its own ``@settings`` say about examples."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st


def test_property_tests_have_no_wall_clock_deadline() -> None:
    assert settings().deadline is None
    assert settings(max_examples=7).deadline is None  # a test's own settings keep it


@given(st.integers())
def test_a_property_test_runs_under_the_suite_profile(_x: int) -> None:
    assert settings.default is not None and settings.default.deadline is None
