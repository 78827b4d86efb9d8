"""`make paper`'s evaluator on this tree beside an earlier commit, interleaved runs, CPU time.

    python benchmarks/paper_speed.py --base b074b21 [--rounds 4] [--seeds 1000100 --episodes 20]

The earlier commit is checked out into a temporary git worktree; its packages are put first
on PYTHONPATH (the evaluator is pure Python, no build needed) and both sides run the same
reduced `python -m uav_crowd_eval.cli` workload in alternation, so machine noise falls on
both. Prints each run's user CPU seconds and, last, a JSON line with the medians and
`ratio_new_over_base` (< 1: this tree is faster). --seeds: evaluation seeds (uav_crowd_common.seeds),
as the evaluator takes no other.
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import resource
import statistics
import subprocess
import sys
import tempfile

import stopping

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src" / "uav_crowd_common"))

from uav_crowd_common.seeds import PAPER_SEED, by_role, require_or_exit  # noqa: E402


def _packages(tree: pathlib.Path) -> str:
    return os.pathsep.join(str(p) for p in sorted((tree / "src").iterdir()) if (p / "setup.py").exists())


def _run(pythonpath: str, out: str, seeds: str, episodes: int) -> float:
    """User CPU seconds of one evaluator run (its own child process)."""
    env = dict(os.environ, PYTHONPATH=pythonpath + os.pathsep + os.environ.get("PYTHONPATH", ""))
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime
    stopping.run([sys.executable, "-m", "uav_crowd_eval.cli", "--out", out, "--no-progress",
                  "--seeds", seeds, "--episodes", str(episodes)],
                 env=env, check=True, stdout=subprocess.DEVNULL)
    return resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime - before


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", required=True, help="the earlier commit to compare with")
    ap.add_argument("--rounds", type=int, default=4)
    ap.add_argument("--seeds", default=str(PAPER_SEED), help="comma-separated evaluation seeds")
    ap.add_argument("--episodes", type=int, default=20)
    args = ap.parse_args()
    stopping.stop_on_signals()
    try:
        seeds = [int(s) for s in args.seeds.split(",")]
    except ValueError:
        ap.error(f"--seeds: comma-separated integers, got {args.seeds!r}")
    require_or_exit("paper_speed", "evaluation", seeds, "--seeds")
    with tempfile.TemporaryDirectory() as tmp:
        base_tree = pathlib.Path(tmp) / "base"
        stopping.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q", str(base_tree),
                      args.base], check=True)
        try:
            times = {"base": [], "new": []}
            for r in range(args.rounds):
                for side, path in (("base", _packages(base_tree)), ("new", "")):
                    out = str(pathlib.Path(tmp) / f"{side}{r}")
                    times[side].append(_run(path, out, args.seeds, args.episodes))
                    print(f"round {r + 1} {side}: {times[side][-1]:.2f} s CPU", flush=True)
        finally:
            stopping.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(base_tree)],
                         check=False)
    med = {k: statistics.median(v) for k, v in times.items()}
    print(json.dumps({"base": args.base, "cpu_s_median.base": round(med["base"], 3),
                      "cpu_s_median.new": round(med["new"], 3),
                      "ratio_new_over_base": round(med["new"] / med["base"], 3),
                      "runs": times, "seeds": by_role(evaluation=seeds)}))


if __name__ == "__main__":
    main()
