"""The ROS tests' isolation (tests/ros/helpers.py): under pytest-xdist every worker draws its
domain ids from its own block, consecutive tests never reuse the id just released, and no two
processes of the machine hold one id at once. No node is started here."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from tests.conftest import ROOT
from tests.ros.helpers import DOMAIN_IDS, WorkerDomains, isolated_ros_env


@pytest.mark.parametrize(("worker", "count", "first"), [
    (None, None, 1), ("gw0", "1", 1), ("gw0", "2", 1), ("gw1", "2", 51),
    ("gw2", "4", 51), ("gw3", "4", 76), ("master", None, 1),
])
def test_each_worker_starts_in_its_own_block(worker: str | None, count: str | None,
                                             first: int) -> None:
    assert WorkerDomains(worker, count)() == first


def test_a_worker_goes_on_from_where_it_stopped_and_wraps_inside_the_ids() -> None:
    order = WorkerDomains("gw1", "2")
    ids = [order() for _ in range(2 * len(DOMAIN_IDS))]
    assert ids[:3] == [51, 52, 53]
    assert set(ids) == set(DOMAIN_IDS)  # every id is tried, none outside
    assert ids[len(DOMAIN_IDS):] == ids[:len(DOMAIN_IDS)]


def test_consecutive_environments_get_different_domains() -> None:
    with isolated_ros_env() as a:
        assert os.environ["ROS_DOMAIN_ID"] == str(a)
    with isolated_ros_env() as b:
        assert os.environ["ROS_DOMAIN_ID"] == str(b)
    assert a != b  # the id just released is not handed out again at once


_HOLDER = """
import sys
sys.path.insert(0, sys.argv[1])
from tests.ros.helpers import isolated_ros_env
with isolated_ros_env() as did:
    print(did, flush=True)
    sys.stdin.readline()
"""


def test_two_processes_of_one_worker_never_share_a_domain() -> None:
    # the other process believes it is this worker too, so both try the same ids first
    env = dict(os.environ, PYTEST_XDIST_WORKER=os.environ.get("PYTEST_XDIST_WORKER", "gw0"),
               PYTEST_XDIST_WORKER_COUNT=os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    holders = []
    try:
        for _ in range(3):
            p = subprocess.Popen([sys.executable, "-c", _HOLDER, str(ROOT)], env=env,
                                 stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
            holders.append(p)
        held = [int(p.stdout.readline()) for p in holders]  # each holds its id from here on
        with isolated_ros_env() as mine:
            assert len({*held, mine}) == 4, (held, mine)
    finally:
        for p in holders:
            p.communicate("\n", timeout=30)
