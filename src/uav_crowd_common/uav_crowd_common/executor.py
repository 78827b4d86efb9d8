"""The single-threaded executor every uav-crowd process spins on.

rclpy's executors trigger their own guard condition after each callback they run ("work
done": another thread's wait may now add the entity back). With one thread nobody else
waits, yet the next wait wakes at once for that guard alone and rebuilds the whole wait set
(every subscription, timer, service, client and waitable of every node) for nothing: at a
lockstep tick that doubles the wait-set builds of each node, which were the largest share of
an agent's, the world's and the viz's CPU (benchmarks/system_ticks.py). This executor runs
callbacks exactly as SingleThreadedExecutor does, without that trigger. Everything else that
wakes it (a node added, a future done, shutdown, SIGINT) still triggers the guard.
"""
from __future__ import annotations

from rclpy.executors import SingleThreadedExecutor


class _NoTrigger:
    """What a callback's handler is given for the guard it triggers after its work."""

    @staticmethod
    def trigger() -> None:
        return None


_NO_TRIGGER = _NoTrigger()


class LockstepExecutor(SingleThreadedExecutor):
    """SingleThreadedExecutor without the wake-up after every callback (module docstring)."""

    def _make_handler(self, entity, node, take_from_wait_list):
        # rclpy binds self._guard into the handler's task when it is made; only that binding
        # changes. The executor's own wake() still triggers the real guard.
        guard, self._guard = self._guard, _NO_TRIGGER
        try:
            return super()._make_handler(entity, node, take_from_wait_list)
        finally:
            self._guard = guard
