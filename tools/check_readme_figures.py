"""Every figure the README quotes beside a results link appears in the file it links.

    python tools/check_readme_figures.py [README.md] [--results docs/results]

A line that names a results file (docs/results/...) and quotes figures: each figure must
appear verbatim in one of the files that line names (not as part of a longer number: 0.96
is not found in 0.964). A figure is a number with a decimal point (0.964, 2.50, 378.0, the
sign left out: +0.010 looks for 0.010) or a number followed by x or × (2428×); version
strings (2.9.2), link targets and `code` spans are not figures. The results folder's
MANIFEST.json must match its files first (uav_crowd_common.manifest), so a figure is only
ever checked against a file whose command and commit are recorded.
Exit 0: every figure found; 1: a line per figure missing (or file not found); 2: bad input.
"""
from __future__ import annotations

import argparse
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src" / "uav_crowd_common"))

from uav_crowd_common import manifest  # noqa: E402
from uav_crowd_common.cli import report  # noqa: E402

LINK = re.compile(r"docs/results/[\w./-]*[\w]")
CODE = re.compile(r"`[^`]*`")
TARGET = re.compile(r"\]\([^)]*\)")
FIGURE = re.compile(r"(?<![\w.])(\d+\.\d+)(?![\w.]*\d)(?!\.\w)|(?<![\w.])(\d+)(?=[x×](?!\w))")


def figures(line: str) -> list:
    """The figures a README line quotes (see the module docstring)."""
    text = TARGET.sub("]", CODE.sub(" ", line))
    text = LINK.sub(" ", text)
    return [m.group(1) or m.group(2) for m in FIGURE.finditer(text)]


def holds(text: str, figure: str) -> bool:
    """figure appears in text as a whole number (no digit or decimal part glued to it)."""
    return re.search(rf"(?<![\d.]){re.escape(figure)}(?![\d])(?!\.\d)", text) is not None


def check(readme: pathlib.Path, base: pathlib.Path) -> list:
    """One line per figure of readme not found in the results files its line names."""
    missing, cache = [], {}
    for n, line in enumerate(readme.read_text().splitlines(), 1):
        links = sorted(set(LINK.findall(line)))
        if not links:
            continue
        texts = []
        for link in links:
            path = base / link
            if link not in cache:
                cache[link] = path.read_text(errors="replace") if path.is_file() else None
            if cache[link] is None:
                missing.append(f"{readme.name}:{n}: links {link}, which is not a file")
            else:
                texts.append(cache[link])
        for fig in figures(line):
            if texts and not any(holds(t, fig) for t in texts):
                missing.append(f"{readme.name}:{n}: {fig} is in none of {', '.join(links)}")
    return missing


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="check_readme_figures", description=__doc__.split("\n")[0])
    p.add_argument("readme", nargs="?", default=str(ROOT / "README.md"))
    p.add_argument("--results", default=None, help="the results folder (default: docs/results beside the README)")
    a = p.parse_args(argv)
    readme = pathlib.Path(a.readme)
    base = readme.resolve().parent
    try:
        manifest.check(pathlib.Path(a.results) if a.results else base / "docs" / "results")
        missing = check(readme, base)
    except (OSError, ValueError) as err:
        return report(p.prog, err)
    for line in missing:
        print(line)
    if not missing:
        print(f"{readme.name}: every figure beside a results link is in its file")
    return 1 if missing else 0


if __name__ == "__main__":
    sys.exit(main())
