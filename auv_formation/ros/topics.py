"""The node graph as data: every topic, its type, QoS, publisher and subscribers.

Used by the nodes (what to create and how many peers to wait for), by the recorder (what to
record), by the count tool, and to write ``docs/topics.md``. Pure Python: no rclpy import.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from auv_formation.config import ScenarioConfig
from plant_sim.params import DOF_NAMES

__all__ = [
    "CONTROL_TOPICS",
    "NodeSpec",
    "TopicSpec",
    "ack_topic",
    "channel_topic",
    "controller_fqn",
    "disturbance_topic",
    "estimate_topic",
    "graph",
    "input_topics",
    "observer_fqn",
    "path_topic",
    "pose_topic",
    "thrusters_topic",
    "truth_topic",
    "wrench_topic",
]

PLANT, LEADER, RECORDER = "/plant", "/leader", "/recorder"
TICK, CLOCK, REFERENCE = "/lockstep/tick", "/clock", "/leader/reference"
READY, DONE, DIAGNOSTICS = "/lockstep/ready", "/lockstep/done", "/diagnostics"
#: Topics with many publishers that carry run control, not data.
CONTROL_TOPICS: tuple[str, ...] = (READY, DONE, DIAGNOSTICS)
MARKERS, LEADER_PATH = "/formation/markers", "/leader/path"
#: the followers' true poses in one message (viewers), the world -> world_ned link (live)
POSES, WORLD_TF_STATIC = "/formation/poses", "/formation/tf_static"
#: the transform topics of tf2 (tf2_msgs/msg/TFMessage): in the bag always, live only where
#: tf2_msgs is importable (docs/ros.md, "Transforms")
TF, TF_STATIC = "/tf", "/tf_static"
TRANSFORM = "geometry_msgs/msg/TransformStamped"
#: viewer topics (simulated seconds): a path pose every PATH_SAMPLE_S, a path message every
#: PATH_EVERY_S; the markers, poses and transforms every ``ros.viewer_period`` (0.1 s unless
#: set; MARKERS_EVERY_S is that default)
PATH_SAMPLE_S, PATH_EVERY_S, MARKERS_EVERY_S = 0.5, 5.0, 0.1


def every(seconds: float, dt: float) -> int:
    """A period in simulated seconds as a whole number of steps (at least 1)."""
    return max(1, round(seconds / dt))


def observer_fqn(follower: str) -> str:
    return f"/{follower}/observer"


def controller_fqn(follower: str) -> str:
    return f"/{follower}/controller"


def tf_topic(follower: str) -> str:
    """Live ``world_ned -> <f>/base_link_frd`` (``geometry_msgs/TransformStamped``)."""
    return f"/{follower}/tf"


def tf_static_topic(follower: str) -> str:
    """Live ``<f>/base_link_frd -> <f>/base_link`` (``geometry_msgs/TransformStamped``)."""
    return f"/{follower}/tf_static"


def channel_topic(follower: str, channel: int) -> str:
    """Per-channel input topic of a follower (channels transport)."""
    return f"/{follower}/u_eq/{DOF_NAMES[channel]}"


def pose_topic(follower: str) -> str:
    """The measured pose of a follower (``nav_msgs/Odometry``, plant -> observer, controller)."""
    return f"/{follower}/pose"


def truth_topic(follower: str) -> str:
    """The true state of a follower (``nav_msgs/Odometry``, evaluation only)."""
    return f"/{follower}/truth"


def path_topic(follower: str) -> str:
    """The true path of a follower so far (``nav_msgs/Path``, viewers)."""
    return f"/{follower}/path"


def estimate_topic(follower: str) -> str:
    """The observer's estimate (``trajectory_msgs/MultiDOFJointTrajectory``)."""
    return f"/{follower}/estimate"


def disturbance_topic(follower: str) -> str:
    """The observer's lumped disturbance estimate (``geometry_msgs/AccelStamped``)."""
    return f"/{follower}/disturbance"


def wrench_topic(follower: str) -> str:
    """The body wrench a follower's controller sends (``geometry_msgs/WrenchStamped``)."""
    return f"/{follower}/wrench"


def thrusters_topic(follower: str) -> str:
    """The allocated thruster commands (``std_msgs/Float64MultiArray``, N)."""
    return f"/{follower}/thrusters"


