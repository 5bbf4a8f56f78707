"""The plant's intruder and twin rules (auv_formation/ros/guard.py) on plain endpoint lists: no
DDS, no nodes. The ROS tests (test_security.py, test_twin_runs.py, test_reliability.py) check
the same rules end to end."""

from __future__ import annotations

from types import SimpleNamespace

from hypothesis import given
from hypothesis import strategies as st

from auv_formation.ros import guard
from auv_formation.ros.guard import UNKNOWN_NODE, Endpoint
from auv_formation.ros.topics import (
    CONTROL_TOPICS,
    PLANT,
    RECORDER,
    ack_topic,
    channel_topic,
    graph,
    wrench_topic,
)
from tests.conftest import paper_config

CTL1 = Endpoint("controller", "/auv1", "a1" * 12)


def obeyed(*overrides: str) -> dict[str, frozenset[str]]:
    return dict(guard.obeyed_topics(graph(paper_config(*overrides)).subscribed_by(PLANT)))


def test_the_plant_obeys_each_followers_ack_and_input_topics_only_from_its_controller() -> None:
    assert obeyed() == {
        ack_topic("auv1"): {"/auv1/controller"}, wrench_topic("auv1"): {"/auv1/controller"},
        ack_topic("auv2"): {"/auv2/controller"}, wrench_topic("auv2"): {"/auv2/controller"}}
    chans = obeyed("transport.mode=channels")
    assert set(chans) == {ack_topic(n) for n in ("auv1", "auv2")} | {
        channel_topic(n, j) for n in ("auv1", "auv2") for j in range(5)}
    assert chans[channel_topic("auv2", 4)] == {"/auv2/controller"}


def test_remapped_names_are_what_is_checked() -> None:
    g = graph(paper_config())
    out = dict(guard.obeyed_topics(g.subscribed_by(PLANT), lambda t: "/sim" + t))
    assert "/sim/auv1/wrench" in out and "/auv1/wrench" not in out


def test_an_intruder_on_a_wrench_topic_is_named() -> None:
    allowed = obeyed()[wrench_topic("auv1")]
    eps = [CTL1, Endpoint("intruder", "/", "b2" * 12)]
    assert guard.intruders(eps, wrench_topic("auv1"), allowed, {}, 0.0) == ["/intruder"]
    # the other follower's controller may not command this one either
    other = Endpoint("controller", "/auv2", "c3" * 12)
    assert guard.intruders([other], wrench_topic("auv1"), allowed, {}, 0.0) == [
        "/auv2/controller"]


def test_our_own_endpoints_are_no_intruders() -> None:
    for topic, allowed in obeyed().items():
        follower = topic.split("/")[1]
        mine = [Endpoint("controller", f"/{follower}", "d4" * 12)]
        assert guard.intruders(mine, topic, allowed, {}, 0.0) == []
        assert guard.twin_names(mine) == []


def test_the_recorder_publishes_only_on_run_control_which_is_not_checked() -> None:
    topics = obeyed()
    assert not set(topics) & set(CONTROL_TOPICS)
    assert all(RECORDER not in allowed for allowed in topics.values())
    g = graph(paper_config())
    # where the recorder publishes (ready, diagnostics) the plant obeys nothing
    recorder_pubs = {t.name for t in g.topics if RECORDER in t.publishers}
    assert recorder_pubs and recorder_pubs <= set(CONTROL_TOPICS)
    # ... and a recorder publishing on a wrench topic would be an intruder like any other
    rec = Endpoint("recorder", "/", "e5" * 12)
    assert guard.intruders([CTL1, rec], wrench_topic("auv1"), topics[wrench_topic("auv1")],
                           {}, 0.0) == [RECORDER]


