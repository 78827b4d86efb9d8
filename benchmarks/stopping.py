"""Every benchmark stops on SIGINT or SIGTERM, and stops what it started.

rclpy.init on the default context installs rclpy's own SIGINT and SIGTERM handlers: they shut
rclpy's contexts down and do not end the process (SIGTERM's default action is not chained), and
rclpy.try_shutdown leaves them installed. So system_ticks.py, once its ping-pong had run, took
a SIGTERM for nothing and went on to launch its next fleet. A benchmark that starts processes
or rclpy therefore
  - calls `stop_on_signals()` first: SIGTERM and SIGHUP raise KeyboardInterrupt in the main
    thread as SIGINT does, so every `finally` (rclpy contexts, temporary folders) runs; a
    second signal while it stops is ignored, so that stopping is not cut short;
  - inits rclpy through `ros_init` (rclpy installs no handlers of its own);
  - starts processes through `popen` / `run`: on the way out (an interrupt, a timeout, the
    end of the benchmark) a child still running gets SIGTERM (a launch then stops its nodes)
    and GRACE_S to end, then whatever still runs of it and of the processes under it gets
    SIGTERM, and SIGKILL a moment later.
"""
from __future__ import annotations

import atexit
import os
import signal
import subprocess
import sys
import time

GRACE_S = 10.0     # a launcher stops its nodes in a few seconds (SIGINT, then SIGTERM)
KILL_AFTER_S = 2.0  # what is left of the tree after its head ended, from SIGTERM to SIGKILL
SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)

_children: list = []
_installed = False


def stop_on_signals() -> None:
    """SIGINT, SIGTERM and SIGHUP raise KeyboardInterrupt; children are stopped at exit."""
    global _installed
    if _installed:
        return
    _installed = True
    for sig in SIGNALS:
        signal.signal(sig, _interrupt)
    atexit.register(stop_all)
    sys.excepthook = _one_line(sys.excepthook)


def _one_line(hook):
    """A stop says so in one line, not with the traceback of wherever the signal came."""
    def excepthook(kind, value, tb):
        if issubclass(kind, KeyboardInterrupt):
            print(f"{os.path.basename(sys.argv[0]) or 'benchmark'}: {value or 'interrupted'}",
                  file=sys.stderr, flush=True)
        else:
            hook(kind, value, tb)
    return excepthook


def _interrupt(signum, _frame):
    for sig in SIGNALS:   # the first signal stops the benchmark; the rest must not cut that short
        signal.signal(sig, signal.SIG_IGN)
    raise KeyboardInterrupt(f"stopped by {signal.Signals(signum).name}")


def ros_init(**kwargs) -> None:
    """rclpy.init without rclpy's signal handlers (they would swallow SIGTERM)."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO, **kwargs)


def popen(cmd, **kwargs) -> subprocess.Popen:
    """subprocess.Popen, stopped (`stop`) when the benchmark ends if it is still running."""
    proc = subprocess.Popen(cmd, **kwargs)
    _children.append(proc)
    return proc


def run(cmd, timeout=None, capture_output: bool = False, check: bool = False,
        **kwargs) -> subprocess.CompletedProcess:
    """subprocess.run, except that an interrupt or the timeout `stop`s the child, where
    subprocess.run SIGKILLs it at once (a launch then cannot stop its nodes)."""
    if capture_output:
        kwargs["stdout"] = kwargs["stderr"] = subprocess.PIPE
    proc = popen(cmd, **kwargs)
    try:
        out, err = proc.communicate(timeout=timeout)
    except BaseException:   # the timeout, or an interrupt
        stop(proc)
        raise
    _children.remove(proc)
    if check and proc.returncode:
        raise subprocess.CalledProcessError(proc.returncode, cmd, out, err)
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err)


def stop(proc: subprocess.Popen, grace_s: float = GRACE_S) -> None:
    """SIGTERM proc and up to grace_s for it to end; then SIGTERM, and SIGKILL after
    KILL_AFTER_S, whatever still runs of it and of the processes that were under it."""
    if proc.poll() is None:
        tree = descendants(proc.pid)   # before it ends: its orphans leave its tree then
        proc.terminate()
        _settle(proc, grace_s)
        left = {**tree, **descendants(proc.pid)}
        if proc.poll() is None:
            left[proc.pid] = _start_time(proc.pid)
        _end(left)
        proc.wait()
    if proc in _children:
        _children.remove(proc)


def stop_all() -> None:
    """Stop every child still running, the last started first."""
    for proc in list(reversed(_children)):
        stop(proc)


def _settle(proc, grace_s: float) -> None:
    try:
        proc.communicate(timeout=grace_s)   # reads its pipes meanwhile, so that it can end
    except subprocess.TimeoutExpired:
        pass
    except (ValueError, OSError):   # its pipes are closed already
        try:
            proc.wait(grace_s)
        except subprocess.TimeoutExpired:
            pass


def _end(procs: dict) -> None:
    """SIGTERM, then SIGKILL after KILL_AFTER_S, each of procs ({pid: start time}) still
    running (a pid whose start time changed is another process now)."""
    def running():
        return [pid for pid, start in procs.items()
                if start is not None and _start_time(pid) == start and not _zombie(pid)]
    _send(running(), signal.SIGTERM)
    deadline = time.monotonic() + KILL_AFTER_S
    while running() and time.monotonic() < deadline:
        time.sleep(0.05)
    _send(running(), signal.SIGKILL)


def _send(pids: list, sig) -> None:
    for pid in pids:
        try:
            os.kill(pid, sig)
        except ProcessLookupError:
            pass


def descendants(pid: int) -> dict:
    """{pid: start time} of every process under pid."""
    stats = proc_stats()
    return {p: stats[p][19] for p in under(pid, stats)}


def proc_stats() -> dict:
    """{pid: the fields of /proc/<pid>/stat after the command name} of every process; field
    n of proc(5) is at index n - 3 (state 0, ppid 1, pgrp 2, utime 11, stime 12, start time 19)."""
    out = {}
    for entry in filter(str.isdigit, os.listdir("/proc")):
        fields = _stat(int(entry))
        if fields is not None:
            out[int(entry)] = fields
    return out


def under(root: int, stats: dict) -> list:
    """The pids below root in stats (proc_stats), children before their children."""
    children: dict = {}
    for pid, fields in stats.items():
        children.setdefault(int(fields[1]), []).append(pid)
    out, todo = [], list(children.get(root, []))
    while todo:
        pid = todo.pop(0)
        out.append(pid)
        todo += children.get(pid, [])
    return out


def _stat(pid: int):
    """proc_stats' fields of one pid, or None once it is gone."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()
    except OSError:
        return None


def _start_time(pid: int):
    stat = _stat(pid)
    return None if stat is None else stat[19]


def _zombie(pid: int) -> bool:
    stat = _stat(pid)
    return stat is None or stat[0] == "Z"
