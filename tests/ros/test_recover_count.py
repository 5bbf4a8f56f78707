"""``count`` on a real recording cut at any message and recovered: the bag agrees with the
acknowledgements over exactly the steps it holds completely.

A recording cut between the two followers' acknowledgements of one step holds that step for
one follower only; if that follower's wrench of the step is in the bag and the other's
acknowledgement is not, comparing over the longer follower's steps counted a wrench whose
acknowledgement was lost ("106 messages in the bag but the acknowledgements announce 105").
The cut points are chosen from the file itself (where each message becomes readable, from
the zstd frames' block headers) and the expected counts come from ``rosbags``.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest
from mcap.data_stream import ReadDataStream
from mcap.reader import SeekingReader
from mcap.records import MessageIndex

from auv_formation.bag import recover
from auv_formation.counting import count_bag
from tests.conftest import paper_config
from tests.ros.helpers import isolated_ros_env
from tests.test_recover_cut import _zstd_blocks

pytestmark = [pytest.mark.ros, pytest.mark.timeout(600)]

DT_NS = 10_000_000


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 400-step composed paper run recorded by the recorder node."""
    from auv_formation.ros.launch import launch

    bag = tmp_path_factory.mktemp("cutcount") / "bag"
    cfg = paper_config("simulation.duration=4.0", "ros.step_timeout=10",
                       "ros.discovery_timeout=30")
    with isolated_ros_env():
        res = launch(cfg, str(bag), composed=True, quiet=True)
    assert res.code == 0, res
    return bag / "bag_0.mcap"


def _file_order(path: Path) -> list[tuple[int, str, int]]:
    """(offset from which it is readable, topic, log time) of every message, in file order."""
    data = path.read_bytes()
    out = []
    with open(path, "rb") as fh:
        summary = SeekingReader(fh).get_summary()
        assert summary is not None
        topic = {cid: ch.topic for cid, ch in summary.channels.items()}
        for c in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
            assert c.compression == "zstd"
            data_at = c.chunk_start_offset + 9 + 8 + 8 + 8 + 4 + 4 + 4 + 8
            rows = []
            for cid, offset in c.message_index_offsets.items():
                fh.seek(offset + 9)
                rows += [(rel, topic[cid], t)
                         for t, rel in MessageIndex.read(ReadDataStream(fh)).records]
            rows.sort()
            ends = _zstd_blocks(data, data_at)
            assert len(ends) == len(rows)  # one block per message record
            out += [(data_at + e, tp, t) for e, (_, tp, t) in zip(ends, rows, strict=True)]
    return out


def _expected(bag: Path) -> tuple[int, dict[str, int]]:
    """(steps the bag holds completely, wrench messages over them per follower), from the
    acknowledgements and wrenches read with rosbags."""
    from rosbags.highlevel import AnyReader

    acks: dict[str, dict[int, int]] = {"auv1": {}, "auv2": {}}
    wrench: dict[str, list[int]] = {"auv1": [], "auv2": []}
    with AnyReader([bag]) as reader:
        for conn, t, raw in reader.messages():
            f = conn.topic.split("/")[1]
            if conn.topic.endswith("/ack"):
                msg = reader.deserialize(raw, conn.msgtype)
                acks[f].setdefault(int(msg.data[0]), int(msg.data[1]))
            elif conn.topic.endswith("/wrench"):
                wrench[f].append(t)
    steps = 0
    while all(steps in a for a in acks.values()):
        steps += 1
    fired = {f: sum(1 for k in range(steps) if a[k]) for f, a in acks.items()}
    for f in wrench:
        assert sum(1 for t in wrench[f] if t < steps * DT_NS) == fired[f]
    return steps, fired


def test_a_recording_cut_at_any_message_counts_without_problems(recording: Path) -> None:
    order = _file_order(recording)
    data = recording.read_bytes()
    # cuts just before a follower's acknowledgement of step s, where the other follower's
    # acknowledgement of s and this follower's wrench of s are already in the file
    ragged = []
    seen: set[tuple[str, int]] = set()
    for k, (_, topic, t) in enumerate(order):
        f = topic.split("/")[1] if topic.count("/") == 2 else ""
        other = {"auv1": "auv2", "auv2": "auv1"}.get(f)
        if topic.endswith("/ack") and (f"/{other}/ack", t) in seen and \
                (f"/{f}/wrench", t) in seen:
            ragged.append(order[k - 1][0])
        seen.add((topic, t))
    assert len(ragged) >= 3, "no cut where one follower's step is incomplete"
    even = [order[i][0] for i in np.linspace(len(order) // 20, len(order) - 2, 12, dtype=int)]
    cuts = sorted(set(ragged[:: max(len(ragged) // 6, 1)] + even))
    for cut in cuts:
        with tempfile.TemporaryDirectory() as tmp:
            src = Path(tmp) / "cut"
            src.mkdir()
            (src / "cut_0.mcap").write_bytes(data[:cut])
            rep = recover(src, Path(tmp) / "out")
            assert rep.total_messages == sum(1 for o, _, _ in order if o <= cut)
            steps, fired = _expected(Path(tmp) / "out")
            report = count_bag(Path(tmp) / "out")
        assert report.problems == [], (cut, report.problems)
        assert report.steps == steps
        assert {f.name: f.bag_count for f in report.followers} == fired
        assert all(f.counts_agree for f in report.followers)


def test_a_recording_with_a_damaged_chunk_counts_up_to_the_gap(recording: Path) -> None:
    """A flipped byte in a middle chunk of a finished recording: recover keeps every other
    chunk (and the end-of-run record); count compares over the steps before the gap and says
    why the run's own counters cannot be compared, without a problem."""
    with open(recording, "rb") as fh:
        summary = SeekingReader(fh).get_summary()
        assert summary is not None
    chunks = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    hit = chunks[len(chunks) // 2]
    data = bytearray(recording.read_bytes())
    data[hit.chunk_start_offset + hit.chunk_length // 2] ^= 0x10
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / "hit"
        src.mkdir()
        (src / "hit_0.mcap").write_bytes(bytes(data))
        rep = recover(src, Path(tmp) / "out")
        assert [d.offset for d in rep.lost_damage] == [hit.chunk_start_offset]
        steps, fired = _expected(Path(tmp) / "out")
        report = count_bag(Path(tmp) / "out")
    assert report.problems == [] and report.steps == steps
    assert 0 < steps < hit.message_end_time // DT_NS + 1
    assert {f.name: f.bag_count for f in report.followers} == fired
    assert any("a damaged chunk" in n for n in report.notes)
