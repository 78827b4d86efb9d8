"""Replay a recording: republish its raw CDR at `rate` x the recorded timing, or iterate it.

A recording of a launch with the viz node holds the standard types too (/viz/*: OccupancyGrid,
MarkerArray, Path), so RViz or Foxglove show the replay without the system; `--live [HOST:]PORT`
also serves the replayed topics to Foxglove over WebSocket (sim_world.viz.live)."""
from __future__ import annotations

import argparse
import sys
import threading
import time
from typing import Dict, Iterable, Iterator, Optional, Tuple

import rclpy
from mcap.exceptions import McapError
from mcap.reader import make_reader
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message

from uav_crowd_common.cli import add_debug, debug_wanted, report

from .bagio import has_summary, iter_raw_messages, scan_records
from .recorder import import_message_type


def iter_messages(path: str, topics: Optional[Iterable[str]] = None
                  ) -> Iterator[Tuple[str, str, object, int]]:
    """(topic, type, rclpy message, log_time ns) of `topics` (None: all), in log-time order."""
    classes: Dict[str, type] = {}
    for m in iter_raw_messages(path, topics):
        cls = classes.get(m.type_name) or classes.setdefault(m.type_name, import_message_type(m.type_name))
        yield m.topic, m.type_name, deserialize_message(m.data, cls), m.log_time


def _channels(path: str) -> Dict[str, Tuple[str, dict]]:
    """topic -> (type, channel metadata), from the summary or the file's first records."""
    if has_summary(path):
        with open(path, "rb") as f:
            s = make_reader(f).get_summary()
        return {c.topic: (s.schemas[c.schema_id].name, dict(c.metadata)) for c in s.channels.values()}
    records, _ = scan_records(path)
    return {c.topic: (sc.name if sc else "", dict(c.metadata)) for sc, c, _m in records}


def replay_qos(metadata: dict, depth: int = 1000) -> QoSProfile:
    """Publisher QoS from rosbag2's `offered_qos_profiles` metadata (reliable, volatile if absent)."""
    text = metadata.get("offered_qos_profiles", "")
    latched = "durability: transient_local" in text
    best_effort = "reliability: best_effort" in text and "reliability: reliable" not in text
    return QoSProfile(
        depth=depth, history=HistoryPolicy.KEEP_LAST,
        reliability=ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


class Replayer:
    """Publishers for the recording's topics on `node`; `run()` republishes the raw CDR."""

    def __init__(self, node, path: str, rate: float = 1.0, topics: Optional[Iterable[str]] = None):
        if not 0 < rate <= 1e6:
            raise ValueError(f"rate must be in (0, 1e6], got {rate}")
        self.node, self.path, self.rate = node, path, float(rate)
        self.topics = None if topics is None else list(topics)
        channels = _channels(path)
        if self.topics is not None:
            unknown = sorted(set(self.topics) - set(channels))
            if unknown:
                raise ValueError(f"topics not in {path}: {', '.join(unknown)}; recorded: {', '.join(sorted(channels))}")
            channels = {t: channels[t] for t in self.topics}
        self.publishers = {t: node.create_publisher(import_message_type(ty), t, replay_qos(md))
                           for t, (ty, md) in channels.items()}
        self.published: Dict[str, int] = {t: 0 for t in self.publishers}
        self._stop = threading.Event()

    def wait_for_subscribers(self, timeout_s: float) -> bool:
        """Wait until every publisher has a subscriber (or the timeout); returns whether all do."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not self._stop.is_set():
            if all(p.get_subscription_count() > 0 for p in self.publishers.values()):
                return True
            time.sleep(0.02)
        return all(p.get_subscription_count() > 0 for p in self.publishers.values())

    def stop(self) -> None:
        self._stop.set()

    def run(self) -> int:
        """Publish every message at its recorded offset / rate; returns the number published."""
        start_wall = t0 = None
        n = 0
        for m in iter_raw_messages(self.path, self.publishers.keys()):
            if start_wall is None:
                start_wall, t0 = time.monotonic(), m.log_time
            due = start_wall + (m.log_time - t0) / 1e9 / self.rate
            while not self._stop.is_set():
                wait = due - time.monotonic()
                if wait <= 0:
                    break
                self._stop.wait(min(wait, 0.05))
            if self._stop.is_set() or not self.node.context.ok():
                break
            self.publishers[m.topic].publish(m.data)  # bytes: published as serialized CDR
            self.published[m.topic] += 1
            n += 1
        return n


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(prog="bag_replay", description=__doc__)
    parser.add_argument("path", help="MCAP file")
    parser.add_argument("--rate", type=float, default=1.0, help="speed factor (1: recorded timing)")
    parser.add_argument("--topics", nargs="*", default=None, help="only these topics")
    parser.add_argument("--wait-subscribers", type=float, default=0.0, metavar="S",
                        help="wait up to S seconds for a subscriber on every topic first")
    parser.add_argument("--delay", type=float, default=0.5, help="seconds to sleep first (discovery)")
    parser.add_argument("--live", default="", metavar="[HOST:]PORT",
                        help="serve the replayed topics to Foxglove (WebSocket), 127.0.0.1 if no HOST")
    add_debug(parser)
    args, ros_args = parser.parse_known_args(argv)
    try:   # not an MCAP file: said before anything starts
        with open(args.path, "rb") as f:
            make_reader(f).get_header()
    except (OSError, McapError) as err:
        if args.debug or debug_wanted():
            raise
        sys.exit(report("bag_replay", err))
    rclpy.init(args=ros_args)
    node = rclpy.create_node("bag_replay")
    code, live, executor, spinner = 0, None, None, None
    try:
        replayer = Replayer(node, args.path, rate=args.rate, topics=args.topics or None)
        if args.live:
            live, executor, spinner = _serve(node, args.live)
        time.sleep(max(0.0, args.delay))
        if args.wait_subscribers > 0 and not replayer.wait_for_subscribers(args.wait_subscribers):
            print("warning: not every topic has a subscriber; replaying anyway", file=sys.stderr)
        t = time.monotonic()
        n = replayer.run()
        print(f"replayed {n} messages on {len(replayer.publishers)} topics in {time.monotonic() - t:.3f} s "
              f"(rate {args.rate:g})", flush=True)
        time.sleep(0.2)  # let reliable writers hand the last samples over
    except (ValueError, OSError, McapError) as err:
        if args.debug or debug_wanted():
            raise
        code = report("bag_replay", err)
    except KeyboardInterrupt:
        pass
    finally:
        if live is not None:
            live.close()
            executor.shutdown()
            # the spin thread must be out of rcl before the node goes: a daemon thread still
            # in its wait at exit ended the process in std::terminate (SIGABRT) on CI
            spinner.join(timeout=5.0)
        node.destroy_node()
        rclpy.try_shutdown()
    sys.exit(code)


def _serve(node, address: str):
    """A Foxglove server with `node`'s topics, its subscriptions spun in a thread of their own:
    (server, executor, the spinning thread)."""
    from rclpy.executors import SingleThreadedExecutor

    from sim_world.viz.live import LiveServer

    live = LiveServer(node, address)   # ValueError on a bad or busy address
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    print(f"Foxglove WebSocket server on ws://{live.address}", flush=True)
    return live, executor, spinner


if __name__ == "__main__":
    main()
