"""Heartbeat deadlines: who has dropped out (pure, time-driven; no ROS).

The facade feeds it application heartbeats (`on_heartbeat`) and clock ticks
(`check_deadlines`). A UAV unheard for
longer than `deadline` is dropped once (reported once); a later heartbeat brings it back
(`on_heartbeat` returns True). What a drop means for tasks, reliability and payment is
the Orchestrator's job; this module only keeps time.
"""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class DropoutParams:
    deadline: float = 3.0             # clock units (steps) without a heartbeat before a drop
    max_reassignments: int = 1        # re-dispatches per task; a further drop fails the task
    penalize_idle_dropout: bool = False  # Eq. (3) penalty also for UAVs holding no task

    def __post_init__(self):
        if not (math.isfinite(self.deadline) and self.deadline > 0):
            raise ValueError(f"deadline must be finite and > 0, got {self.deadline!r}")
        if self.max_reassignments < 0:
            raise ValueError("max_reassignments must be >= 0")


class DropoutMonitor:
    def __init__(self, deadline: float):
        if not (math.isfinite(deadline) and deadline > 0):
            raise ValueError(f"deadline must be finite and > 0, got {deadline!r}")
        self.deadline = float(deadline)
        self.last_heard: dict[str, float] = {}
        self.dropped: set[str] = set()

    def watch(self, uav_id: str, now: float) -> None:
        """Start the clock for a newly registered UAV (restart it for one registering again:
        a dropout of an earlier episode is forgotten)."""
        self.last_heard[uav_id] = now
        self.dropped.discard(uav_id)

    def on_heartbeat(self, uav_id: str, now: float) -> bool:
        """Record a heartbeat; True when this brings a dropped UAV back."""
        if uav_id not in self.last_heard:
            raise KeyError(uav_id)
        self.last_heard[uav_id] = max(self.last_heard[uav_id], now)
        if uav_id in self.dropped:
            self.dropped.discard(uav_id)
            return True
        return False

    def check_deadlines(self, now: float) -> list[str]:
        """UAVs newly dropped at `now` (unheard for more than `deadline`), sorted by id."""
        out = sorted(u for u, t in self.last_heard.items()
                     if u not in self.dropped and now - t > self.deadline)
        self.dropped.update(out)
        return out

    def is_dropped(self, uav_id: str) -> bool:
        return uav_id in self.dropped
