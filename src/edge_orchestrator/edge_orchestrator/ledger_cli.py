"""`ledger_verify FILE`: check a reliability record; print OK or the first bad entry."""
from __future__ import annotations

import argparse
import sys
from typing import Optional, Sequence

from edge_orchestrator.core.ledger import verify


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="ledger_verify",
                                     description="Verify a hash-chained reliability record.")
    parser.add_argument("file", help="the ledger JSON-lines file")
    args = parser.parse_args(argv)
    try:
        report = verify(args.file)
    except OSError as exc:
        print(f"ERROR: cannot read {args.file}: {exc.strerror}", file=sys.stderr)
        return 2
    print(report)
    return 0 if report.ok else 1


if __name__ == "__main__":
    sys.exit(main())
