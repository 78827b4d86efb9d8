"""What reaches the orchestrator node before its episode's map: messages held for that map,
and service requests waiting for it (up to a deadline). No rclpy here but its Future."""
from __future__ import annotations

import collections
import time

from rclpy.task import Future

EARLY_LIMIT = 10_000   # messages held for an episode whose map has not come yet


class Early:
    def __init__(self, wait_s: float):
        self.wait_s = wait_s
        self.held: dict[int, list] = collections.defaultdict(list)      # k -> [(fn, msg)]
        self.waiters: dict[int, list] = collections.defaultdict(list)   # k -> [(Future, deadline)]

    def hold(self, k: int, fn, msg) -> bool:
        """Keep msg for episode k's map; False when the limit is reached (the caller counts)."""
        if sum(map(len, self.held.values())) >= EARLY_LIMIT:
            return False
        self.held[k].append((fn, msg))
        return True

    def wait(self, k: int) -> Future:
        """A future that is True once episode k's map came, False past wait_s or if a later
        episode's map came first."""
        fut = Future()
        self.waiters[k].append((fut, time.monotonic() + self.wait_s))
        return fut

    def opened(self, k: int) -> tuple[list, int]:
        """Episode k's map came: its held messages [(fn, msg)] (to replay in order), and how
        many held for earlier episodes were dropped (stale). The waiters are answered."""
        stale = sum(len(self.held.pop(old)) for old in [e for e in self.held if e < k])
        held = self.held.pop(k, [])
        for fut, _ in self.waiters.pop(k, []):
            fut.set_result(True)
        for old in [e for e in self.waiters if e < k]:
            for fut, _ in self.waiters.pop(old):
                fut.set_result(False)
        return held, stale

    def expire(self, now: float) -> None:
        """Answer False to every request that waited past its deadline."""
        for k in list(self.waiters):
            keep = []
            for fut, deadline in self.waiters[k]:
                if deadline <= now:
                    fut.set_result(False)
                else:
                    keep.append((fut, deadline))
            self.waiters[k] = keep
            if not keep:
                del self.waiters[k]
