"""auv_formation.bag: rosbag2-compatible MCAP writing, reading and salvage.

Recordings are read back with independent readers (``rosbags`` on the bag directory, which
checks the RIHS01 type hash against ``metadata.yaml``; ``mcap_ros2`` on the ``.mcap``), and the
project's reader is checked against a file written by ROS 2 tooling (the talker fixture).
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import pytest
import yaml
from mcap.reader import SeekingReader

from auv_formation.bag import (
    BagError,
    BagWriter,
    decode,
    is_complete,
    iter_messages,
    message_definition,
    offered_qos_yaml,
    read_metadata_records,
    recover,
    topic_stats,
    type_hash,
)
from auv_formation.bag.schema import SEPARATOR, clear_cache

FIXTURE = Path(__file__).resolve().parent / "fixtures" / "rosbag2" / "talker.mcap"
ROOT = Path(__file__).resolve().parents[1]
QOS = offered_qos_yaml("reliable", "volatile", "keep_all", 0)

assert FIXTURE.is_file(), f"the rosbag2 fixture is part of the repository: {FIXTURE}"


def needs_fixture(func):
    return func


def _fixture_schemas() -> dict[str, str]:
    with open(FIXTURE, "rb") as fh:
        summary = SeekingReader(fh).get_summary()
    assert summary is not None
    return {s.name: s.data.decode() for s in summary.schemas.values()}


def _blocks(definition: str) -> list[tuple[str, str]]:
    """Split a ros2msg definition into (MSG header, text stripped of trailing blank lines)."""
    parts = re.split(rf"\n*{SEPARATOR}\n", definition)
    out = [("", parts[0].rstrip("\n"))]
    for part in parts[1:]:
        header, _, body = part.partition("\n")
        out.append((header, body.rstrip("\n")))
    return out


def _declarations(text: str) -> tuple[list[str], list[tuple[str, str]]]:
    """(field lines, constant (name, value) pairs) of one .msg text, comments removed."""
    fields, constants = [], []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        _, _, rest = line.partition(" ")
        if "=" in rest:
            name, _, value = rest.partition("=")
            constants.append((name.strip(), value.strip()))
        else:
            fields.append(" ".join(line.split()))
    return fields, constants


# ----------------------------------------------------------------------------- fixture


def test_import_does_not_load_rclpy() -> None:
    code = "import sys, auv_formation.bag; print('rclpy' in sys.modules)"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=ROOT
    )
    assert out.stdout.strip() == "False", out.stderr


@needs_fixture
def test_fixture_topic_stats_and_decode() -> None:
    stats = topic_stats(FIXTURE)
    assert {t: s.count for t, s in stats.items()} == {
        "/topic": 10,
        "/rosout": 10,
        "/parameter_events": 0,
    }
    assert stats["/topic"].type == "std_msgs/msg/String"
    assert stats["/rosout"].type == "rcl_interfaces/msg/Log"
    assert stats["/parameter_events"].bytes == 0 and stats["/topic"].bytes > 0

    first = next(iter_messages(FIXTURE, topics=["/topic"]))
    msg = decode(first.type_name, first.data)
    assert type(msg).__name__ == "String" and msg.data

    times = [m.log_time_ns for m in iter_messages(FIXTURE)]
    assert len(times) == 20 and times == sorted(times)
    assert read_metadata_records(FIXTURE) == {}


@needs_fixture
def test_schema_matches_fixture() -> None:
    fixture = _fixture_schemas()
    # std_msgs/String has not changed since the fixture was recorded: byte-identical.
    assert message_definition("std_msgs/msg/String") == fixture["std_msgs/msg/String"]

    # rcl_interfaces/Log: same blocks, same fields and constants. Two known differences:
    # the fixture (written by the mcap Go converter, Foxy-era .msg files) has no blank line
    # before the separator and declares the constants as `byte`, Jazzy's file as `uint8`.
    ours = _blocks(message_definition("rcl_interfaces/msg/Log"))
    theirs = _blocks(fixture["rcl_interfaces/msg/Log"])
    assert [h for h, _ in ours] == [h for h, _ in theirs] == ["", "MSG: builtin_interfaces/Time"]
    for (_, a), (_, b) in zip(ours, theirs, strict=True):
        assert _declarations(a) == _declarations(b)
    assert "uint32 line\n\n" + SEPARATOR in message_definition("rcl_interfaces/msg/Log")

    # The fixture repeats dependencies; rosbag2 Jazzy (and we) list each type once.
    headers = [h for h, _ in _blocks(message_definition("rcl_interfaces/msg/ParameterEvent"))]
    assert headers == [
        "",
        "MSG: builtin_interfaces/Time",
        "MSG: rcl_interfaces/Parameter",
        "MSG: rcl_interfaces/ParameterValue",
    ]
    fixture_headers = [h for h, _ in _blocks(fixture["rcl_interfaces/msg/ParameterEvent"])]
    assert sorted(set(fixture_headers)) == sorted(headers)


@needs_fixture
def test_qos_yaml_has_the_fixture_layout() -> None:
    with open(FIXTURE, "rb") as fh:
        summary = SeekingReader(fh).get_summary()
    assert summary is not None
    theirs = next(c for c in summary.channels.values() if c.topic == "/topic")
    theirs_qos = theirs.metadata["offered_qos_profiles"]
    keys = [line.split(":")[0] for line in theirs_qos.splitlines()]
    assert [line.split(":")[0] for line in QOS.splitlines()] == keys
    assert not QOS.endswith("\n")
    profile = yaml.safe_load(QOS)[0]
    assert profile["history"] == "keep_all" and profile["reliability"] == "reliable"
    assert profile["durability"] == "volatile" and profile["liveliness"] == "automatic"
    assert profile["deadline"] == {"sec": 9223372036, "nsec": 854775807}
    assert profile["avoid_ros_namespace_conventions"] is False


# ----------------------------------------------------------------------------- schema


def test_schema_order_and_hashes() -> None:
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    headers = [h for h, _ in _blocks(message_definition("geometry_msgs/msg/WrenchStamped"))]
    assert headers == [
        "",
        "MSG: geometry_msgs/Wrench",
        "MSG: geometry_msgs/Vector3",
        "MSG: std_msgs/Header",
        "MSG: builtin_interfaces/Time",
    ]
    for name in (
        "geometry_msgs/msg/WrenchStamped",
        "sensor_msgs/msg/JointState",
        "nav_msgs/msg/Odometry",
        "diagnostic_msgs/msg/DiagnosticArray",
        "rcl_interfaces/msg/ParameterEvent",
    ):
        digest = type_hash(name)
        assert re.fullmatch(r"RIHS01_[0-9a-f]{64}", digest)
        store = get_typestore(Stores.EMPTY)
        store.register(get_types_from_msg(message_definition(name), name))
        assert store.hash_rihs01(name) == digest, name


def test_schema_resolution_rules(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    msg_dir = tmp_path / "share" / "fake_msgs" / "msg"
    msg_dir.mkdir(parents=True)
    (msg_dir / "Thing.msg").write_text(
        textwrap.dedent(
            """\
            # comment mentioning geometry_msgs/Point should not count
            Header header
            string<=5[] names
            uint8[<=4] small
            float64[] xs
            Other[3] others
            fake_msgs/Other one_more
            builtin_interfaces/Duration timeout
            int32 LIMIT=3
            """
        )
    )
    (msg_dir / "Other.msg").write_text("float32 value\n")
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path))
    clear_cache()
    try:
        text = message_definition("fake_msgs/msg/Thing")
        headers = [h for h, _ in _blocks(text)]
        assert headers == [
            "",
            "MSG: builtin_interfaces/Duration",
            "MSG: std_msgs/Header",
            "MSG: builtin_interfaces/Time",
            "MSG: fake_msgs/Other",
        ]
        assert text.startswith((msg_dir / "Thing.msg").read_text())
    finally:
        monkeypatch.delenv("AMENT_PREFIX_PATH")
        clear_cache()


# ----------------------------------------------------------------------------- round trip


def _make_messages() -> list[tuple[str, str, object, int]]:
    """(topic, type, rclpy message, sim time ns): a few hundred messages of four types."""
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import WrenchStamped
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension

    out: list[tuple[str, str, object, int]] = []
    for k in range(100):
        t_ns = 1_000_000_000 + k * 10_000_000  # 10 ms steps from t = 1 s
        stamp = Time(sec=t_ns // 10**9, nanosec=t_ns % 10**9)
        out.append(("/clock", "rosgraph_msgs/msg/Clock", Clock(clock=stamp), t_ns))
        if k % 2 == 0:
            w = WrenchStamped()
            w.header.stamp, w.header.frame_id = stamp, f"auv{k % 3}/base_link_frd"
            w.wrench.force.x, w.wrench.torque.z = 0.5 * k, -0.25 * k
            out.append(("/auv1/wrench", "geometry_msgs/msg/WrenchStamped", w, t_ns))
        js = JointState()
        js.header.stamp = stamp
        js.name = ["x", "y", "psi"]
        js.position = [float(k), 2.0 * k, -1.0 * k]
        # rosbags rejects rclpy's CDR when the message ends in an empty float64[] (Fast CDR
        # pads it; rosbags checks the exact size), so every array is filled here.
        js.velocity, js.effort = [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]
        out.append(("/auv1/pose", "sensor_msgs/msg/JointState", js, t_ns))
        arr = Float64MultiArray()
        arr.layout.dim = [MultiArrayDimension(label="n", size=4, stride=4)]
        arr.data = [k + 0.125 * i for i in range(4)]
        out.append(("/auv1/estimate", "std_msgs/msg/Float64MultiArray", arr, t_ns + 1))
    return out


def _fields(type_name: str, msg: object) -> tuple:
    """Comparable field values of a message (rclpy, rosbags or mcap_ros2 object)."""
    if type_name.endswith("Clock"):
        return (msg.clock.sec, msg.clock.nanosec)
    if type_name.endswith("WrenchStamped"):
        h = msg.header
        return (h.stamp.sec, h.stamp.nanosec, h.frame_id, msg.wrench.force.x, msg.wrench.torque.z)
    if type_name.endswith("JointState"):
        arrays = (msg.position, msg.velocity, msg.effort)
        return (msg.header.stamp.sec, tuple(msg.name), *(tuple(map(float, a)) for a in arrays))
    dims = tuple((d.label, d.size, d.stride) for d in msg.layout.dim)
    return (dims, tuple(float(v) for v in msg.data))


@pytest.fixture
def written_bag(tmp_path: Path) -> tuple[Path, list[tuple[str, str, object, int]]]:
    from rclpy.serialization import serialize_message

    messages = _make_messages()
    bag_dir = tmp_path / "run"
    with BagWriter(bag_dir, chunk_size=8 * 1024) as bag:
        for topic, typ, _, _ in messages:
            bag.add_topic(topic, typ, QOS)
        bag.add_topic(
            "/never",
            "std_msgs/msg/String",
            offered_qos_yaml("best_effort", "volatile", "keep_last", 1),
        )
        bag.add_metadata("scenario", {"config_yaml": "seed: 3\nfollowers: 4\n", "name": "paper"})
        for topic, _, msg, t_ns in messages:
            bag.write(topic, serialize_message(msg), log_time_ns=t_ns)
        counts, sizes = bag.message_counts, bag.byte_counts
    assert bag.closed
    bag.close()  # idempotent
    assert counts["/clock"] == 100 and counts["/auv1/wrench"] == 50 and counts["/never"] == 0
    assert sum(sizes.values()) == sum(s.bytes for s in topic_stats(bag_dir).values())
    return bag_dir, messages


def test_rosbags_reads_directory(written_bag) -> None:
    from rosbags.highlevel import AnyReader

    bag_dir, messages = written_bag
    expected = {}
    for topic, typ, msg, t_ns in messages:
        expected.setdefault(topic, []).append((t_ns, _fields(typ, msg)))
    got: dict[str, list] = {}
    with AnyReader([bag_dir]) as reader:  # checks RIHS01 hashes of the embedded schemas
        assert reader.message_count == len(messages)
        conns = {c.topic: c for c in reader.connections}
        assert conns["/never"].msgcount == 0
        assert conns["/auv1/wrench"].digest == type_hash("geometry_msgs/msg/WrenchStamped")
        for conn, t_ns, raw in reader.messages():
            got.setdefault(conn.topic, []).append(
                (t_ns, _fields(conn.msgtype, reader.deserialize(raw, conn.msgtype)))
            )
    assert got == expected


def test_mcap_ros2_reads_file(written_bag) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        from mcap_ros2.reader import read_ros2_messages

    bag_dir, messages = written_bag
    mcap_file = bag_dir / "run_0.mcap"
    got = [
        (m.channel.topic, m.log_time_ns, m.publish_time_ns, m.sequence_count,
         _fields(m.schema.name, m.ros_msg))
        for m in read_ros2_messages(mcap_file, log_time_order=False)
    ]  # fmt: skip
    seq: dict[str, int] = {}
    expected = []
    for topic, typ, msg, t_ns in messages:
        seq[topic] = seq.get(topic, 0) + 1
        expected.append((topic, t_ns, t_ns, seq[topic], _fields(typ, msg)))
    assert got == expected

    with open(mcap_file, "rb") as fh:
        reader = SeekingReader(fh)
        header = reader.get_header()
        summary = reader.get_summary()
    assert header.profile == "ros2" and header.library.startswith("auv-formation/")
    assert summary is not None and len(summary.chunk_indexes) > 2
    for channel in summary.channels.values():
        schema = summary.schemas[channel.schema_id]
        assert channel.message_encoding == "cdr" and schema.encoding == "ros2msg"
        assert channel.metadata["topic_type_hash"] == type_hash(schema.name)
        assert schema.data.decode() == message_definition(schema.name)


def test_metadata_yaml_and_records(written_bag) -> None:
    bag_dir, messages = written_bag
    info = yaml.safe_load((bag_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert info["ros_distro"] == "jazzy" and info["custom_data"] is None
    assert info["compression_format"] == "" and info["compression_mode"] == ""
    assert info["message_count"] == len(messages)
    t0, t1 = min(m[3] for m in messages), max(m[3] for m in messages)
    assert info["starting_time"]["nanoseconds_since_epoch"] == t0
    assert info["duration"]["nanoseconds"] == t1 - t0
    assert info["relative_file_paths"] == ["run_0.mcap"]
    assert info["files"] == [
        {
            "path": "run_0.mcap",
            "starting_time": {"nanoseconds_since_epoch": t0},
            "duration": {"nanoseconds": t1 - t0},
            "message_count": len(messages),
        }
    ]
    counts = {
        t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]
    }
    stats = topic_stats(bag_dir)
    assert counts == {t: s.count for t, s in stats.items()}
    assert counts["/auv1/estimate"] == 100 and counts["/never"] == 0
    meta = next(t["topic_metadata"] for t in info["topics_with_message_count"])
    assert meta["serialization_format"] == "cdr"
    assert meta["offered_qos_profiles"] == yaml.safe_load(QOS)
    assert meta["type_description_hash"] == type_hash(meta["type"])

    records = read_metadata_records(bag_dir)
    assert records["scenario"] == {"config_yaml": "seed: 3\nfollowers: 4\n", "name": "paper"}
    inner = yaml.safe_load(records["rosbag2"]["serialized_metadata"])
    assert inner == info

    ours = list(iter_messages(bag_dir, topics=["/auv1/wrench"]))
    assert [m.log_time_ns for m in ours] == [m[3] for m in messages if m[0] == "/auv1/wrench"]
    assert decode(ours[3].type_name, ours[3].data).wrench.force.x == 0.5 * 6


def test_writer_rules(tmp_path: Path) -> None:
    """Topic and time rules of the writer, and every message of a long write is in the bag
    (its speed is measured by ``auv-formation bench``, not asserted here)."""
    bag = BagWriter(tmp_path / "b")
    bag.add_topic("/a", "std_msgs/msg/String", QOS)
    assert bag.add_topic("/a", "std_msgs/String", QOS) == bag.topics["/a"].channel_id
    with pytest.raises(ValueError, match="already has type"):
        bag.add_topic("/a", "std_msgs/msg/Float64", QOS)
    with pytest.raises(KeyError):
        bag.write("/nope", b"", 0)
    with pytest.raises(ValueError):
        bag.write("/a", b"\x00\x01\x00\x00\x01\x00\x00\x00\x00", -1)
    payload = b"\x00\x01\x00\x00\x06\x00\x00\x00hello\x00\x00\x00"
    n = 20_000
    for i in range(n):
        bag.write("/a", payload, i)
    bag.close()
    with pytest.raises(ValueError, match="closed"):
        bag.write("/a", payload, 0)
    assert topic_stats(tmp_path / "b")["/a"].count == n
    with pytest.raises(FileExistsError):
        BagWriter(tmp_path / "b")


# ----------------------------------------------------------------------------- recovery

_KILLED_WRITER = """
import os, signal, sys
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64MultiArray
from auv_formation.bag import BagWriter, offered_qos_yaml

