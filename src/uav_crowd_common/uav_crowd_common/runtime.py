"""Run nodes the way every uav-crowd executable does: clean exit (code 0) on SIGINT/SIGTERM."""
from __future__ import annotations

import faulthandler
import os
import signal
import sys
import threading
import time
from typing import Callable, Sequence

import rclpy
from rclpy.exceptions import InvalidParameterValueException, ParameterException
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor

from uav_crowd_common.cli import USER_ERRORS, debug_wanted, report
from uav_crowd_common.executor import LockstepExecutor
from uav_crowd_common.params import NodeParams
from uav_crowd_common.teardown import TEARDOWN_S, TEARDOWN_SIGNAL


def run_nodes(factories: Sequence[Callable[[], "rclpy.node.Node"]], args=None,
              threads: int = 1, executor_per_node: bool = False) -> int:
    """Create the nodes, spin them on one executor until shutdown; return an exit code.

    `threads` > 1: a MultiThreadedExecutor. `executor_per_node`: each node its own executor
    in its own thread (a node's `executor_threads` attribute, if any, sizes its own), so a
    wake-up walks one node's entities instead of every node's (the in-process system).
    A node may end the run itself by calling `rclpy.shutdown()` on its context
    (the world node does so after its last episode).

    `-h`/`--help` (before any --ros-args) prints each node's parameter table, the
    NodeParams its module declares from, and returns 0 before rclpy starts. A user's
    mistake (a bad parameter, params file or input file) is one line and exit code 2;
    `--debug` shows its traceback."""
    argv = list(sys.argv if args is None else args)
    own = argv[:argv.index("--ros-args")] if "--ros-args" in argv else argv
    if "-h" in own[1:] or "--help" in own[1:]:
        print("\n\n".join(t.help_text() for t in _tables_of(factories)))
        return 0
    debug = debug_wanted(own)
    argv = [a for i, a in enumerate(argv) if not (a == "--debug" and i < len(own))]
    prog = os.path.basename(argv[0]) if argv else "node"
    missing = _missing_params_files(argv)
    if missing:   # said before rcl, which would log its parse error and a traceback
        return report(prog, FileNotFoundError(2, "no such parameters file", missing))
    # rclpy's own handlers turn SIGINT and SIGTERM into a context shutdown that wakes the
    # executor from inside its C wait (a Python-level handler would only run after it).
    # `kill -USR1 <pid>` prints every thread's Python stack: where a stuck node is stuck.
    try:
        faulthandler.register(signal.SIGUSR1, file=sys.__stderr__, all_threads=True)
    except (AttributeError, ValueError, OSError):   # no real stderr (embedded, captured)
        pass
    context = rclpy.get_default_context()
    try:
        rclpy.init(args=argv, context=context)
    except RCLError as err:   # bad --ros-args
        if debug:
            raise
        return report(prog, err)
    nodes = []
    code = 0
    starting = True   # a file or a value of the user's fails here; later, only a bad value is theirs
    try:
        for make in factories:
            nodes.append(make())
        starting = False
        if executor_per_node:
            _spin_each(nodes)
        else:
            executor = MultiThreadedExecutor(threads) if threads > 1 else LockstepExecutor()
            for node in nodes:
                executor.add_node(node)
            _spin(executor, nodes)
    except (ExternalShutdownException, KeyboardInterrupt):
        pass
    except (InvalidParameterValueException, ParameterException, *USER_ERRORS) as err:
        theirs = starting or isinstance(err, (ValueError, ParameterException,
                                              InvalidParameterValueException))
        if (debug and theirs) or (not theirs and context.ok()):   # see below: the shutdown
            raise
        if theirs:
            code = report(prog, err)
    except Exception:
        # A signal may shut the context down while a callback is inside an rcl call, which
        # then fails with "context is invalid": that is the shutdown, not a bug.
        if context.ok():
            raise
    finally:
        for node in nodes:
            close = getattr(node, "close", None)
            if close is not None:
                close()
            if getattr(node, "secure", None) is not None:   # uav_crowd_common.secure_node
                node.secure.report()
        failing = sys.exc_info()[1] is not None
        result = 1 if failing else (getattr(nodes[0], "exit_code", code) if nodes and code == 0 else code)
        _tear_down(nodes, prog, result)
    return result


def _tear_down(nodes, prog: str, code: int) -> None:
    """Destroy the nodes and the context. Their work is done and said (close()). rcl's node
    destruction has hung here on a loaded machine (rclpy Node.destroy_node never returned,
    holding the GIL, so no Python-level timer can end it): a kernel alarm with the default
    action ends the process then (status -SIGALRM, which the launcher reads as a teardown
    that hung, not a failure), after faulthandler, which needs no GIL either, has printed
    where it hung."""
    armed = threading.current_thread() is threading.main_thread()
    if armed:
        previous = signal.signal(TEARDOWN_SIGNAL, signal.SIG_DFL)
        faulthandler.dump_traceback_later(TEARDOWN_S - 0.5, file=sys.__stderr__)
        signal.alarm(TEARDOWN_S)
    try:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
    finally:
        if armed:
            signal.alarm(0)
            faulthandler.cancel_dump_traceback_later()
            signal.signal(TEARDOWN_SIGNAL, previous)


def _missing_params_files(argv: list[str]) -> str:
    """The first `--params-file FILE` of `argv` that is not a file ('' if none)."""
    for flag, value in zip(argv, argv[1:]):
        if flag == "--params-file" and not os.path.isfile(value):
            return value
    return ""


def _tables_of(factories) -> list[NodeParams]:
    """The parameter tables the factories' modules declare from (imported there)."""
    tables: list[NodeParams] = []
    for make in factories:
        module = sys.modules.get(getattr(make, "__module__", ""))
        for value in vars(module).values() if module else ():
            if isinstance(value, NodeParams) and value not in tables:
                tables.append(value)
    return tables


def _spin_each(nodes) -> None:
    """Spin every node on an executor of its own, in a thread of its own; the first failure
    (or the shutdown) ends them all."""
    failures: list = []

    def spin(executor) -> None:
        try:
            executor.spin()
        except ExternalShutdownException:
            pass
        except BaseException as err:  # noqa: BLE001 - handed to the main thread
            failures.append(err)
            rclpy.try_shutdown()

    executors = []
    for node in nodes:
        n = int(getattr(node, "executor_threads", 1))
        executors.append(MultiThreadedExecutor(n) if n > 1 else LockstepExecutor())
        executors[-1].add_node(node)
    workers = [threading.Thread(target=spin, args=(ex,), daemon=True) for ex in executors[1:]]
    for w in workers:
        w.start()
    spin(executors[0])
    for w in workers:
        w.join()
    if failures:
        raise failures[0]


def _spin(executor, nodes) -> None:
    """executor.spin(); under cProfile (CPU time) when $UAV_CROWD_PROFILE_DIR names a folder:
    a <first node name>.prof per process for `python -m pstats`, only for the nodes named in
    $UAV_CROWD_PROFILE_NODES (comma-separated) when that is set."""
    folder = os.environ.get("UAV_CROWD_PROFILE_DIR")
    only = [n for n in os.environ.get("UAV_CROWD_PROFILE_NODES", "").split(",") if n]
    if not folder or (only and nodes[0].get_name() not in only):
        return executor.spin()
    import cProfile

    profile = cProfile.Profile(time.process_time)  # CPU time: blocking waits do not count
    try:
        profile.runcall(executor.spin)
    finally:
        os.makedirs(folder, exist_ok=True)
        profile.dump_stats(os.path.join(folder, f"{nodes[0].get_name()}.prof"))
