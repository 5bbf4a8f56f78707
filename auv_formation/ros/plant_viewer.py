"""The plant's viewer topics: formation markers, each follower's path so far, and the
transforms and poses of :class:`~auv_formation.ros.transforms.ViewerTransforms` (docs/ros.md,
"Transforms"). Viewer QoS: a slow viewer never holds the run back. The same in either timing
policy: published with every step the plant publishes, on the simulated-time grid.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from nav_msgs.msg import Path
from visualization_msgs.msg import MarkerArray

from auv_formation.ros.topics import MARKERS, PATH_EVERY_S, PATH_SAMPLE_S, every, path_topic
from auv_formation.ros.transforms import ViewerTransforms
from msgs_adapters.viz import formation_markers, path_to_msg

__all__ = ["PlantViewer"]


class PlantViewer:
    """The viewer publishers of the plant node ``node`` (a GraphNode: its publishers count
    and the ready check waits for their subscribers).

    Parameters
    ----------
    node
        The plant node the publishers are created on.
    names
        The followers, in the config's order.
    x0
        The leader's reference pose per step, (K + 1, 5) (m, rad).
    dt
        The step (s).
    dt_ns
        The same step in integer nanoseconds (stamps are k * dt_ns).
    viewer_period
        ``ros.viewer_period``: markers, transforms and poses this often (simulated s).
    """

    def __init__(self, node: Any, names: list[str], x0: np.ndarray, dt: float, dt_ns: int,
                 viewer_period: float) -> None:
        self.node, self.names, self.x0, self.dt, self.dt_ns = node, names, x0, dt, dt_ns
        self.marker_pub = node.lockstep_publisher(MarkerArray, MARKERS)
        self.path_pubs = [node.lockstep_publisher(Path, path_topic(n)) for n in names]
        self.transforms = ViewerTransforms(node, names, dt_ns)
        self.marker_every = every(viewer_period, dt)
        self.path_every, self.path_sample = every(PATH_EVERY_S, dt), every(PATH_SAMPLE_S, dt)
        self.trail_steps: list[int] = []
        self.trail: list[np.ndarray] = []

    def publish(self, k: int, eta: np.ndarray) -> None:
        """At step k with the true poses ``eta`` (N, 5): markers, transforms and poses every
        ros.viewer_period (static transforms at step 0), each follower's path every
        PATH_EVERY_S (a pose every PATH_SAMPLE_S)."""
        node = self.node
        if k == 0:
            self.transforms.publish_static(k)
        if k % self.path_sample == 0:
            self.trail_steps.append(k)
            self.trail.append(eta.copy())
        if k % self.marker_every == 0:
            x0 = self.x0[k] if k < len(self.x0) else None
            node.publish(self.marker_pub, formation_markers(
                k, self.dt_ns, self.names, eta, x0, 2 * self.marker_every * self.dt))
            self.transforms.publish_poses(k, eta)
        if k % self.path_every == 0:
            steps, etas = np.asarray(self.trail_steps), np.stack(self.trail)
            for i, pub in enumerate(self.path_pubs):
                node.publish(pub, path_to_msg(k, self.dt_ns, steps, etas[:, i]))
