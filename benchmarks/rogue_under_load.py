"""The rogue test under CPU load: how often the attack changes anything.

Runs tests/system/test_rogue.py's attack test R times while H busy loops load the machine (as
CI's did), and prints, per run, whether it passed and how many of the planner's replies in the
attacked recording refused a route (an episode's map lost to the rogue's forged ones shows here
even when the metrics table happens to come out equal). Run it on two checkouts in turn to
compare them.
Usage: python benchmarks/rogue_under_load.py [--runs 12] [--hogs 2] [--out FILE]
Last line: one JSON object (runs, failed, refusing, the test's seed by role).
"""
from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import pathlib
import signal
import sys
import tempfile

import stopping

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src" / "uav_crowd_common"))
TEST = "tests/system/test_rogue.py"
TEST_SEED = 5   # the launch seed of TEST's ARGS (a system test's, not a reported map)

from results_out import add_out, run as run_recorded  # noqa: E402
from uav_crowd_common.seeds import by_role  # noqa: E402


def _busy() -> None:
    signal.signal(signal.SIGTERM, signal.SIG_DFL)   # terminate() ends it, with no traceback
    signal.signal(signal.SIGINT, signal.SIG_IGN)    # Ctrl-C stops the benchmark, which ends it
    while True:
        pass


def refused_routes(recording: pathlib.Path) -> list:
    """The messages of the planner's refusing replies in a recording (its service events)."""
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message

    from uav_crowd_msgs.srv import PlanRoute

    out = []
    with open(recording, "rb") as f:
        for _s, _c, m in make_reader(f).iter_messages(topics=["/planner/plan_route/_service_event"]):
            event = deserialize_message(m.data, PlanRoute.Event)
            out += [r.message for r in event.response if not r.success]
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=12)
    parser.add_argument("--hogs", type=int, default=2)
    add_out(parser)
    a = parser.parse_args()
    stopping.stop_on_signals()
    return run_recorded(a.out, lambda: _main(a))


def _main(a) -> None:
    hogs = [multiprocessing.Process(target=_busy, daemon=True) for _ in range(a.hogs)]
    for h in hogs:
        h.start()
    failed = refusing = 0
    env = {**os.environ, "UAV_CROWD_TEST_DOMAIN_ID": os.environ.get("UAV_CROWD_TEST_DOMAIN_ID", "71")}
    try:
        for i in range(a.runs):
            with tempfile.TemporaryDirectory() as tmp:
                run = stopping.run([sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", TEST,
                                    "-k", "changes_no_outcome", f"--basetemp={tmp}"],
                                   cwd=ROOT, env=env, capture_output=True, text=True)
                refused = refused_routes(pathlib.Path(tmp) / "rogue0" / "attacked.mcap")
            failed += run.returncode != 0
            refusing += bool(refused)
            print(f"run {i}: {'passed' if run.returncode == 0 else 'FAILED'}, {len(refused)} routes refused"
                  + (f" ({refused[0]})" if refused else ""), flush=True)
    finally:
        for h in hogs:
            h.terminate()
    print(f"{a.runs} runs under {a.hogs} busy loops: {failed} failed, {refusing} with a refused route")
    print(json.dumps({"runs": a.runs, "hogs": a.hogs, "failed": failed, "refusing": refusing,
                      "seeds": by_role(training=[TEST_SEED])}))


if __name__ == "__main__":
    sys.exit(main())
