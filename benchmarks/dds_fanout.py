"""The DDS fan-out/fan-in round trip: one rclpy node publishes a message, N rclpy echo
processes each answer it, the round trip ends when all N answers are in.

A lockstep tick is two of these (WorldTick -> N statuses to the orchestrator, assignments ->
N actions to the world) plus the work between them, so this, not the 1-to-1 ping-pong, is
the middleware's floor for a tick with N agents. Used by benchmarks/system_ticks.py.
Usage: python benchmarks/dds_fanout.py [--n 10] [--trips 300]
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

import stopping

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(101 + os.getpid() % 100))

DOWN, UP = "/bench/fan_down", "/bench/fan_up"


def _qos():
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=100, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


def echo_main(index: int) -> None:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import Int64

    rclpy.init()   # its handlers: SIGTERM from the hub shuts it down, and spin returns
    node = rclpy.create_node(f"bench_echo_{index}")
    pub = node.create_publisher(Int64, UP, _qos())
    node.create_subscription(Int64, DOWN, pub.publish, _qos())
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        executor.spin()
    except Exception:  # noqa: BLE001 - shutdown by SIGTERM/SIGINT
        pass
    finally:
        rclpy.try_shutdown()


def fanout_rtt(n: int, trips: int, start_timeout_s: float = 60.0) -> dict:
    """p50/p99 (ms) of `trips` fan-out/fan-in round trips to `n` echo processes."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import Int64

    children = [stopping.popen([sys.executable, __file__, "--echo", str(i)], env=dict(os.environ))
                for i in range(n)]
    context = rclpy.Context()
    stopping.ros_init(context=context)
    node = rclpy.create_node("bench_fan_hub", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    answers: list = []
    pub = node.create_publisher(Int64, DOWN, _qos())
    node.create_subscription(Int64, UP, lambda m: answers.append(m.data), _qos())

    def trip(k: int, timeout_s: float) -> float:
        answers.clear()
        t0 = time.perf_counter()
        pub.publish(Int64(data=k))
        while answers.count(k) < n and time.perf_counter() - t0 < timeout_s:
            executor.spin_once(timeout_sec=timeout_s)
        return (time.perf_counter() - t0) * 1e3 if answers.count(k) >= n else float("nan")

    try:
        deadline = time.monotonic() + start_timeout_s
        while (pub.get_subscription_count() < n or node.count_publishers(UP) < n) \
                and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        k = 0
        while time.monotonic() < deadline:   # every echo's reply path matched too
            k += 1
            if trip(-k, 0.5) == trip(-k, 0.5):   # nan != nan: a reply went missing
                break
        rtts = sorted(trip(i, 2.0) for i in range(trips))
        lost = sum(r != r for r in rtts)
        rtts = [r for r in rtts if r == r]
        return {"n": n, "p50_ms": statistics.median(rtts) if rtts else None,
                "p99_ms": rtts[min(len(rtts) - 1, int(0.99 * len(rtts)))] if rtts else None,
                "trips": len(rtts), "lost": lost}
    finally:
        for c in children:
            c.terminate()
        for c in children:
            try:
                c.wait(timeout=10)
            except subprocess.TimeoutExpired:
                c.kill()
        node.destroy_node()
        context.try_shutdown()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--echo", type=int, default=None, help=argparse.SUPPRESS)
    parser.add_argument("--n", type=int, default=10)
    parser.add_argument("--trips", type=int, default=300)
    args = parser.parse_args()
    if args.echo is not None:
        return echo_main(args.echo)
    stopping.stop_on_signals()
    r = fanout_rtt(args.n, args.trips)
    print(f"DDS fan-out/fan-in, {args.n} echo processes: p50 {r['p50_ms']:.3f} ms, "
          f"p99 {r['p99_ms']:.3f} ms over {r['trips']} round trips ({r['lost']} lost)")


if __name__ == "__main__":
    main()