def ack_topic(follower: str) -> str:
    """The controller's per-step acknowledgement (``std_msgs/Float64MultiArray``)."""
    return f"/{follower}/ack"


def input_topics(follower: str, transport: str) -> list[str]:
    """The topics on which a follower's controller commands the plant: the wrench topic
    (``transport.mode: wrench``) or the five channel topics (``channels``)."""
    if transport == "wrench":
        return [wrench_topic(follower)]
    return [channel_topic(follower, j) for j in range(5)]


@dataclass(frozen=True)
class TopicSpec:
    """One topic: QoS is ``lockstep`` (RELIABLE, KEEP_ALL, VOLATILE), ``latched``
    (RELIABLE, KEEP_LAST 1000, TRANSIENT_LOCAL), ``viewer`` (RELIABLE, KEEP_LAST 100,
    VOLATILE: a slow reader never holds the writer back) or ``static`` (RELIABLE, KEEP_LAST 1,
    TRANSIENT_LOCAL). ``bag_only``: written by the recorder from the topics it records
    (``/tf``, ``/tf_static``), not subscribed."""

    name: str
    type: str
    qos: str
    publishers: tuple[str, ...]
    subscribers: tuple[str, ...]
    when: str
    frame: str
    units: str
    follower: str | None = None
    bag_only: bool = False


@dataclass(frozen=True)
class NodeSpec:
    """A node of the graph: fully qualified name, role, follower (if any)."""

    fqn: str
    role: str
    follower: str | None = None

    @property
    def namespace(self) -> str:
        return self.fqn.rsplit("/", 1)[0] or "/"

    @property
    def name(self) -> str:
        return self.fqn.rsplit("/", 1)[1]


@dataclass(frozen=True)
class Graph:
    nodes: tuple[NodeSpec, ...]
    topics: tuple[TopicSpec, ...]

    def published_by(self, fqn: str) -> list[TopicSpec]:
        return [t for t in self.topics if fqn in t.publishers and t.name not in CONTROL_TOPICS]

    def subscribed_by(self, fqn: str) -> list[TopicSpec]:
        return [t for t in self.topics if fqn in t.subscribers and t.name not in CONTROL_TOPICS]

    def topic(self, name: str) -> TopicSpec:
        for t in self.topics:
            if t.name == name:
                return t
        raise KeyError(name)


