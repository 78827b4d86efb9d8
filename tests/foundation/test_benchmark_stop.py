"""A benchmark stops on SIGTERM and stops what it started (benchmarks/stopping.py).

The script below is system_ticks.py's shape at small cost: rclpy up on the default context (the
ping-pong), then one child launch after another (the fleets). Each "launch" starts a process
under it that ignores SIGTERM, as a node stuck in a callback would. Before the fix rclpy's own
SIGTERM handler took the signal and the benchmark went on to its next launch."""
from __future__ import annotations

import os
import pathlib
import signal
import subprocess
import sys
import textwrap
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))
from stopping import proc_stats, under  # noqa: E402

LAUNCH = textwrap.dedent("""
    import signal, subprocess, sys, time
    stuck = "import signal, time; signal.signal(signal.SIGTERM, signal.SIG_IGN); print('up', flush=True); time.sleep(600)"
    node = subprocess.Popen([sys.executable, "-c", stuck], stdout=subprocess.PIPE, text=True)
    node.stdout.readline()
    print("node up", flush=True)
    time.sleep(600)
""")
BENCHMARK = textwrap.dedent(f"""
    import sys
    sys.path.insert(0, {str(ROOT / "benchmarks")!r})
    import rclpy, stopping
    stopping.stop_on_signals()
    stopping.ros_init()
    node = rclpy.create_node("bench_stop_probe")
    try:
        for fleet in range(3):
            print(f"launch {{fleet}}", flush=True)
            stopping.run([sys.executable, "-c", {LAUNCH!r}])
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
""")


def _group(pgid: int) -> list:
    """The processes (not zombies) of process group pgid."""
    return [pid for pid, f in proc_stats().items() if int(f[2]) == pgid and f[0] != "Z"]


def test_sigterm_stops_the_benchmark_and_every_process_it_started():
    from conftest import TEST_DOMAIN_ID

    env = {**os.environ, "ROS_DOMAIN_ID": str(TEST_DOMAIN_ID), "PYTHONUNBUFFERED": "1"}
    bench = subprocess.Popen([sys.executable, "-c", BENCHMARK], env=env, stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        lines = []
        while "node up" not in lines:   # the first launch has its node running
            line = bench.stdout.readline()
            assert line, "the benchmark ended before its first launch:\n" + "".join(lines)
            lines.append(line.strip())
        assert len(under(bench.pid, proc_stats())) >= 2, "the launch and its node run under it"
        t0 = time.monotonic()
        bench.send_signal(signal.SIGTERM)
        out, _ = bench.communicate(timeout=20)
        took = time.monotonic() - t0
        left = _group(bench.pid)
    finally:
        try:   # whatever is left of its group (a failed run), so that no test after meets it
            os.killpg(bench.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        bench.wait()
    assert "launch 1" not in out, out
    assert bench.returncode != 0 and "stopped by SIGTERM" in out, out
    assert took < 20.0
    assert left == [], "left running after the benchmark stopped"
