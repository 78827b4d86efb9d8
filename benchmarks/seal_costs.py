"""What one seal and one check cost, per message the lockstep exchanges (N UAVs, one process).

Guards of a throwaway keystore (uav_crowd_common.security), each message sealed by its sender
and checked by its receiver after a CDR round trip, as the nodes do (SecureNode.seal/admit
minus rclpy): the world's tick (Ed25519 + one tag per UAV), a UAV's check of it (its tag), the
orchestrator's check of it (Ed25519), the assignments alike, a UAV's action (HMAC) and the
world's check of it. Medians of --repeats timings of --n calls each, in microseconds.
Usage: python benchmarks/seal_costs.py [--uavs 10] [--n 300] [--repeats 5]   (last line JSON)
"""
from __future__ import annotations

import argparse
import json
import pathlib
import statistics
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
for _pkg in ("uav_crowd_common", "uav_crowd_bringup"):
    sys.path.insert(0, str(ROOT / "src" / _pkg))

from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from uav_crowd_msgs.msg import (AssignmentArray, Cell, TaskAssignment, UavAction,  # noqa: E402
                                UavObservation, WorldTick)

from uav_crowd_bringup.keystore_cli import create_system_keystore  # noqa: E402
from uav_crowd_common import names  # noqa: E402
from uav_crowd_common.secure_node import check_seal, seal_with as seal  # noqa: E402
from uav_crowd_common.security.guard import Guard  # noqa: E402
from uav_crowd_common.security.keystore import Keystore  # noqa: E402


def check(guard: Guard, name: str, msg) -> None:
    refusal = check_seal(guard, name, msg)
    if refusal is not None:
        raise SystemExit(f"seal_costs: {name} refused: {refusal.text}")


def timed(fn, n: int, repeats: int) -> float:
    """Median over repeats of the mean microseconds of fn(k), k = 0 .. n-1."""
    runs = []
    for r in range(repeats):
        t0 = time.perf_counter()
        for k in range(n):
            fn(r * n + k)
        runs.append((time.perf_counter() - t0) / n * 1e6)
    return statistics.median(runs)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--uavs", type=int, default=10)
    p.add_argument("--n", type=int, default=300)
    p.add_argument("--repeats", type=int, default=5)
    a = p.parse_args()
    path = tempfile.mkdtemp(prefix="seal_costs_") + "/keystore"
    create_system_keystore(path, a.uavs)
    steps = iter(range(10**9))   # a clock a second apart per call: the rate limit is not timed here
    g = {e: Guard.of(Keystore(path, e), clock=lambda: float(next(steps))) for e in ("world", "orchestrator", "uav_0")}
    tick = WorldTick(episode=0, tick=1, uavs=[UavObservation(uav_id=f"uav_{i}", cell=Cell(x=i % 16, y=3),
                                                             energy=0.7) for i in range(a.uavs)])
    assign = AssignmentArray(episode=0, tick=1, assignments=[
        TaskAssignment(uav_id=f"uav_{i}", task_id=f"task_{i}") for i in range(a.uavs)])
    action = UavAction(episode=0, tick=1, uav_id="uav_0", action=3, flying=True)
    total = a.n * a.repeats
    wire = {name: [deserialize_message(serialize_message(seal(g[by], name, m)), type(m)) for _ in range(2 * total)]
            for name, by, m in ((names.WORLD_TICK, "world", tick), (names.ORCH_ASSIGNMENTS, "orchestrator", assign),
                                (names.UAV_ACTION, "uav_0", action))}
    figures = {
        "world_seals_tick": timed(lambda k: seal(g["world"], names.WORLD_TICK, tick), a.n, a.repeats),
        "uav_checks_tick_by_tag": timed(lambda k: check(g["uav_0"], names.WORLD_TICK, wire[names.WORLD_TICK][k]),
                                        a.n, a.repeats),
        "orchestrator_checks_tick_ed25519": timed(
            lambda k: check(g["orchestrator"], names.WORLD_TICK, wire[names.WORLD_TICK][total + k]), a.n, a.repeats),
        "orchestrator_seals_assignments": timed(lambda k: seal(g["orchestrator"], names.ORCH_ASSIGNMENTS, assign),
                                                a.n, a.repeats),
        "uav_checks_assignments_by_tag": timed(
            lambda k: check(g["uav_0"], names.ORCH_ASSIGNMENTS, wire[names.ORCH_ASSIGNMENTS][k]), a.n, a.repeats),
        "world_checks_assignments_ed25519": timed(
            lambda k: check(g["world"], names.ORCH_ASSIGNMENTS, wire[names.ORCH_ASSIGNMENTS][total + k]), a.n, a.repeats),
        "uav_seals_action_mac": timed(lambda k: seal(g["uav_0"], names.UAV_ACTION, action), a.n, a.repeats),
        "world_checks_action_mac": timed(lambda k: check(g["world"], names.UAV_ACTION, wire[names.UAV_ACTION][k]),
                                         a.n, a.repeats),
    }
    print(f"N = {a.uavs} UAVs, median of {a.repeats} x {a.n} calls, microseconds per call:")
    for k, v in figures.items():
        print(f"  {k:34s} {v:8.1f}")
    print(json.dumps({"uavs": a.uavs, "us": {k: round(v, 1) for k, v in figures.items()}}))


if __name__ == "__main__":
    main()
