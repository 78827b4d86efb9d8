"""`ledger_verify FILE`: check a reliability record; print OK or the first bad entry."""
from __future__ import annotations

import argparse
import sys
from typing import Optional, Sequence

from edge_orchestrator.core.ledger import verify
from uav_crowd_common.cli import add_debug, guarded


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="ledger_verify",
                                     description="Verify a hash-chained reliability record.")
    parser.add_argument("file", help="the ledger JSON-lines file")
    add_debug(parser)
    args = parser.parse_args(argv)
    return guarded("ledger_verify", lambda: _run(args.file), args.debug,
                   (OSError, UnicodeDecodeError, NotALedger))


class NotALedger(ValueError):
    pass


def _run(path: str) -> int:
    """0: the chain holds; 1: an entry was tampered with (named); 2: not a ledger at all."""
    report = verify(path)
    if not report.ok and report.bad_line == 1 and report.bad_seq is None:
        raise NotALedger(f"{path}: not a reliability ledger (line 1 is no ledger entry)")
    print(report)
    return 0 if report.ok else 1


if __name__ == "__main__":
    sys.exit(main())