def graph(cfg: ScenarioConfig) -> Graph:
    """Nodes and topics of a scenario's ROS graph."""
    names = [f.name for f in cfg.followers]
    obs = [observer_fqn(n) for n in names]
    ctl = [controller_fqn(n) for n in names]
    nodes = [NodeSpec(PLANT, "plant"), NodeSpec(LEADER, "leader")]
    for n in names:
        nodes += [NodeSpec(observer_fqn(n), "observer", n),
                  NodeSpec(controller_fqn(n), "controller", n)]
    nodes.append(NodeSpec(RECORDER, "recorder"))
    everyone = tuple(x.fqn for x in nodes)
    multidof = "trajectory_msgs/msg/MultiDOFJointTrajectory"
    odom = "nav_msgs/msg/Odometry"
    if cfg.ros.clock == "sim":
        topics = [
            TopicSpec(CLOCK, "rosgraph_msgs/msg/Clock", "lockstep", (PLANT,), (RECORDER,),
                      "every step, first", "-", "s (simulated time)"),
            TopicSpec(TICK, "rosgraph_msgs/msg/Clock", "lockstep", (PLANT,), (LEADER, RECORDER),
                      "every step: asks the leader for the reference of t_k", "-", "s"),
        ]
    else:  # free-running: the leader follows /clock, there is no tick
        topics = [TopicSpec(CLOCK, "rosgraph_msgs/msg/Clock", "lockstep", (PLANT,),
                            (LEADER, RECORDER), "every step, first (wall-clock timer at 1/dt)",
                            "-", "s (simulated time)")]
    topics += [
        TopicSpec(REFERENCE, multidof, "lockstep", (LEADER,), (*ctl, RECORDER),
                  "every step, in answer to the tick", "world_ned",
                  "joint leader/base_link_frd: transform x0 (m; quaternion), velocity x0_dot "
                  "(m/s, rad/s), acceleration x0_ddot (m/s^2, rad/s^2); joint "
                  "leader/attitude_rpy: exact (0, theta0, psi0) (rad)"),
    ]
    enu = cfg.ros.frames == "enu"  # REP-103 pose, truth and wrench (msgs_adapters.frames)
    for n, o, c in zip(names, obs, ctl, strict=True):
        odom_frames = f"world -> {n}/base_link" if enu else f"world_ned -> {n}/base_link_frd"
        topics.append(TopicSpec(pose_topic(n), odom, "lockstep", (PLANT,), (o, c, RECORDER),
                                "every step", odom_frames,
                                "pose eta (m; quaternion, roll 0); twist unmeasured "
                                "(covariance diagonal -1), exact theta, psi in "
                                "twist.covariance[4], [5] (rad)", n))
        if cfg.ros.publish_truth:
            topics.append(TopicSpec(truth_topic(n), odom, "lockstep", (PLANT,), (RECORDER,),
                                    "every step (evaluation only; no controller reads it)",
                                    odom_frames,
                                    "pose eta (m; quaternion), twist: body velocity sigma = "
                                    "(u, v, w; p = 0, q, r) (m/s, rad/s)", n))
        topics.append(TopicSpec(estimate_topic(n), multidof, "lockstep", (o,), (c, RECORDER),
                                "every step, once the pose (and the previous ack) is in",
                                "world_ned",
                                f"joint {n}/base_link_frd: transform x_hat (m; quaternion), "
                                "velocity v_hat (m/s, rad/s), acceleration drift "
                                "v_hat_dot - u_eq (m/s^2, rad/s^2); joint "
                                f"{n}/attitude_rpy: exact (0, theta, psi) of x_hat", n))
        topics.append(TopicSpec(disturbance_topic(n), "geometry_msgs/msg/AccelStamped",
                                "lockstep", (o,), (RECORDER,), "every step, with the estimate",
                                "world_ned", "d_hat, the lumped disturbance estimate "
                                "(m/s^2, rad/s^2): linear x, y, z; angular.y theta, "
                                "angular.z psi", n))
        if cfg.transport.mode == "wrench":
            topics.append(TopicSpec(wrench_topic(n), "geometry_msgs/msg/WrenchStamped",
                                    "lockstep", (c,), (PLANT, RECORDER),
                                    "only at steps where a trigger fired (any channel)",
                                    f"{n}/base_link" if enu else f"{n}/base_link_frd",
                                    "force X, -Y, -Z (N); torque 0, -M, -N (N m) (FLU)" if enu
                                    else "force X, Y, Z (N); torque K = 0, M, N (N m)", n))
        else:
            for j in range(5):
                topics.append(TopicSpec(channel_topic(n, j), "geometry_msgs/msg/AccelStamped",
                                        "lockstep", (c,), (PLANT, RECORDER),
                                        f"only at steps where channel {DOF_NAMES[j]} fired",
                                        "world_ned", "u_eq,j (m/s^2 or rad/s^2) in its slot",
                                        n))
        if cfg.transport.mode == "wrench" and cfg.thrusters.enabled:
            topics.append(TopicSpec(thrusters_topic(n), "std_msgs/msg/Float64MultiArray",
                                    "lockstep", (c,), (RECORDER,),
                                    "with every wrench, after it (thrusters enabled)", "-",
                                    "the allocated thrust of each thruster (N), in the "
                                    "layout's order (layout.dim[0].label names them), for a "
                                    "simulator's thrusters", n))
        topics.append(TopicSpec(ack_topic(n), "std_msgs/msg/Float64MultiArray", "lockstep",
                                (c,), (PLANT, o, RECORDER),
                                "every step, after the wrench (if any)", "-",
                                "step, fired mask, wrench seq, flags, then u_eq, u_bar, e1, "
                                "e2, v_d, varpi (SI)", n))
    viewer = (f"every ros.viewer_period ({cfg.ros.viewer_period:g} s) of simulated time "
              "(viewers only)")
    tf_in_bag = ("bag only (the recorder writes it from the topics above; live as "
                 "tf2_msgs/TFMessage too where tf2_msgs is importable)")
    topics += [
        TopicSpec(MARKERS, "visualization_msgs/msg/MarkerArray", "viewer", (PLANT,),
                  (RECORDER,), viewer, "world_ned", "a hull cube per follower, a sphere at "
                  "the leader's reference point (from the scenario), names, lines leader -> "
                  "followers"),
        TopicSpec(POSES, "geometry_msgs/msg/PoseArray", "viewer", (PLANT,), (RECORDER,),
                  viewer, "world_ned", "the followers' true poses (m; quaternion), in the "
                  "order of the config's followers"),
        TopicSpec(LEADER_PATH, "nav_msgs/msg/Path", "viewer", (LEADER,), (RECORDER,),
                  "once, at step 0 (viewers only)", "world_ned",
                  f"the planned reference path, a pose every {PATH_SAMPLE_S:g} s"),
        TopicSpec(WORLD_TF_STATIC, TRANSFORM, "static", (PLANT,), (RECORDER,),
                  "once, at step 0", "world -> world_ned",
                  "rotation (sqrt(1/2), sqrt(1/2), 0, 0) (x, y, z, w): NED in ENU; no "
                  "translation"),
    ]
    for n in names:
        topics += [
            TopicSpec(path_topic(n), "nav_msgs/msg/Path", "viewer", (PLANT,), (RECORDER,),
                      f"every {PATH_EVERY_S:g} s of simulated time (viewers only)",
                      "world_ned", f"the true path so far, a pose every {PATH_SAMPLE_S:g} s",
                      n),
            TopicSpec(tf_topic(n), TRANSFORM, "viewer", (PLANT,), (RECORDER,), viewer,
                      f"world_ned -> {n}/base_link_frd", "the true pose (m; quaternion)", n),
            TopicSpec(tf_static_topic(n), TRANSFORM, "static", (PLANT,), (RECORDER,),
                      "once, at step 0", f"{n}/base_link_frd -> {n}/base_link",
                      "rotation (1, 0, 0, 0) (x, y, z, w): FLU in FRD; no translation", n),
        ]
    topics += [
        TopicSpec(TF_STATIC, "tf2_msgs/msg/TFMessage", "static", (PLANT,), (), tf_in_bag,
                  "-", f"one message: the transforms of {WORLD_TF_STATIC} and every "
                  "/<f>/tf_static", bag_only=True),
        TopicSpec(TF, "tf2_msgs/msg/TFMessage", "viewer", (PLANT,), (), tf_in_bag, "-",
                  "one message per /<f>/tf message, holding its transform", bag_only=True),
    ]
    topics += [
        TopicSpec(READY, "std_msgs/msg/String", "latched", everyone, (PLANT, RECORDER),
                  "once per node, when all its topics are matched", "-",
                  "JSON {node, run_id, t}: node name, run id, ready time (s since the epoch)"),
        TopicSpec(DONE, "std_msgs/msg/String", "latched", (PLANT,), everyone,
                  "once, when the run ends", "-",
                  "JSON {steps_done, ok, reason, wall_s, run_id, twin, ready_at}"),
        TopicSpec(DIAGNOSTICS, "diagnostic_msgs/msg/DiagnosticArray", "latched", everyone,
                  (PLANT, RECORDER), "on a stall and once at the end (counters); every "
                  "1 s of wall time a status from a second, VOLATILE publisher (RELIABLE, "
                  "KEEP_LAST 10), which the plant and the recorder do not match", "-",
                  "level, message, counts (docs/ros.md, \"Diagnostics\")"),
    ]
    return Graph(nodes=tuple(nodes), topics=tuple(topics))


