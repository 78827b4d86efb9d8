"""Run nodes the way every uav-crowd executable does: clean exit (code 0) on SIGINT/SIGTERM."""
from __future__ import annotations

import os
import sys
from typing import Callable, Sequence

import rclpy
from rclpy.exceptions import InvalidParameterValueException, ParameterException
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor, SingleThreadedExecutor


def run_nodes(factories: Sequence[Callable[[], "rclpy.node.Node"]], args=None,
              threads: int = 1) -> int:
    """Create the nodes, spin them on one executor until shutdown; return an exit code.

    A node may end the run itself by calling `rclpy.shutdown()` on its context
    (the world node does so after its last episode)."""
    # rclpy's own handlers turn SIGINT and SIGTERM into a context shutdown that wakes the
    # executor from inside its C wait (a Python-level handler would only run after it).
    context = rclpy.get_default_context()
    rclpy.init(args=args, context=context)
    nodes = []
    code = 0
    try:
        for make in factories:
            nodes.append(make())
        executor = MultiThreadedExecutor(threads) if threads > 1 else SingleThreadedExecutor()
        for node in nodes:
            executor.add_node(node)
        _spin(executor, nodes)
    except (ExternalShutdownException, KeyboardInterrupt):
        pass
    except (InvalidParameterValueException, ParameterException, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        code = 2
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
            node.destroy_node()
        rclpy.try_shutdown()
    return getattr(nodes[0], "exit_code", code) if nodes and code == 0 else code


def _spin(executor, nodes) -> None:
    """executor.spin(); under cProfile (CPU time) when $UAV_CROWD_PROFILE_DIR names a folder:
    a <first node name>.prof per process for `python -m pstats`, only for the nodes named in
    $UAV_CROWD_PROFILE_NODES (comma-separated) when that is set."""
    folder = os.environ.get("UAV_CROWD_PROFILE_DIR")
    only = [n for n in os.environ.get("UAV_CROWD_PROFILE_NODES", "").split(",") if n]
    if not folder or (only and nodes[0].get_name() not in only):
        return executor.spin()
    import cProfile

    import time

    profile = cProfile.Profile(time.process_time)  # CPU time: blocking waits do not count
    try:
        profile.runcall(executor.spin)
    finally:
        os.makedirs(folder, exist_ok=True)
        profile.dump_stats(os.path.join(folder, f"{nodes[0].get_name()}.prof"))