bag = BagWriter(sys.argv[1], chunk_size=4096)
qos = offered_qos_yaml("reliable", "volatile", "keep_all", 0)
bag.add_topic("/x", "std_msgs/msg/Float64MultiArray", qos)
bag.add_topic("/idle", "std_msgs/msg/String", qos)
bag.add_metadata("scenario", {"name": "killed"})
n = int(sys.argv[2])
size, on_disk, chunks = os.path.getsize(bag.path), 0, 0
for i in range(n):
    msg = Float64MultiArray()
    msg.data = [float(i)] * 8
    bag.write("/x", serialize_message(msg), log_time_ns=i * 1_000_000)
    if i == n // 2:
        bag.flush()
    if os.path.getsize(bag.path) != size:
        size, on_disk, chunks = os.path.getsize(bag.path), i + 1, chunks + 1
print(on_disk, chunks, n, flush=True)
os.kill(os.getpid(), signal.SIGKILL)
"""


def test_recover_killed_writer(tmp_path: Path) -> None:
    from rosbags.highlevel import AnyReader

    bag_dir = tmp_path / "killed"
    proc = subprocess.run(
        [sys.executable, "-c", _KILLED_WRITER, str(bag_dir), "500"],
        capture_output=True, text=True, timeout=60, env=dict(os.environ), cwd=ROOT,
    )  # fmt: skip
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    on_disk, chunks, total = map(int, proc.stdout.split())
    assert chunks >= 2 and total // 2 + 1 <= on_disk < total  # flushed at message n/2

    mcap_file = bag_dir / "killed_0.mcap"
    assert not (bag_dir / "metadata.yaml").exists()
    assert not is_complete(mcap_file)
    with open(mcap_file, "rb") as fh, pytest.raises(Exception):  # noqa: B017 - any refusal
        SeekingReader(fh).get_summary()
    with pytest.raises(BagError):
        topic_stats(bag_dir)

    damaged_size = mcap_file.stat().st_size
    report = recover(bag_dir)
    assert not report.already_complete and report.stop_reason
    assert report.messages_per_topic == {"/x": on_disk, "/idle": 0}
    assert report.total_messages == on_disk and report.chunks_recovered == chunks
    assert report.damaged_backups == [bag_dir / "killed_0.mcap.damaged"]
    assert (bag_dir / "killed_0.mcap.damaged").stat().st_size == damaged_size
    assert is_complete(mcap_file) and sorted(p.name for p in bag_dir.iterdir()) == [
        "killed_0.mcap",
        "killed_0.mcap.damaged",
        "metadata.yaml",
    ]
    with AnyReader([bag_dir]) as reader:
        assert reader.message_count == on_disk
        values = [
            reader.deserialize(raw, conn.msgtype).data[0]
            for conn, _, raw in reader.messages()
        ]  # fmt: skip
    assert values == [float(i) for i in range(on_disk)]
    assert read_metadata_records(bag_dir)["scenario"] == {"name": "killed"}

    again = recover(bag_dir)  # now complete: nothing to do
    assert again.already_complete and again.total_messages == on_disk
    assert again.damaged_backups == [] and not again.stop_reason


def test_recover_truncated_chunk_into_out_dir(written_bag, tmp_path: Path) -> None:
    from rosbags.highlevel import AnyReader

    bag_dir, messages = written_bag
    source = bag_dir / "run_0.mcap"
    with open(source, "rb") as fh:
        summary = SeekingReader(fh).get_summary()
    assert summary is not None
    chunks = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    cut = chunks[-2]  # cut in the middle of the next-to-last chunk
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(source.read_bytes()[: cut.chunk_start_offset + cut.chunk_length // 2])
    before = [c for c in chunks if c.chunk_start_offset < cut.chunk_start_offset]
    per_chunk = _messages_per_chunk(source)
    kept_expected = sum(per_chunk[c.chunk_start_offset] for c in before)

    report = recover(damaged, out_dir=tmp_path / "salvaged")
    assert not report.already_complete
    assert report.chunks_recovered == len(before)
    # the whole chunks before the cut, and the records of the cut chunk complete before it
    # (each record ends a compressed block: about half of that chunk here)
    from_cut = report.messages_from_cut_chunks
    assert report.total_messages == kept_expected + from_cut < len(messages)
    assert 0 < from_cut < per_chunk[cut.chunk_start_offset]
    assert report.bytes_discarded > 0 and "truncated" in report.stop_reason
    assert damaged.exists() and report.damaged_backups == []
    with AnyReader([tmp_path / "salvaged"]) as reader:
        assert reader.message_count == kept_expected + from_cut
        assert {c.topic for c in reader.connections} >= {"/clock", "/auv1/wrench", "/never"}
    assert read_metadata_records(tmp_path / "salvaged")["scenario"]["name"] == "paper"


def _messages_per_chunk(path: Path) -> dict[int, int]:
    with open(path, "rb") as fh:
        summary = SeekingReader(fh).get_summary()
    assert summary is not None
    return {
        c.chunk_start_offset: sum(
            len(idx)
            for idx in _message_index_records(path, c.message_index_offsets.values())
        )
        for c in summary.chunk_indexes
    }  # fmt: skip


def _message_index_records(path: Path, offsets) -> list[list]:
    from mcap.data_stream import ReadDataStream
    from mcap.records import MessageIndex

    out = []
    with open(path, "rb") as fh:
        for offset in offsets:
            fh.seek(offset + 9)
            out.append(MessageIndex.read(ReadDataStream(fh)).records)
    return out


def test_recover_complete_file_adds_metadata(written_bag, tmp_path: Path) -> None:
    bag_dir, messages = written_bag
    lone = tmp_path / "lone"
    lone.mkdir()
    shutil.copy(bag_dir / "run_0.mcap", lone / "lone_0.mcap")
    report = recover(lone)
    assert report.already_complete and report.total_messages == len(messages)
    assert report.messages_per_topic["/never"] == 0
    assert (lone / "metadata.yaml").is_file() and not list(lone.glob("*.damaged"))
    from rosbags.highlevel import AnyReader

    with AnyReader([lone]) as reader:
        assert reader.message_count == len(messages)


def test_the_payload_scan_frames_records_as_chunk_records_does() -> None:
    """The report's bag read walks each chunk's records itself (one unpack per record, for
    speed): it must count, keep and refuse exactly as the general framing walk does."""
    import struct

    from auv_formation.bag.chunks import chunk_records
    from auv_formation.bag.payloads import _scan_chunk

    def record(opcode: int, body: bytes) -> bytes:
        return struct.pack("<BQ", opcode, len(body)) + body

    def message(cid: int, payload: bytes) -> bytes:
        return record(0x05, struct.pack("<HIQQ", cid, 0, 1, 1) + payload)

    data = (message(1, b"abc") + record(0x07, b"x") + message(2, b"") + message(1, b"zz")
            + record(0x06, b""))
    counts, sizes, keep = {1: 0, 2: 0}, {1: 0, 2: 0}, {1: []}
    _scan_chunk(data, counts, sizes, keep)
    walked = [(o, a, b) for o, a, b in chunk_records(data) if o == 0x05]
    assert counts == {1: 2, 2: 1} and sum(counts.values()) == len(walked)
    assert sizes == {1: 5, 2: 0} and keep == {1: [b"abc", b"zz"]}
    for cut in (data[:-3], data + b"\x05\x00"):  # overrun / header cut: the same refusal
        with pytest.raises(ValueError) as walk_err:
            list(chunk_records(cut))
        with pytest.raises(ValueError) as scan_err:
            _scan_chunk(cut, {1: 0, 2: 0}, {1: 0, 2: 0}, {})
        assert str(scan_err.value) == str(walk_err.value)
    with pytest.raises(KeyError):  # a channel the summary does not know
        _scan_chunk(message(9, b""), {1: 0}, {1: 0}, {})
