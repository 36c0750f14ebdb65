"""The master: the one process that performs pool updates (removal, mating, decoding the children's
bodies, morphological novelty), one update at a time.

``cluster.update_s`` is the virtual seconds one update keeps the master busy. The update itself (who
leaves the pool, who are the parents) happens when its last robot finishes; its children start
learning when the master has finished it, and an update that fires while the master is still busy
with an earlier one waits for it. With ``update_s = 0`` (the default) updates are instantaneous and
nothing waits, as in the engine before this setting existed. A synchronous run (N = P) pays the
master once per P robots, a fully asynchronous one (N = 1) once per robot: this is the cost that makes
synchrony cheaper in time when updates are expensive.
"""

from __future__ import annotations


class Master:
    """When each pool update's children may start, given ``update_s`` virtual seconds per update."""

    def __init__(self, update_s: float) -> None:
        self.update_s = float(update_s)
        self.free_at = 0.0  # virtual time (s) at which the master has finished its last update

    def children_start(self, now: float) -> float:
        """The virtual time (s) at which the children of an update that fires at ``now`` start learning."""
        if self.update_s == 0.0:
            return now
        start = max(now, self.free_at) + self.update_s
        self.free_at = start
        return start
