"""A disk that fills up while recording: one line saying so and which bag to recover, no
traceback from the recorder or the launcher, and ``recover`` salvages what reached the disk.

A real full disk: the bag is recorded onto a small tmpfs mounted in a private mount
namespace (``unshare -m`` as root, ``unshare -rm`` in a user namespace otherwise; the test
is skipped where neither is allowed). The salvaged bag is written outside it and checked
with ``rosbags``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import PAPER
from tests.ros.helpers import isolated_ros_env

pytestmark = [pytest.mark.ros, pytest.mark.timeout(900)]

EXE = Path(sys.executable).parent / "auv-formation"

_RUN = """
import subprocess, sys
disk, size, out = sys.argv[1], sys.argv[2], sys.argv[3]
subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", disk], check=True)
launch = subprocess.run(sys.argv[4:], capture_output=True, text=True, timeout=600)
open(out + "/launch.out", "w").write(launch.stdout)
open(out + "/launch.err", "w").write(launch.stderr)
open(out + "/launch.rc", "w").write(str(launch.returncode))
free = subprocess.run(["df", "-k", disk], capture_output=True, text=True).stdout
open(out + "/df", "w").write(free)
rec = subprocess.run([sys.argv[4], "recover", disk + "/bag", "--out", out + "/saved"],
                     capture_output=True, text=True, timeout=600)
open(out + "/recover.out", "w").write(rec.stdout + rec.stderr)
open(out + "/recover.rc", "w").write(str(rec.returncode))
"""


def _unshare() -> list[str] | None:
    """The command prefix for a private mount namespace, or None if this machine has none."""
    if shutil.which("unshare") is None:
        return None
    prefix = ["unshare", "-m"] if os.geteuid() == 0 else ["unshare", "-rm"]
    probe = subprocess.run([*prefix, "sh", "-c", "mount -t tmpfs -o size=64k tmpfs /mnt"],
                           capture_output=True, text=True, timeout=30)
    return prefix if probe.returncode == 0 else None


@pytest.mark.parametrize("composed", [False, True], ids=["processes", "composed"])
def test_a_full_disk_is_one_line_and_the_bag_is_salvaged(tmp_path: Path, composed: bool) -> None:
    prefix = _unshare()
    if prefix is None:
        pytest.skip("no private mount namespace here (unshare -m / -rm): cannot fill a disk")
    disk = tmp_path / "disk"
    disk.mkdir()
    cmd = [str(EXE), "launch", str(PAPER), "--bag", str(disk / "bag"),
           "--set", "simulation.duration=8.0", "--set", "ros.step_timeout=10",
           "--set", "ros.discovery_timeout=30", *(["--composed"] if composed else [])]
    with isolated_ros_env():
        proc = subprocess.run([*prefix, sys.executable, "-c", _RUN, str(disk), "600k",
                               str(tmp_path), *cmd], capture_output=True, text=True,
                              timeout=800, env=dict(os.environ))
    assert proc.returncode == 0, proc.stderr
    err = (tmp_path / "launch.err").read_text()
    assert (tmp_path / "launch.rc").read_text() == "1", err
    assert "Traceback" not in err and "Traceback" not in (tmp_path / "launch.out").read_text()
    # the recorder's log line (relayed by the launcher in processes mode; in composed mode
    # also the launcher's summary of the run), each one line naming the bag to recover
    said = [line for line in err.splitlines() if "the disk is full" in line]
    assert 1 <= len(said) <= 2, err
    assert all(f"salvage it with: auv-formation recover {disk / 'bag'}" in x for x in said)
    assert f"the bag {disk / 'bag'} is unfinished" in err
    rec = (tmp_path / "recover.out").read_text()
    assert (tmp_path / "recover.rc").read_text() == "0", rec
    from rosbags.highlevel import AnyReader

    with AnyReader([tmp_path / "saved"]) as reader:
        kept = sum(c.msgcount for c in reader.connections)
        last = max(t for _, t, _ in reader.messages())
    assert f"recovered {kept} messages" in rec and kept > 1000
    assert last > 1_000_000_000  # more than a second of the run got onto 600 KiB
