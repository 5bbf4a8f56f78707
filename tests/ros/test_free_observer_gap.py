"""The observer nodes against the stepper they call, driven message by message (real rclpy
nodes in a context of the test's own; no peers, no waiting): the lockstep observer steps dt per
pose, the free-running one integrates a gap of g poses as one step of g dt with the newest
input, and counts what it skipped."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from auv_formation.ros.topics import graph
from auv_formation.scenario import build_scenario
from auv_formation.stepper import ObserverStepper
from msgs_adapters import Ack
from msgs_adapters.ack import ack_to_bytes, ack_writer
from msgs_adapters.odometry import pose_to_bytes, pose_writer
from tests.conftest import paper_config
from tests.ros.helpers import isolated_ros_env

pytestmark = [pytest.mark.ros, pytest.mark.timeout(120)]

U = np.linspace(-0.2, 0.3, 5)


def _ack(k: int, u: np.ndarray) -> bytes:
    z = np.zeros(5)
    return ack_to_bytes(Ack(k, 0, 0, 0, u, z, z, z, z, z), ack_writer())


def _run(clock: str, feed: list[tuple[str, int]]) -> tuple[Any, list[np.ndarray], float]:
    """Feed ``feed`` ((kind, step): pose or ack) to the observer node of ``clock``; return
    the node (destroyed: its counters and stepper remain), the poses fed (pose k is
    ``eta[k]``; ack k carries ``U * (k + 1)``) and dt (s)."""
    import rclpy
    from rclpy.context import Context

    from auv_formation.ros.roles import node_class

    cfg = paper_config(f"ros.clock={clock}", "observer.switch=implicit")
    sc = build_scenario(cfg)
    eta = [np.array(sc.eta0[0]) + 0.01 * k for k in range(10)]
    w = pose_writer("auv1")
    with isolated_ros_env():
        ctx = Context()
        rclpy.init(context=ctx)
        try:
            node = node_class("observer", clock == "wall")(cfg, graph(cfg), "auv1",
                                                           context=ctx)
            try:
                for kind, k in feed:
                    if kind == "pose":
                        node.on_pose(pose_to_bytes(k, cfg.simulation.dt_ns, eta[k], w))
                    else:
                        node.on_ack(_ack(k, U * (k + 1)))
                return node, eta, sc.dt
            finally:
                node.destroy_node()
        finally:
            ctx.try_shutdown()


def _stepper() -> ObserverStepper:
    cfg = paper_config("observer.switch=implicit")
    return ObserverStepper(build_scenario(cfg).rows(0))


def test_the_free_running_observer_integrates_a_gap_as_one_step_of_g_dt() -> None:
    node, eta, dt = _run("wall", [("pose", 0), ("ack", 0), ("ack", 2), ("pose", 3)])
    want = _stepper()
    want.output(eta[0])
    want.advance(U * 3, 3 * dt)  # the newest ack (step 2) carries U * 3
    want.output(eta[3])
    for name in ("x_hat", "v_hat", "d_hat"):
        np.testing.assert_array_equal(getattr(node.obs, name), getattr(want, name), name)
    assert node.step == 4 and node.skipped == 2 and node.stale_inputs == 0


def test_the_lockstep_observer_steps_dt_per_pose() -> None:
    node, eta, dt = _run("sim", [("pose", 0), ("ack", 0), ("pose", 1), ("pose", 2), ("ack", 1)])
    want = _stepper()
    want.output(eta[0])
    for k in (1, 2):
        want.advance(U * k, dt)
        want.output(eta[k])
    for name in ("x_hat", "v_hat", "d_hat"):
        np.testing.assert_array_equal(getattr(node.obs, name), getattr(want, name), name)
    assert node.step == 3
