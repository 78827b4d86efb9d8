"""CPU of the graph watch's publisher look in an agent container: each node its own query
(before) or one per process and half watch period (uav_crowd_common.graph_looks).

One process holds K watching nodes (the agents of a container) and, in a second context (a
second participant, as the other containers are), P publishers of /uav/action (the fleet).
Each watching node looks once per WATCH_PERIOD_S as SecureNode's timer does, the looks of a
period spread evenly over it (the agents' timers start at different moments). CPU time of this
process (time.process_time, so other load on the machine moves it little) per second of
watching, less that of the same process not looking (its DDS threads); the query count says
how many publisher lists were built.
Usage: python benchmarks/graph_watch.py [--agents 10] [--publishers 100] [--seconds 3]
At N = 200 in one process the fleet context's own DDS threads (~120 ms CPU/s here) swamp the figure.
Last line: one JSON object.
"""
from __future__ import annotations

import argparse
import json
import os
import time

import stopping

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(101 + os.getpid() % 100))

TOPIC = "/uav/action"


def watch_cpu(k: int, p: int, seconds: float, how: str) -> dict:
    """CPU ms per second of K nodes looking at P publishers once a period each; how: "each"
    (its own query), "shared" (graph_looks) or "none" (no look: the process's DDS threads)."""
    import rclpy
    from uav_crowd_msgs.msg import UavAction

    from uav_crowd_common import graph_looks
    from uav_crowd_common.secure_node import WATCH_PERIOD_S

    fleet, own = rclpy.Context(), rclpy.Context()
    stopping.ros_init(context=fleet)
    stopping.ros_init(context=own)
    try:
        talkers = [rclpy.create_node(f"uav_{i}", context=fleet) for i in range(p)]
        for t in talkers:
            t.create_publisher(UavAction, TOPIC, 10)
        watchers = [rclpy.create_node(f"watch_{i}", context=own) for i in range(k)]
        deadline = time.monotonic() + 60
        while len(watchers[0].get_publishers_info_by_topic(TOPIC)) < p and time.monotonic() < deadline:
            time.sleep(0.1)
        seen = len(watchers[0].get_publishers_info_by_topic(TOPIC))
        queries = {"n": 0}
        real = watchers[0].get_publishers_info_by_topic.__func__

        def counted(self, *a, **kw):
            queries["n"] += 1
            return real(self, *a, **kw)
        for w in watchers:
            w.get_publishers_info_by_topic = counted.__get__(w)
        rounds = max(1, int(seconds / WATCH_PERIOD_S))
        cpu0 = time.process_time()
        for _ in range(rounds):
            for w in watchers:
                t0 = time.monotonic()
                if how == "shared":
                    graph_looks.topic_publishers(w, TOPIC, WATCH_PERIOD_S / 2)
                elif how == "each":
                    [(i.node_name, i.node_namespace) for i in w.get_publishers_info_by_topic(TOPIC)]
                time.sleep(max(0.0, WATCH_PERIOD_S / k - (time.monotonic() - t0)))
        cpu = time.process_time() - cpu0
        return {"cpu_ms_per_s": cpu / (rounds * WATCH_PERIOD_S) * 1e3, "queries_per_s": queries["n"] / rounds,
                "publishers_seen": seen}
    finally:
        fleet.try_shutdown()
        own.try_shutdown()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--agents", default="10", help="watching nodes per process (K)")
    parser.add_argument("--publishers", default="100", help="publishers of /uav/action (N), paired with --agents")
    parser.add_argument("--seconds", type=float, default=3.0)
    args = parser.parse_args()
    stopping.stop_on_signals()
    out = {}
    for k, p in zip((int(x) for x in args.agents.split(",")), (int(x) for x in args.publishers.split(","))):
        idle = watch_cpu(k, p, args.seconds, "none")["cpu_ms_per_s"]   # subtracted from both
        each, one = (watch_cpu(k, p, args.seconds, how) for how in ("each", "shared"))
        for r in (each, one):
            r["cpu_ms_per_s"] = max(0.0, r["cpu_ms_per_s"] - idle)
        ratio = each["cpu_ms_per_s"] / max(one["cpu_ms_per_s"], 1e-9)
        print(f"K={k} nodes, N={p} publishers ({each['publishers_seen']} seen): each node its own look "
              f"{each['cpu_ms_per_s']:.1f} ms CPU/s ({each['queries_per_s']:.0f} queries/s), one per "
              f"process {one['cpu_ms_per_s']:.1f} ms CPU/s ({one['queries_per_s']:.0f} queries/s): {ratio:.1f}x "
              f"(net of {idle:.1f} ms/s with no look)",
              flush=True)
        out[f"k{k}_n{p}"] = {"each_ms_per_s": round(each["cpu_ms_per_s"], 2),
                             "shared_ms_per_s": round(one["cpu_ms_per_s"], 2), "ratio": round(ratio, 2),
                             "no_look_ms_per_s": round(idle, 2)}
    print(json.dumps({"graph_watch_cpu": out}))


if __name__ == "__main__":
    main()
