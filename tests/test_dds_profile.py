"""The nodes' DDS profile (auv_formation/ros/dds_profile.py, docs/ros.md "DDS profile"): ours
unless the user names their own, shipped with the package, and it sets the heartbeat period
the free-running fault test needs (tests/ros/test_freerun_faults.py shows the behaviour)."""

from __future__ import annotations

import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from auv_formation.ros.dds_profile import (
    HEARTBEAT_PERIOD_S,
    PROFILE,
    PROFILE_ENV,
    USER_PROFILE_ENVS,
    use_profile,
)

NS = {"p": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}


def test_ours_is_set_when_the_user_names_none() -> None:
    env: dict[str, str] = {"FASTRTPS_DEFAULT_PROFILES_FILE": "  "}
    assert use_profile(env) == str(PROFILE)
    assert env[PROFILE_ENV] == str(PROFILE)


@pytest.mark.parametrize("name", USER_PROFILE_ENVS)
def test_a_users_profile_is_left_alone(name: str) -> None:
    env = {name: "/home/me/my_dds.xml"}
    assert use_profile(env) == "/home/me/my_dds.xml"
    assert env == {name: "/home/me/my_dds.xml"}


def test_the_profile_is_the_default_writer_profile_with_the_stated_heartbeat() -> None:
    root = ET.parse(PROFILE).getroot()
    writers = root.findall("p:data_writer", NS)
    assert len(writers) == 1 and writers[0].get("is_default_profile") == "true"
    hb = writers[0].find("p:times/p:heartbeatPeriod", NS)
    assert hb is not None
    sec, nsec = int(hb.findtext("p:sec", "", NS)), int(hb.findtext("p:nanosec", "", NS))
    assert sec + nsec * 1e-9 == pytest.approx(HEARTBEAT_PERIOD_S)
    assert HEARTBEAT_PERIOD_S <= 0.1  # a gap repaired within a few 10 ms steps


def test_the_profile_ships_with_the_package() -> None:
    root = Path(__file__).resolve().parents[1]
    doc = tomllib.loads((root / "pyproject.toml").read_text())
    patterns = doc["tool"]["setuptools"]["package-data"]["auv_formation"]
    rel = PROFILE.relative_to(root / "auv_formation")
    assert any(rel.match(p) for p in patterns), (rel, patterns)