def topics_markdown(cfg: ScenarioConfig) -> str:
    """``docs/topics.md``: every topic of the graph with type, QoS, endpoints, units."""
    g = graph(cfg)
    qos = {"lockstep": "RELIABLE, KEEP_ALL, VOLATILE",
           "latched": "RELIABLE, KEEP_LAST 1000, TRANSIENT_LOCAL",
           "viewer": "RELIABLE, KEEP_LAST 100, VOLATILE",
           "static": "RELIABLE, KEEP_LAST 1, TRANSIENT_LOCAL"}
    lines = [
        "# Topics of the ROS 2 graph",
        "",
        "Generated from `auv_formation/ros/topics.py` for `config/paper.yaml` (followers "
        "`auv1`, `auv2`, `wrench` transport); `tests/test_docs.py` checks it is current. "
        "Stamps are simulated time: step k is stamped `k * dt` exactly (integer nanoseconds), "
        "and the recorder writes that time as both log and publish time. Frames follow the "
        "marine convention: earth `world_ned` (north-east-down), body `<vehicle>/base_link_frd` "
        "(forward-starboard-down). 5-DOF vectors are ordered `x, y, z, theta, psi` "
        "(`joint_names`).",
        "",
        "With `transport.mode: channels` the `/<f>/wrench` topic is replaced by five topics "
        "`/<f>/u_eq/<channel>` (`geometry_msgs/msg/AccelStamped`, frame `world_ned`, the "
        "channel's held input `u_eq,j` in its natural slot: x, y, z -> `linear.x/y/z`, "
        "theta -> `angular.y`, psi -> `angular.z`), each published only when that channel "
        "fires.",
        "",
        "Viewer topics (`viewer`) keep the last 100 messages per writer: a subscriber that "
        "falls behind loses the oldest instead of holding the lockstep back; the recorder "
        "subscribes RELIABLE and loses none. `/tf` and `/tf_static` (`tf2_msgs/msg/TFMessage`) "
        "are in the bag; live, each transform has its own `geometry_msgs/msg/"
        "TransformStamped` topic (docs/ros.md, \"Transforms\").",
        "",
        "| topic | type | QoS | publisher | subscribers | published | frame | content, units |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for t in g.topics:
        pubs = ", ".join(t.publishers) if len(t.publishers) < 4 else "every node"
        subs = (", ".join(t.subscribers) if len(t.subscribers) < 6 else "every node") or "-"
        lines.append(f"| `{t.name}` | `{t.type}` | {qos[t.qos]} | {pubs} | {subs} | {t.when} "
                     f"| {t.frame} | {t.units} |")
    lines += [
        "",
        "## The acknowledgement `/<f>/ack`",
        "",
        "`std_msgs/msg/Float64MultiArray`; `layout.dim[0].label` names the fields of `data`:",
        "",
        "| index | field | meaning |",
        "|---|---|---|",
        "| 0 | step | k |",
        "| 1 | fired_mask | bit j set when channel j fired at step k |",
        "| 2 | wrench_seq | input messages sent by this controller so far (this step's "
        "included): the plant waits for the message when it grows |",
        "| 3 | flags | 1 = a barrier was crossed at this step |",
        "| 4-8 | u_eq | input applied from t_k on (m/s^2, rad/s^2): the observer integrates it |",
        "| 9-13 | u_bar | nominal law (23) |",
        "| 14-18 | e1 | pose error (18) (m, rad) |",
        "| 19-23 | e2 | velocity error (18) (m/s, rad/s) |",
        "| 24-28 | v_d | virtual law (19) (m/s, rad/s) |",
        "| 29-33 | varpi | trigger candidate (21) (m/s^2, rad/s^2) |",
        "",
        "## Reading the bags",
        "",
        "Bags are rosbag2 directories (`metadata.yaml` version 9 and `<name>_0.mcap`, profile "
        "`ros2`, `ros2msg` schemas, `cdr`). `rosbags` reads the directory and checks the type "
        "hashes; `mcap-ros2-support`, Foxglove and PlotJuggler decode every message. One "
        "known limit: Fast CDR aligns an *empty* `float64[]` to 8 bytes and `rosbags` 0.11 does "
        "not, so `rosbags` refuses to deserialise `/<f>/pose` (its `velocities` are empty on "
        "purpose: velocity is not measured) and `/leader/reference` (empty `effort`); it "
        "counts them correctly and decodes every other topic.",
    ]
    return "\n".join(lines) + "\n"


#: environment variable naming one launched run: ``launch`` of the whole graph sets it for
#: every node it starts (a part of the graph, ``--only``, keeps the caller's value: set the same
#: one on every host); the plant's ``/lockstep/done`` carries it and a node ignores a done
#: message of another run (a second graph in the same ROS domain). Unset: every done counts.
RUN_ID_ENV = "AUV_FORMATION_RUN_ID"


def run_id() -> str:
    """This process's run id (empty when not started by ``launch``)."""
    return os.environ.get(RUN_ID_ENV, "")
