"""What every uav-crowd command does with a user's mistake: one line naming it on stderr and
exit code 2; the Python traceback only behind --debug (or UAV_CROWD_DEBUG=1)."""
from __future__ import annotations

import argparse
import os
import sys
from typing import Callable, Sequence

EXIT_USAGE = 2
# What a bad file or a bad value raises: a missing or unreadable file, a bad format or
# value (ValueError covers json, yaml's scanner errors are wrapped by the loaders), a
# missing key in a file's content.
USER_ERRORS: tuple = (OSError, ValueError, KeyError, EOFError)


def debug_wanted(argv: Sequence[str] = ()) -> bool:
    return "--debug" in argv or os.environ.get("UAV_CROWD_DEBUG", "") not in ("", "0")


def add_debug(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--debug", action="store_true",
                        help="show the Python traceback of an error instead of one line")


def one_line(err: BaseException) -> str:
    """The error as one line: a file error names the file and the reason."""
    if isinstance(err, OSError) and err.strerror and err.filename:
        text = f"{err.filename}: {err.strerror}"
    elif isinstance(err, KeyError):
        text = f"missing {err.args[0]!r}" if err.args else "missing key"
    else:
        text = str(err) or type(err).__name__
    return " ".join(text.split())


def report(prog: str, err: BaseException) -> int:
    print(f"{prog}: error: {one_line(err)} (--debug: traceback)", file=sys.stderr, flush=True)
    return EXIT_USAGE


def guarded(prog: str, body: Callable[[], int], debug: bool, errors: tuple = USER_ERRORS) -> int:
    """body()'s exit code; a user error in it as one line and EXIT_USAGE (unless debug)."""
    try:
        return body()
    except errors as err:
        if debug or debug_wanted():
            raise
        return report(prog, err)
