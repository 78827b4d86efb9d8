"""docs/results/ cannot go stale: every file there has its MANIFEST.json entry (commit, command,
seeds by role, wall time, sha256) and a matching hash, every entry names a file, and no file
holds a path of the machine that made it. The checks themselves fail where they should."""
from __future__ import annotations

import json
import pathlib
import subprocess
import sys

import pytest

from uav_crowd_common import manifest
from uav_crowd_common.seeds import ROLES

RESULTS = pathlib.Path(__file__).resolve().parents[2] / "docs" / "results"


def test_docs_results_match_their_manifest():
    assert manifest.problems(RESULTS) == []


def test_docs_results_entries_say_what_made_them():
    for rel, e in manifest.load(RESULTS).items():
        assert e["command"] and e["commit"] and len(e["sha256"]) == 64, rel
        assert e["seeds"] and set(e["seeds"]) <= set(ROLES), (rel, e["seeds"])
        assert all(int(s) in ROLES[role] for role, seeds in e["seeds"].items() for s in seeds), rel


def test_no_results_file_names_a_machine_path():
    leaks = {rel: manifest.machine_paths(RESULTS / rel) for rel in manifest.results_files(RESULTS)}
    leaks[manifest.NAME] = manifest.machine_paths(RESULTS / manifest.NAME)
    assert {k: v for k, v in leaks.items() if v} == {}


@pytest.fixture
def folder(tmp_path):
    (tmp_path / "a.txt").write_text("0.964\n")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "b.csv").write_text("x\n1\n")
    manifest.record([tmp_path / "a.txt"], "python benchmarks/a.py", {"evaluation": [1000100]}, 1.25)
    manifest.record([tmp_path / "sub" / "b.csv"], "paper --out .", {"evaluation": [1000101]}, 2.0, tmp_path)
    return tmp_path


def test_record_keeps_the_other_entries_and_leaves_no_temporary_file(folder):
    entries = manifest.load(folder)
    assert set(entries) == {"a.txt", "sub/b.csv"}
    assert entries["a.txt"]["seeds"] == {"evaluation": [1000100]} and entries["a.txt"]["wall_s"] == 1.2
    assert entries["sub/b.csv"]["command"] == "paper --out ."
    assert sorted(p.name for p in folder.iterdir()) == [manifest.NAME, "a.txt", "sub"]
    assert manifest.problems(folder) == []


def test_a_changed_file_is_named_with_both_hashes(folder):
    old = manifest.sha256(folder / "a.txt")
    (folder / "a.txt").write_text("0.965\n")
    new = manifest.sha256(folder / "a.txt")
    assert manifest.problems(folder) == [f"a.txt: sha256 {old} in {manifest.NAME}, {new} on disk"]
    with pytest.raises(ValueError, match=f"a.txt: sha256 {old} in {manifest.NAME}, {new} on disk"):
        manifest.check(folder)


def test_an_unrecorded_file_and_a_missing_one_are_named(folder):
    (folder / "sub" / "new.md").write_text("stale?\n")
    (folder / "a.txt").unlink()
    assert manifest.problems(folder) == [f"sub/new.md: not in {manifest.NAME} (no command recorded for it)",
                                         f"a.txt: in {manifest.NAME} but missing"]


def test_a_file_with_a_machine_path_is_refused(tmp_path):
    (tmp_path / "leak.txt").write_text("figure: /work/wt13e/docs/figures/campaign_rep.png\n")
    assert manifest.machine_paths(tmp_path / "leak.txt") == ["/work/w"]
    with pytest.raises(ValueError, match="leak.txt: holds a machine path"):
        manifest.record([tmp_path / "leak.txt"], "x", {}, 0.0)
    (tmp_path / "fine.txt").write_text("figure: docs/figures/campaign_rep.png, https://example.org/work/x\n")
    assert manifest.machine_paths(tmp_path / "fine.txt") == []


def test_root_for_finds_the_folder_holding_the_manifest_within_its_repository(folder):
    subprocess.run(["git", "-C", str(folder), "init", "-q"], check=True)
    (folder / "sub" / "deeper").mkdir()
    assert manifest.root_for(folder / "sub" / "deeper") == folder.resolve()
    outside = folder.parent / "elsewhere"   # no repository above it: the folder itself
    outside.mkdir()
    (folder.parent / manifest.NAME).write_text('{"files": {}}')
    assert manifest.root_for(outside) == outside.resolve()


def test_commit_marks_a_dirty_tree_but_not_its_own_results(tmp_path):
    git = ["git", "-C", str(tmp_path), "-c", "user.email=t@t", "-c", "user.name=t"]
    subprocess.run(git + ["init", "-q"], check=True)
    (tmp_path / "code.py").write_text("x = 1\n")
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "r.txt").write_text("1.0\n")
    subprocess.run(git + ["add", "."], check=True)
    subprocess.run(git + ["commit", "-qm", "c"], check=True)
    head = subprocess.run(git + ["rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    (tmp_path / "results" / "r.txt").write_text("2.0\n")
    assert manifest.commit(tmp_path / "results", tmp_path) == head
    (tmp_path / "code.py").write_text("x = 2\n")
    assert manifest.commit(tmp_path / "results", tmp_path) == head + "+dirty"


def test_check_cli_refuses_a_mismatch_with_one_line(folder):
    ok = subprocess.run([sys.executable, "-m", "uav_crowd_common.manifest", "check", str(folder)],
                        capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    (folder / "sub" / "b.csv").write_text("x\n2\n")
    bad = subprocess.run([sys.executable, "-m", "uav_crowd_common.manifest", "check", str(folder)],
                         capture_output=True, text=True)
    lines = bad.stderr.strip().splitlines()
    assert bad.returncode == 2 and len(lines) == 1, bad.stderr
    assert "sub/b.csv: sha256" in lines[0] and lines[0].count(" sha256 ") == 1 and "on disk" in lines[0]
    entries = json.loads((folder / manifest.NAME).read_text())["files"]
    assert entries["sub/b.csv"]["sha256"] in lines[0]


def test_copy_takes_the_entries_along_and_refuses_a_stale_source(folder, tmp_path_factory):
    dst = tmp_path_factory.mktemp("dst")
    manifest.copy(folder, dst, ["sub/b.csv"])
    assert manifest.check(dst) == {"sub/b.csv": manifest.load(folder)["sub/b.csv"]}
    (folder / "a.txt").write_text("changed\n")
    with pytest.raises(ValueError, match="a.txt: sha256"):
        manifest.copy(folder, dst, ["a.txt"])
    assert manifest.results_files(dst) == ["sub/b.csv"]
