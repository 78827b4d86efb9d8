"""A benchmark's --out FILE: its stdout also into FILE, then FILE's MANIFEST.json entry.

The entry (uav_crowd_common.manifest) holds the commit, the command line, the wall time, the
sha256 and the seeds by role, read from the "seeds" field of the last JSON line the benchmark
printed (each benchmark's last line records the seeds it used). A run that fails, or stops,
leaves FILE as it was.
"""
from __future__ import annotations

import contextlib
import json
import os
import pathlib
import sys
import time

_ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(_ROOT / "src" / "uav_crowd_common"))

from uav_crowd_common import manifest  # noqa: E402


def add_out(parser) -> None:
    parser.add_argument("--out", metavar="FILE", default=None,
                        help="also write the output into FILE (e.g. docs/results/NAME.txt) and record "
                             "its entry in the MANIFEST.json of the results folder it lies in")


class _Tee:
    def __init__(self, *streams):
        self.streams = streams

    def write(self, text):
        for s in self.streams:
            s.write(text)
        return len(text)

    def flush(self):
        for s in self.streams:
            s.flush()

    def __getattr__(self, name):   # isatty, encoding, ...: the terminal's
        return getattr(self.streams[0], name)


def last_seeds(text: str) -> dict:
    """The "seeds" field of the last JSON line of text; ValueError when there is none."""
    for line in reversed(text.splitlines()):
        if line.startswith("{"):
            seeds = json.loads(line).get("seeds")
            if not isinstance(seeds, dict):
                break
            return seeds
    raise ValueError("--out: the benchmark's last JSON line records no 'seeds' by role")


def run(out, body, argv=None) -> int:
    """body()'s exit code (None counts as 0); with out, its stdout copied into out and recorded."""
    if not out:
        return body() or 0
    path = pathlib.Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.part")
    head = manifest.commit(manifest.root_for(path.parent))   # the code that runs, not what is there after
    t0 = time.perf_counter()
    try:
        with open(tmp, "w") as fh, contextlib.redirect_stdout(_Tee(sys.stdout, fh)):
            rc = body() or 0
        if rc:
            return rc
        seeds = last_seeds(tmp.read_text())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    argv = sys.argv[1:] if argv is None else argv
    where = manifest.record([path], manifest.command_line("python", [sys.argv[0], *argv]), seeds,
                            time.perf_counter() - t0, head=head)
    print(f"{path.name}: recorded in {where.parent.name}/{where.name}", file=sys.stderr)
    return 0
