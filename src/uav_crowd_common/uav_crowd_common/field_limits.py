"""The ROS side of the per-field limits (uav_crowd_common.security.limits): one per node.

SecureNode.admit has the guard ask `refusal` after a message's signature and before its
sequence is taken (unsecured: `admit`, any topic message): it has effect only when every field
is within its type's table. A refusal is counted with the guard's other reasons (so it is on /security/refusals and
in the metrics table) and logged, bounded. Cells are checked against the grid of the latest episode whose map
this node admitted (the world: `learn`s its own).
"""
from __future__ import annotations

import collections

from uav_crowd_common import names
from uav_crowd_common.security import limits
from uav_crowd_common.security.guard import PUBLISH
from uav_crowd_common.security.verdicts import SharedVerdicts

_LOGGED_PER_REASON = 20   # warnings per (name, reason) when unsecured (SecureNode bounds its own)
_PASSED = SharedVerdicts()   # one walk per process of a shared message, per grid


class FieldLimits:
    def __init__(self, secure):
        self.secure, self.grid, self.episode = secure, names.MAX_GRID, None
        self._logged = collections.Counter()

    def learn(self, episode: int, size: int) -> None:
        """Episode `episode` is played on a size x size grid."""
        if self.episode is None or episode >= self.episode:
            self.grid, self.episode = int(size), int(episode)

    def refusal(self, name: str, msg, side: str = PUBLISH):
        """The Refusal of msg's first field outside its limits; None when every field is within.
        Unsecured, a service's request goes to its core as it is: the core's own checks answer
        it with their reasons (and count it among the orchestrator's rejected inputs)."""
        if side != PUBLISH and not self.secure.enabled:
            return None
        grid = self.grid_of(msg)
        if _PASSED.holds(name, msg, grid):
            return None
        refusal = limits.check(msg, grid)
        if refusal is None:
            _PASSED.keep(name, msg, grid)
        return refusal

    def admitted(self, name: str, msg) -> None:
        """msg passed every check: a map sets the grid of its episode."""
        if name == names.WORLD_MAP:
            self.learn(msg.episode, msg.size)

    def admit(self, name: str, msg, side: str = PUBLISH) -> bool:
        """True when every field of msg is within its limits; else counted and logged (the
        secured topics ask `refusal` from inside the guard's check instead: SecureNode.admit)."""
        return self.refused(name, msg, side) is None

    def refused(self, name: str, msg, side: str = PUBLISH):
        """admit's decision: None, or the counted and logged Refusal."""
        refusal = self.refusal(name, msg, side)
        if refusal is None:
            self.admitted(name, msg)
            return None
        if self.secure.enabled:
            self.secure.count(name, refusal.reason, refusal.text)
        else:
            self._logged[(name, refusal.reason)] += 1
            if self._logged[(name, refusal.reason)] <= _LOGGED_PER_REASON:
                self.secure.node.get_logger().warning(f"refused ({refusal.reason}): {refusal.text}")
        return refusal

    def grid_of(self, msg) -> int:
        """The grid msg's cells must lie in: its episode's (names.MAX_GRID for an episode whose
        map this node has not seen: a tick may come before its map); the current one for a
        message that names no episode (a route)."""
        episode = getattr(msg, "episode", None)
        return self.grid if episode is None or episode == self.episode else names.MAX_GRID
