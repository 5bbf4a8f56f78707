"""What every free-running node (``ros.clock: wall``) does differently from a lockstep one,
before its role's own policy: it awaits nothing step by step, so a refused message is never
stood in for, and a follower or the leader starts with one peer per endpoint after a grace
(a real vehicle has no recorder). Mixed in before the role's base class (``class FreeLeader(
FreeRunning, LeaderNode)``); the lockstep classes keep :class:`~auv_formation.ros.base.GraphNode`'s
defaults.
"""

from __future__ import annotations

__all__ = ["FREE_GRACE_S", "FreeRunning"]

#: free-running: after this long (s) a follower or leader is ready with one peer per endpoint
#: instead of every peer the graph names
FREE_GRACE_S = 3.0


class FreeRunning:
    """The free-running half of a node's timing policy (a mixin for GraphNode subclasses)."""

    #: nothing is awaited step by step: no refused message is stood in for
    HOLDS_REFUSED = False
    #: whether the start-up grace applies (the plant waits for every peer the graph names)
    RELAX_PEERS = True

    def peers_relaxed(self, age_s: float) -> bool:
        """One peer per endpoint is enough once this node is ``age_s`` > FREE_GRACE_S old."""
        return self.RELAX_PEERS and age_s > FREE_GRACE_S
