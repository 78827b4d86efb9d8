"""A launched process for the tests that start the system: its output collected line by
line, the node pids the launcher prints, and a stop that leaves nothing behind."""
from __future__ import annotations

import os
import re
import signal
import subprocess
import threading
import time

# A launch compared with the runner must lose nothing, however loaded the machine: the
# runner's planner always answers, so the agents wait for a route up to 30 s, and the world
# and the orchestrator wait for a tick's messages longer than that.
TICK_WAIT = ("--param", "all:tick_timeout_s=40.0", "--param", "all:first_tick_timeout_s=60.0")
PATIENT = ("--param", "all:planner_timeout_s=30", *TICK_WAIT)   # a launch with the agents
# what a node says when a launch compared with the runner has not done what the runner does
LAPSES = ("answers lost", "applied without", "flying on the policy alone")


def alive(pid: int) -> bool:
    """Running; a zombie its parent has not reaped yet counts as gone."""
    try:
        os.kill(pid, 0)
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (ProcessLookupError, FileNotFoundError):
        return False


class Launched:
    """A subprocess whose output (stdout + stderr) is collected line by line."""

    def __init__(self, cmd, env=None):
        self.proc = subprocess.Popen(cmd, env=env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True)
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        for line in self.proc.stdout:
            self.lines.append(line.rstrip("\n"))

    def text(self) -> str:
        return "\n".join(self.lines)

    def pids(self) -> dict[str, int]:
        """Node name -> pid, from the launcher's "[launch] started NAME (pid N)" lines."""
        out = {}
        for line in list(self.lines):
            if line.startswith("[launch] started "):
                out[line.split()[2]] = int(line.split("(pid ")[1].split(")")[0])
        return out

    def find(self, pattern) -> list:
        rx = re.compile(pattern)
        return [m for m in (rx.search(line) for line in list(self.lines)) if m]

    def until(self, predicate, timeout_s: float, step_s: float = 0.02) -> bool:
        """Wait up to timeout_s for predicate(); stops early once the output has ended (so not
        for the process's exit, which comes a moment after its output ends: proc.wait)."""
        deadline = time.monotonic() + timeout_s
        while not predicate():
            if not self._reader.is_alive() or time.monotonic() >= deadline:
                return bool(predicate())
            time.sleep(step_s)
        return True

    def stop(self):
        """Stop it and every node it started before the next test uses the domain: a node
        still exiting would otherwise take part in that test's system."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)   # the launcher stops its nodes, then exits
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.proc.kill()   # the launcher's nodes get SIGTERM (PR_SET_PDEATHSIG)
                self.proc.wait(timeout=10)
        deadline = time.monotonic() + 10.0
        for pid in self.pids().values():
            while alive(pid) and time.monotonic() < deadline:
                time.sleep(0.05)
            if alive(pid):
                os.kill(pid, signal.SIGKILL)
        self._reader.join(timeout=5.0)   # its last lines are read before anyone looks at them
