"""One-shot timers that do not churn the executor.

Creating or destroying an rclpy timer wakes the executor and changes its wait set; a node
that arms a timeout every tick (the agents) paid two extra wake-ups per tick for that. Here
each key keeps one timer, cancelled when idle and re-armed with `reset()`, which wakes
nothing; it is only re-created when the key's delay changes (a parameter was set).
"""
from __future__ import annotations

from typing import Callable, Dict, Tuple


class OneShots:
    """`after(key, seconds, callback)`: call `callback` once, `seconds` from now, on `clock`
    (steady by default: sim time only moves with the world); re-arming a key replaces it."""

    def __init__(self, node, clock=None):
        self._node, self._clock = node, clock
        self._timers: Dict[str, Tuple[float, object]] = {}   # key -> (seconds, Timer)
        self._callbacks: Dict[str, Callable[[], None]] = {}

    def after(self, key: str, seconds: float, callback: Callable[[], None]) -> None:
        self._callbacks[key] = callback
        held = self._timers.get(key)
        if held is not None and held[0] == seconds:
            held[1].reset()
            return
        if held is not None:
            held[1].cancel()
            self._node.destroy_timer(held[1])
        kwargs = {} if self._clock is None else {"clock": self._clock}
        self._timers[key] = (seconds, self._node.create_timer(seconds, lambda: self._fire(key), **kwargs))

    def cancel(self, key: str) -> None:
        if self._callbacks.pop(key, None) is not None:
            self._timers[key][1].cancel()

    def __contains__(self, key: str) -> bool:
        """Armed and not yet fired."""
        return key in self._callbacks

    def _fire(self, key: str) -> None:
        callback = self._callbacks.pop(key, None)
        self._timers[key][1].cancel()
        if callback is not None:
            callback()
