"""The orchestrator node's operations report: each run's ops metrics (core.ops_metrics) as one
JSON line appended to the `operations_report` file, and one log line. No rclpy."""
from __future__ import annotations

import json
from pathlib import Path


def ops_line(ops, episode: int, seed: int, method: str) -> dict:
    return {"episode": int(episode), "seed": int(seed), "method": method, **ops.to_dict()}


def append_ops(path: str, ops, episode: int, seed: int, method: str) -> str:
    """Append the run's line to `path` ('' : none); returns the log line."""
    if path:
        with open(Path(path), "a") as fh:
            fh.write(json.dumps(ops_line(ops, episode, seed, method)) + "\n")
    p95 = "-" if ops.latency_p95_ticks is None else f"{ops.latency_p95_ticks:.1f}"
    miss = "-" if ops.deadline_miss_rate is None else f"{ops.deadline_miss_rate:.3f}"
    return (f"operations episode {episode}: {ops.delivered}/{ops.arrived} delivered, "
            f"{ops.delivered_per_1000_ticks:.1f} per 1000 ticks, deadline miss {miss}, latency p95 "
            f"{p95}, utilisation {ops.utilisation:.3f}, Gini {ops.gini:.3f}")
