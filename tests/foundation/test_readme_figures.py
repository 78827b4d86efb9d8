"""tools/check_readme_figures.py: a figure quoted beside a results link must be in that file."""
from __future__ import annotations

import pathlib
import subprocess
import sys

import pytest

from uav_crowd_common import manifest

TOOL = pathlib.Path(__file__).resolve().parents[2] / "tools" / "check_readme_figures.py"


def _check(readme: pathlib.Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(TOOL), str(readme)], capture_output=True, text=True)


@pytest.fixture
def repo(tmp_path):
    res = tmp_path / "docs" / "results"
    res.mkdir(parents=True)
    (res / "q.txt").write_text("success 0.964, speedup 2.50, ReachSteps 378.0, -0.003, ratio 2428x\n")
    (res / "other.md").write_text("| a | 0.890 |\n")
    manifest.record([res / "q.txt", res / "other.md"], "python benchmarks/q.py", {"evaluation": [1000100]}, 1.0, res)
    return tmp_path


def _readme(repo, *lines) -> pathlib.Path:
    path = repo / "README.md"
    path.write_text("# t\n" + "\n".join(lines) + "\n")
    return path


def test_every_figure_found_passes(repo):
    r = _check(_readme(repo, "Success 0.964, speedup **2.50** and 378.0 steps; RL − greedy −0.003, 2428× "
                             "([q](docs/results/q.txt)), SB3 2.9.2 in `--budget 300.5`",
                       "Centralized 0.890 ([o](docs/results/other.md)) beside 0.964 (docs/results/q.txt)",
                       "A line with no results link may quote 22.4 M/s."))
    assert r.returncode == 0, r.stdout + r.stderr


def test_a_missing_figure_fails_naming_line_figure_and_file(repo):
    r = _check(_readme(repo, "Success 0.964 and 22.4 M/s ([q](docs/results/q.txt))"))
    assert r.returncode == 1 and r.stdout.splitlines() == ["README.md:2: 22.4 is in none of docs/results/q.txt"]


def test_a_figure_is_not_found_inside_a_longer_number(repo):
    r = _check(_readme(repo, "Success 0.96 and 2.5 ([q](docs/results/q.txt)); 428x too"))
    assert r.returncode == 1
    assert [l.split(": ")[1] for l in r.stdout.splitlines()] == ["0.96 is in none of docs/results/q.txt",
                                                                 "2.5 is in none of docs/results/q.txt",
                                                                 "428 is in none of docs/results/q.txt"]


def test_a_link_to_no_file_fails(repo):
    r = _check(_readme(repo, "0.964 ([gone](docs/results/gone.txt))"))
    assert r.returncode == 1 and "links docs/results/gone.txt, which is not a file" in r.stdout


def test_results_that_do_not_match_their_manifest_are_refused(repo):
    (repo / "docs" / "results" / "q.txt").write_text("success 0.964 22.4\n")
    r = _check(_readme(repo, "Success 22.4 ([q](docs/results/q.txt))"))
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "q.txt: sha256" in lines[0] and "on disk" in lines[0]


def test_the_readme_quotes_only_figures_its_results_files_hold():
    """The project's own README: every figure beside a docs/results link is in that file."""
    run = _check(TOOL.parents[1] / "README.md")
    assert run.returncode == 0, run.stdout + run.stderr