def test_an_unnamed_writer_is_an_intruder_only_after_the_grace() -> None:
    topic, allowed = wrench_topic("auv1"), obeyed()[wrench_topic("auv1")]
    bare = Endpoint(UNKNOWN_NODE, "/", "f6" * 12)
    seen = guard.note_unnamed([CTL1, bare], topic, {}, 10.0)
    assert seen == {("f6" * 12, topic): 10.0}
    assert guard.note_unnamed([bare], topic, seen, 11.0) == seen  # keeps its first time
    assert guard.intruders([CTL1, bare], topic, allowed, seen, 10.0) == []
    assert guard.intruders([bare], topic, allowed, seen,
                           10.0 + guard.UNNAMED_GRACE_S - 0.01) == []
    who = f"an unnamed DDS participant (writer {'f6' * 12})"
    assert guard.intruders([bare], topic, allowed, seen, 10.0 + guard.UNNAMED_GRACE_S) == [who]
    # not seen before: new now, whatever the clock says
    assert guard.intruders([bare], topic, allowed, {}, 1e6) == []
    assert guard.named([CTL1, bare]) == ["/auv1/controller"]


def test_a_twin_node_counts_as_a_second_run_only_with_live_evidence() -> None:
    twin = Endpoint("controller", "/auv1", "a7" * 12)
    eps = [CTL1, twin]
    assert guard.twin_names(eps) == ["/auv1/controller"]
    # both are allowed names: a twin is no intruder; it is a second run, given evidence
    assert guard.intruders(eps, wrench_topic("auv1"), obeyed()[wrench_topic("auv1")],
                           {}, 0.0) == []
    assert guard.twins_live(eps, None, 100.0) == []  # no foreign stamp: a dead endpoint
    assert guard.twins_live(eps, 95.0, 100.0) == ["/auv1/controller"]
    assert guard.twins_live(eps, 100.0 - guard.TWIN_EVIDENCE_S, 100.0) == []  # too old
    assert guard.twins_live([CTL1], 99.0, 100.0) == []  # evidence but no twin


def test_the_start_waits_for_twin_evidence_for_a_while_only() -> None:
    eps = [CTL1, Endpoint("controller", "/auv1", "a8" * 12)]
    assert guard.twin_pending(eps, 50.0, 50.0)
    assert guard.twin_pending(eps, 50.0, 50.0 + guard.TWIN_SETTLE_S - 0.01)
    assert not guard.twin_pending(eps, 50.0, 50.0 + guard.TWIN_SETTLE_S)
    assert guard.twin_pending(eps, None, 7.0)  # first seen now
    assert not guard.twin_pending([CTL1], 50.0, 50.0)


def test_endpoints_read_rclpy_endpoint_infos() -> None:
    info = SimpleNamespace(node_name="controller", node_namespace="/auv1",
                           endpoint_gid=list(range(16)))
    root = SimpleNamespace(node_name="plant", node_namespace="/", endpoint_gid=[255] * 16)
    eps = guard.endpoints([info, root])
    assert eps == [Endpoint("controller", "/auv1", bytes(range(12)).hex()),
                   Endpoint("plant", "/", "ff" * 12)]
    assert [e.fqn for e in eps] == ["/auv1/controller", "/plant"]


names = st.sampled_from(["/auv1/controller", "/auv2/controller", "/intruder", "/x/y", "/"])


@given(st.lists(st.tuples(names, st.booleans()), max_size=8),
       st.sets(names, max_size=3), st.integers(0, 10**6))
def test_intruders_are_exactly_the_named_publishers_not_allowed(
        pubs: list[tuple[str, bool]], allowed: set[str], now: int) -> None:
    eps = []
    for k, (fqn, unnamed) in enumerate(pubs):
        ns, _, node = fqn.rpartition("/")
        eps.append(Endpoint(UNKNOWN_NODE if unnamed else node, ns or "/", f"{k:024x}"))
    seen = guard.note_unnamed(eps, "/t", {}, now)
    out = guard.intruders(eps, "/t", allowed, seen, now)  # unnamed ones are all new
    expected = [e.fqn for e in eps if not e.unnamed and e.fqn not in allowed]
    assert out == list(dict.fromkeys(expected))
    later = guard.intruders(eps, "/t", allowed, seen, now + guard.UNNAMED_GRACE_S)
    assert len(later) == len(out) + sum(e.unnamed for e in eps)
