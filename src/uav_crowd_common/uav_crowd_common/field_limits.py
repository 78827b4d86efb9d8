"""The ROS side of the per-field limits (uav_crowd_common.security.limits): one per node.

SecureNode.admit ends with `self.limits.admit(name, msg)`: a message that passed its seal (or
any message, unsecured) has effect only when every field is within its type's table. A refusal
is counted with the guard's other reasons (so it is on /security/refusals and in the metrics
table) and logged, bounded. Cells are checked against the grid of the last map this node
admitted (or, for the world, the map of its episode: `grid`).
"""
from __future__ import annotations

import collections

from uav_crowd_common import names
from uav_crowd_common.security import limits

_LOGGED_PER_REASON = 20   # warnings per (name, reason) when unsecured (SecureNode bounds its own)


class FieldLimits:
    def __init__(self, secure):
        self.secure, self.grid = secure, names.MAX_GRID
        self._logged = collections.Counter()

    def admit(self, name: str, msg) -> bool:
        """True when every field of msg is within its limits; else counted and logged."""
        refusal = limits.check(msg, self.grid)
        if refusal is None:
            if name == names.WORLD_MAP:
                self.grid = int(msg.size)
            return True
        if self.secure.enabled:
            self.secure.count(name, refusal.reason, refusal.text)
        else:
            self._logged[(name, refusal.reason)] += 1
            if self._logged[(name, refusal.reason)] <= _LOGGED_PER_REASON:
                self.secure.node.get_logger().warning(f"refused ({refusal.reason}): {refusal.text}")
        return False
