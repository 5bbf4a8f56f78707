"""Who may command a vehicle: the plant's intruder and twin checks as pure functions over
lists of publisher endpoints (plain data, no DDS: testable on their own).

The plant obeys the topics it subscribes to outside run control (every follower's ``/<f>/ack``
and ``/<f>/wrench`` or ``/<f>/u_eq/<channel>``); on each, only the node the graph names may
publish. Run-control topics (``/lockstep/ready``, ``/lockstep/done``, ``/diagnostics``), on
which every node publishes (the recorder too), are not obeyed and never checked. DDS here has no
security plugin: this is a check, not a protection (a node can take the controller's name); see
README "Security".

Two cases:

* an **intruder**: a publisher whose node is not the one allowed (or a bare DDS writer that
  discovery has not named for :data:`UNNAMED_GRACE_S`: our own controller looks unnamed for a
  moment after it starts, a bare writer forever);
* a **twin**: two publishers under one allowed node name, i.e. a second run of the graph in
  the same ROS domain. A twin name alone may be the endpoint of a killed process that
  discovery has not dropped yet; it counts as a second run only with evidence, messages
  stamped outside this run's window of steps within :data:`TWIN_EVIDENCE_S`. Before the first
  step the plant waits up to :data:`TWIN_SETTLE_S` for that evidence instead of starting
  beside a second run.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

__all__ = [
    "START_SETTLE_S",
    "TWIN_EVIDENCE_S",
    "TWIN_SETTLE_S",
    "UNKNOWN_NODE",
    "UNNAMED_GRACE_S",
    "Endpoint",
    "endpoints",
    "intruders",
    "named",
    "note_unnamed",
    "obeyed_topics",
    "twin_names",
    "twin_pending",
    "twins_live",
]

#: the node name rmw reports for an endpoint whose node discovery has not named (yet)
UNKNOWN_NODE = "_NODE_NAME_UNKNOWN_"
#: how long a publisher may stay without a node name before it counts as an intruder (s)
UNNAMED_GRACE_S = 2.0
#: a twin node name counts as a second run while messages stamped outside this run's window
#: of steps came in on that topic within this many seconds
TWIN_EVIDENCE_S = 10.0
#: before its first step the plant waits up to this long (s) for that evidence when it sees a
#: twin name, instead of starting beside a second run
TWIN_SETTLE_S = 3.0
#: the plant's first step comes at least this long (s) after its creation: a composed graph
#: is all matched within its own process in milliseconds, before discovery has shown it the
#: participants of another run in the domain (which announce themselves every 0.1 s to a
#: newcomer at first); starting at once, it stepped on the other run's messages
START_SETTLE_S = 1.0


@dataclass(frozen=True)
class Endpoint:
    """One publisher on a topic: its node's name and namespace as discovery reports them
    (``node`` is :data:`UNKNOWN_NODE` until discovery names it) and its writer's GID (hex)."""

    node: str
    namespace: str
    gid: str

    @property
    def fqn(self) -> str:
        """The fully qualified node name (``/auv1/controller``)."""
        return f"{self.namespace.rstrip('/')}/{self.node}"

    @property
    def unnamed(self) -> bool:
        return self.node == UNKNOWN_NODE


def endpoints(infos: Iterable[Any]) -> list[Endpoint]:
    """:class:`Endpoint` of each of rclpy's ``TopicEndpointInfo`` (``get_publishers_info_by_
    topic``): node name, namespace, the first 12 bytes of the GID in hex."""
    return [Endpoint(i.node_name, i.node_namespace, bytes(i.endpoint_gid).hex()[:24])
            for i in infos]


def named(eps: Iterable[Endpoint]) -> list[str]:
    """The node names of the endpoints discovery has named (one per endpoint, repeats kept)."""
    return [e.fqn for e in eps if not e.unnamed]


def twin_names(eps: Iterable[Endpoint]) -> list[str]:
    """Node names that own more than one publisher on the topic, sorted."""
    names = named(eps)
    return sorted({n for n in names if names.count(n) > 1})


def obeyed_topics(subscribed: Iterable[Any], resolve: Any = str
                  ) -> list[tuple[str, frozenset[str]]]:
    """(topic, nodes allowed to publish on it) of every topic the plant obeys, from the
    graph's :class:`~auv_formation.ros.topics.TopicSpec` list of the plant's subscriptions
    (``Graph.subscribed_by``, which leaves run control out); ``resolve`` maps a topic to the
    name it has after remapping (the node's ``resolve_topic_name``)."""
    return [(resolve(t.name), frozenset(t.publishers)) for t in subscribed]


def note_unnamed(eps: Iterable[Endpoint], topic: str,
                 first_seen: Mapping[tuple[str, str], float], now: float
                 ) -> dict[tuple[str, str], float]:
    """``first_seen`` (``(gid, topic)`` -> when first seen unnamed, s) with the unnamed
    endpoints of ``eps`` on ``topic`` added at ``now`` (those already there keep their time)."""
    out = dict(first_seen)
    for e in eps:
        if e.unnamed:
            out.setdefault((e.gid, topic), now)
    return out


def intruders(eps: Iterable[Endpoint], topic: str, allowed: Iterable[str],
              first_seen: Mapping[tuple[str, str], float], now: float,
              grace: float = UNNAMED_GRACE_S) -> list[str]:
    """Who publishes on ``topic`` without being ``allowed`` to, in endpoint order: the node
    name, or ``an unnamed DDS participant (writer <gid>)`` for an endpoint unnamed for longer
    than ``grace`` (s) since ``first_seen`` (see :func:`note_unnamed`; one not in it is new)."""
    ok = set(allowed)
    out: list[str] = []
    for e in eps:
        if e.unnamed:
            if now - first_seen.get((e.gid, topic), now) < grace:
                continue
            who = f"an unnamed DDS participant (writer {e.gid})"
        else:
            who = e.fqn
        if who not in ok and who not in out:
            out.append(who)
    return out


def twins_live(eps: Iterable[Endpoint], foreign_stamp_at: float | None, now: float,
               evidence: float = TWIN_EVIDENCE_S) -> list[str]:
    """The twin names on a topic that count as a second run: those of :func:`twin_names`,
    provided a message stamped outside this run's window came in on that topic at
    ``foreign_stamp_at`` (s; None: never) less than ``evidence`` s before ``now``; else []."""
    if foreign_stamp_at is None or now - foreign_stamp_at >= evidence:
        return []
    return twin_names(eps)


def twin_pending(eps: Iterable[Endpoint], first_seen: float | None, now: float,
                 settle: float = TWIN_SETTLE_S) -> bool:
    """Before the first step: whether to put off the start because of a twin name on the
    topic, seen first at ``first_seen`` (s; None: now). A live second run sends its stamps
    meanwhile (:func:`twins_live` then stops this one); a dead process's endpoint sends
    nothing, and after ``settle`` s the run starts."""
    if not twin_names(eps):
        return False
    return now - (now if first_seen is None else first_seen) < settle
