"""A finished bag with a damaged byte anywhere: ``recover`` keeps every chunk whose CRC holds
and names the damaged one; ``count`` and ``report`` say in one line what is damaged.

The truth comes from the intact file, read with the ``mcap`` library's index (chunk indexes,
per-channel message indexes, metadata indexes), not from the scanner; salvaged bags are read
back with ``rosbags``.
"""

from __future__ import annotations

import struct
import tempfile
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.data_stream import ReadDataStream
from mcap.reader import SeekingReader
from mcap.records import MessageIndex

from auv_formation.bag import BagError, BagWriter, offered_qos_yaml, recover, topic_stats
from auv_formation.bag.scan import ScanState, scan
from auv_formation.cli import main

QOS = offered_qos_yaml("reliable", "volatile", "keep_all", 0)
N = 300
MS = 1_000_000


@dataclass(frozen=True)
class Finished:
    """An intact finished bag: its bytes, each chunk's (offset, length, first and last log
    time, message log times), each metadata record's (name, offset, length)."""

    data: bytes
    payloads: dict[int, bytes]  # log time -> payload
    chunks: list[tuple[int, int, int, int, list[int]]]
    metadata: list[tuple[str, int, int]]
    summary_start: int


def _payload(i: int) -> bytes:
    """A Float64MultiArray in CDR, built byte by byte (rclpy leaves alignment padding
    uninitialised, which would make the file differ from run to run)."""
    values = [float(i), float(i * i % 97)] + [0.5] * (i % 5)
    return (b"\x00\x01\x00\x00" + struct.pack("<IIII", 0, 0, len(values), 0)
            + struct.pack(f"<{len(values)}d", *values))


@cache
def _finished(compression: str) -> Finished:
    with tempfile.TemporaryDirectory() as tmp:
        with BagWriter(Path(tmp) / "run", chunk_size=2048, compression=compression) as bag:
            bag.add_topic("/x", "std_msgs/msg/Float64MultiArray", QOS)
            bag.add_topic("/idle", "std_msgs/msg/String", QOS)
            bag.add_metadata("scenario", {"name": "damage", "config": "x: 1\n" * 20})
            payloads = {}
            for i in range(N):
                payloads[i * MS] = _payload(i)
                bag.write("/x", payloads[i * MS], log_time_ns=i * MS)
                if i == N // 2:
                    bag.add_metadata("halfway", {"step": str(i)})
        data = (Path(tmp) / "run" / "run_0.mcap").read_bytes()
        with open(Path(tmp) / "run" / "run_0.mcap", "rb") as fh:
            summary = SeekingReader(fh).get_summary()
            assert summary is not None
            chunks = []
            for c in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
                times = []
                for off in c.message_index_offsets.values():
                    fh.seek(off + 9)
                    times += [t for t, _ in MessageIndex.read(ReadDataStream(fh)).records]
                chunks.append((c.chunk_start_offset, c.chunk_length, c.message_start_time,
                               c.message_end_time, sorted(times)))
            meta = sorted((m.name, m.offset, m.length) for m in summary.metadata_indexes)
            fh.seek(-8 - 29 + 9, 2)
            start = int.from_bytes(fh.read(8), "little")
    assert len(chunks) >= 8 and sum(len(c[4]) for c in chunks) == N
    return Finished(data, payloads, chunks, meta, start)


def _flipped(f: Finished, pos: int, bit: int = 0) -> bytes:
    d = bytearray(f.data)
    d[pos] ^= 1 << bit
    return bytes(d)


def _kept(bag_dir: Path) -> list[tuple[int, bytes]]:
    from rosbags.highlevel import AnyReader

    with AnyReader([bag_dir]) as reader:
        return [(t, bytes(raw)) for _, t, raw in reader.messages()]


def _salvage(data: bytes, tmp: Path):
    src = tmp / "in"
    src.mkdir()
    (src / "in_0.mcap").write_bytes(data)
    rep = recover(src, tmp / "out")
    assert (src / "in_0.mcap").read_bytes() == data  # --out leaves the input as it was
    return rep, _kept(tmp / "out")


def _hit(f: Finished, pos: int) -> int | None:
    """Index of the chunk record that holds byte ``pos``."""
    for i, (off, length, *_) in enumerate(f.chunks):
        if off <= pos < off + length:
            return i
    return None


