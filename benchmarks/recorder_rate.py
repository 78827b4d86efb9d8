"""Write rate of the recorder's McapBagWriter for small messages, in messages/s.

For 52-byte CDR messages on 4 topics: McapBagWriter with zstd, lz4 and no compression, into
memory (BytesIO) and to a file on disk (closed and fsynced, included in the time), beside the
bare `mcap` Writer in memory (the library's own limit). One core, no rclpy.
Usage: python benchmarks/recorder_rate.py [--n 100000] [--dir /tmp]
Last line: one JSON object.
"""
from __future__ import annotations

import argparse
import io
import json
import os
import pathlib
import sys
import tempfile
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "src" / "sim_world"))
from mcap.writer import Writer  # noqa: E402

from sim_world.recording.writer import McapBagWriter  # noqa: E402

TOPICS = ["/uav/status", "/uav/action", "/world/tick", "/clock"]
PAYLOAD = b"\x00\x01\x00\x00" + bytes(range(48))  # CDR header + 48 bytes: 52 bytes
SCHEMA = "int32 x\nint32 y\n"


def bag_writer_rate(n: int, compression: str, target) -> float:
    w = McapBagWriter(target, compression=compression, schema_source=lambda _t: SCHEMA)
    t0 = time.perf_counter()
    now = time.time_ns()
    for i in range(n):
        w.write(TOPICS[i & 3], "bench_msgs/msg/Small", PAYLOAD, now + i, now + i)
    w.close()
    return n / (time.perf_counter() - t0)


def bare_mcap_rate(n: int) -> float:
    w = Writer(io.BytesIO())
    w.start(profile="ros2", library="bench")
    sid = w.register_schema("bench_msgs/msg/Small", "ros2msg", SCHEMA.encode())
    chans = [w.register_channel(t, "cdr", sid) for t in TOPICS]
    t0 = time.perf_counter()
    now = time.time_ns()
    for i in range(n):
        w.add_message(chans[i & 3], now + i, PAYLOAD, now + i)
    w.finish()
    return n / (time.perf_counter() - t0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100_000, help="messages per case")
    parser.add_argument("--dir", default=tempfile.gettempdir(), help="folder for the on-disk files")
    args = parser.parse_args()
    results = {"bare_mcap_memory": bare_mcap_rate(args.n)}
    for comp in ("zstd", "lz4", "none"):
        results[f"{comp}_memory"] = bag_writer_rate(args.n, comp, io.BytesIO())
        fd, path = tempfile.mkstemp(suffix=".mcap", dir=args.dir)
        os.close(fd)
        try:
            results[f"{comp}_disk"] = bag_writer_rate(args.n, comp, path)
            size = os.path.getsize(path)
        finally:
            os.remove(path)
        print(f"{comp:>5}: memory {results[f'{comp}_memory']:>9,.0f} msg/s   disk {results[f'{comp}_disk']:>9,.0f} msg/s"
              f"   ({size / args.n:.1f} B/msg on disk)")
    print(f" bare mcap Writer, memory: {results['bare_mcap_memory']:,.0f} msg/s ({len(PAYLOAD)}-byte messages, n={args.n})")
    print(json.dumps({"messages_per_s": {k: round(v) for k, v in results.items()},
                      "message_bytes": len(PAYLOAD), "n": args.n}))


if __name__ == "__main__":
    main()
