"""A process's last good verdict per topic, for a message object its agents share.

The K agents of a container take one shared message object (uav_agent.shared), so what each
would decide alike about it (its signature, its fields) is decided once, not K times. A verdict
is reused only for that very object (held here, so its id cannot be reused) under the same key.
A verdict may carry a value (the digest a tagged message's tags are checked over, guard.py).
"""
from __future__ import annotations


class SharedVerdicts:
    def __init__(self):
        self._last: dict = {}   # name -> (message, key, value): one reference, swapped whole (threads)

    def holds(self, name: str, msg, key) -> bool:
        held = self._last.get(name)
        return held is not None and held[0] is msg and held[1] == key

    def keep(self, name: str, msg, key, value=True) -> None:
        self._last[name] = (msg, key, value)

    def kept(self, name: str, msg, key):
        """The value kept for that very object under that key, else None."""
        held = self._last.get(name)
        return held[2] if held is not None and held[0] is msg and held[1] == key else None