def _check(f: Finished, pos: int, bit: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        rep, kept = _salvage(_flipped(f, pos, bit), Path(tmp))
    hit = _hit(f, pos)
    # every message of every other chunk is kept, byte for byte, and nothing else
    need = {t for i, c in enumerate(f.chunks) if i != hit for t in c[4]}
    times = [t for t, _ in kept]
    assert need <= set(times) and len(times) == len(set(times)), (pos, hit)
    assert all(f.payloads.get(t) == p for t, p in kept), pos
    assert times == sorted(times) and rep.total_messages == len(kept)
    if rep.already_complete:
        assert len(kept) == N
    lost = rep.lost_damage
    if len(kept) < N:  # the hit chunk was lost: named with its byte, times and count
        assert hit is not None and [d.offset for d in lost] == [f.chunks[hit][0]], (pos, lost)
        d = lost[0]
        assert d.what == "chunk" and d.start_ns == f.chunks[hit][2]
        assert d.end_ns == f.chunks[hit][3] and d.messages == len(f.chunks[hit][4])


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
@settings(max_examples=80, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(data=st.data())
def test_a_flipped_bit_anywhere_costs_at_most_the_chunk_it_is_in(compression: str,
                                                                  data: st.DataObject) -> None:
    f = _finished(compression)
    pos = data.draw(st.integers(min_value=8, max_value=len(f.data) - 9), label="pos")
    _check(f, pos, data.draw(st.integers(0, 7), label="bit"))


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_flips_in_every_field_of_a_chunk_and_of_the_records_around_it(compression: str) -> None:
    """The issue's cases and their variants: a chunk's data (first, middle, last chunk),
    every byte of its length fields and header, every byte of each metadata record's
    framing and some of its content, the footer and the summary."""
    f = _finished(compression)
    for ci in (0, 1, len(f.chunks) // 2, len(f.chunks) - 1):
        off, length, *_ = f.chunks[ci]
        head = 9 + 8 + 8 + 8 + 4 + 4 + (0 if compression == "none" else len(compression)) + 8
        for k in [*range(0, head), length // 2, length - 1]:
            _check(f, off + k, 3)
    for _, off, length in f.metadata:
        for k in [*range(0, 13), length // 2, length - 1]:
            _check(f, off + k, 5)
    for pos in range(f.summary_start, len(f.data) - 8, 29):
        _check(f, pos, 1)


@pytest.mark.parametrize("compression", ["zstd", "none"])
def test_a_channel_record_flipped_into_a_message_is_damage(compression: str) -> None:
    """Bit 0 of a channel record's opcode (0x04) makes it a message record (0x05) that
    parses, holding the channel's bytes as its payload (hypothesis found it: seed 12, byte
    2387). A writer that chunks puts every message in a chunk, so the scanner names such a
    record as damage instead of salvaging it; the channel is known from the summary."""
    f = _finished(compression)
    tops, pos = [], 8
    while pos < f.chunks[0][0]:
        opcode, length = f.data[pos], int.from_bytes(f.data[pos + 1:pos + 9], "little")
        if opcode == 0x04:
            tops.append(pos)
        pos += 9 + length
    assert len(tops) == 2  # /x and /idle, declared before the first chunk
    for top in tops:
        _check(f, top, 0)
        with tempfile.TemporaryDirectory() as tmp:
            rep, kept = _salvage(_flipped(f, top, 0), Path(tmp))
        assert len(kept) == N and not rep.already_complete
        [d] = rep.damage
        assert d.offset == top and "message record at byte" in d.text()
        assert "outside a chunk, in a file whose writer chunks" in d.text()


def test_the_damaged_chunk_is_named_and_every_other_chunk_kept(tmp_path: Path) -> None:
    f = _finished("zstd")
    ci = len(f.chunks) // 2
    off, length, t0, t1, times = f.chunks[ci]
    rep, kept = _salvage(_flipped(f, off + length // 2), tmp_path)
    assert len(kept) == N - len(times) and not rep.already_complete
    assert rep.chunks_recovered == len(f.chunks) - 1
    [d] = rep.damage
    assert (d.offset, d.start_ns, d.end_ns, d.messages) == (off, t0, t1, len(times))
    assert f"chunk at byte {off}" in d.text() and f"{t0 * 1e-9:.3f} to {t1 * 1e-9:.3f} s" in \
        d.text() and f"{len(times)} messages" in d.text()
    assert rep.metadata_records["scenario"]["name"] == "damage"
    assert rep.metadata_records["halfway"] == {"step": str(N // 2)}


def test_a_damaged_length_field_is_repaired_not_taken_for_a_cut(tmp_path: Path) -> None:
    """A chunk-length field pointing past the end (the issue: 'nothing to recover', 1306 of
    3015 kept) or into the next chunk: the chunk's own compressed stream ends it, its CRC
    proves it, every message is kept and the repair is reported."""
    f = _finished("zstd")
    off = f.chunks[2][0]
    for k in (1, 3, 8):  # the record length: low, middle and high byte
        with tempfile.TemporaryDirectory() as tmp:
            rep, kept = _salvage(_flipped(f, off + k, 6), Path(tmp))
        assert len(kept) == N and rep.lost_damage == []
        assert [(d.offset, d.kept) for d in rep.damage] == [(off, True)]
        assert "length field says" in rep.damage[0].text()


def test_a_damaged_metadata_record_before_any_chunk_loses_no_message(tmp_path: Path) -> None:
    f = _finished("zstd")
    [(_, off, _)] = [m for m in f.metadata if m[0] == "scenario"]
    assert off < f.chunks[0][0]
    rep, kept = _salvage(_flipped(f, off + 9 + 4 + 2, 7), tmp_path)  # inside its name
    assert len(kept) == N and "scenario" not in rep.metadata_records
    assert [d.what for d in rep.damage] == ["metadata record"]


def test_count_and_report_say_what_is_damaged_in_one_line(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = _finished("zstd")
    off, length, t0, t1, times = f.chunks[3]
    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / "bag_0.mcap").write_bytes(_flipped(f, off + length - 20))
    with pytest.raises(BagError, match=f"chunk at byte {off}"):
        topic_stats(bag)
    for argv in (["count", str(bag)], ["count", str(bag), "--json", str(tmp_path / "c.json")],
                 ["report", str(bag), "--out", str(tmp_path / "r")]):
        rc = main(argv)
        err = capsys.readouterr().err
        lines = [x for x in err.splitlines() if x.strip()]
        assert rc == 2 and len(lines) == 1 and "Traceback" not in err, err
        line = lines[0]
        assert f"is damaged: chunk at byte {off} (log time {t0 * 1e-9:.3f} to " \
               f"{t1 * 1e-9:.3f} s, {len(times)} messages)" in line, line
        assert f"{len(f.chunks) - 1} intact chunks ({N - len(times)} messages)" in line
        assert f"auv-formation recover {bag}" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag"]


def test_recover_cli_on_a_damaged_finished_bag(tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    """Not 'already a finished bag; nothing to recover': the damage is reported, in place
    the original is kept as .damaged and the bag then reads back whole."""
    f = _finished("zstd")
    off, length, *_ , times = f.chunks[0]
    bag = tmp_path / "bag"
    bag.mkdir()
    damaged = _flipped(f, off + length // 3)
    (bag / "bag_0.mcap").write_bytes(damaged)
    assert main(["recover", str(bag), "--out", str(tmp_path / "copy")]) == 0
    out = capsys.readouterr().out
    assert "finished bag" not in out and f"recovered {N - len(times)} messages" in out
    assert len(_kept(tmp_path / "copy")) == N - len(times)
    assert (bag / "bag_0.mcap").read_bytes() == damaged
    assert main(["recover", str(bag)]) == 0
    out = capsys.readouterr().out
    assert "nothing to recover" not in out and f"recovered {N - len(times)} messages" in out
    assert f"lost (damaged): chunk at byte {off} of bag_0.mcap" in out
    assert (bag / "bag_0.mcap.damaged").read_bytes() == damaged
    assert len(_kept(bag)) == N - len(times)
    assert sum(s.count for s in topic_stats(bag).values()) == N - len(times)
    assert main(["recover", str(bag)]) == 0  # now intact
    assert "every chunk intact" in capsys.readouterr().out


def test_the_scan_of_an_intact_file_finds_nothing() -> None:
    for compression in ("zstd", "lz4", "none"):
        f = _finished(compression)
        with tempfile.TemporaryDirectory() as tmp:
            p = Path(tmp) / "a.mcap"
            p.write_bytes(f.data)
            state = ScanState()
            for _ in scan(p, state, parse=False):
                pass
        assert state.complete and state.damage == [] and state.messages == N
        assert state.chunks == len(f.chunks) and state.good_until == len(f.data)
