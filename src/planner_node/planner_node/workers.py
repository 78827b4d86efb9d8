"""Route requests planned in worker processes (the node's `workers` parameter).

A fleet leaving the depot asks for N routes at once, and one Python process plans them one
after the other (the GIL: the executor's threads do not plan in parallel), while every agent
waits for its route. Here the node's executor threads hand each request to a pool of worker
processes and wait for its result with the GIL released, so a burst uses every core.
plan_route is pure and seeded by the request, so a worker plans the route the node would.
"""
from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import threading
import time
from concurrent.futures.process import BrokenProcessPool

from planner_node.core.plan import plan_route


ORPHAN_CHECK_S = 0.5   # how often a worker looks whether the node's process is still there


def _ready() -> bool:
    return True


def _exit_with(parent: int) -> None:
    """A worker's initializer: exit once the node's process is gone (killed, crashed). A worker
    holds both ends of its call queue, so it would otherwise wait on it for ever."""
    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(ORPHAN_CHECK_S)
        os._exit(0)
    threading.Thread(target=watch, daemon=True, name="orphan_watch").start()


class PlanWorkers:
    """plan(...) = plan_route(...), in one of `n` worker processes (n = 0: in this one)."""

    def __init__(self, n: int, log=None):
        self.n, self._log = int(n), log
        self._lock = threading.Lock()   # the executor's threads plan concurrently
        self._pool = self._start() if self.n > 0 else None

    def _start(self):
        # spawn, not fork: the node's process holds DDS threads, which a fork would copy mid-flight
        pool = concurrent.futures.ProcessPoolExecutor(self.n, mp_context=multiprocessing.get_context("spawn"),
                                                      initializer=_exit_with, initargs=(os.getpid(),))
        for ready in [pool.submit(_ready) for _ in range(self.n)]:   # their imports now, not at the first route
            ready.result()
        return pool

    def plan(self, *args, **kwargs):
        pool = self._pool
        if pool is None:
            return plan_route(*args, **kwargs)
        try:
            return pool.submit(plan_route, *args, **kwargs).result()
        except BrokenProcessPool:   # a worker died (killed, out of memory): plan here, start anew
            with self._lock:
                if self._pool is pool:
                    if self._log is not None:
                        self._log("a planner worker died: its routes planned in the node, the workers restarted")
                    self._pool = self._start()
            return plan_route(*args, **kwargs)

    def close(self) -> None:
        pool, self._pool = self._pool, None
        if pool is not None:
            # wait: a pool still shutting down at interpreter exit races Python 3.11's own exit
            # hook, which then writes to the pipe its manager thread is closing (EBADF, a
            # traceback after a clean stop). The workers are idle or finish one bounded plan.
            pool.shutdown(wait=True, cancel_futures=True)
