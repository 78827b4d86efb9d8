"""The results manifest: which commit, command and seeds made each results file, and its hash.

A results folder (docs/results/, or make paper's --out) holds one MANIFEST.json:
  {"files": {"<path relative to the folder>": {"commit", "command", "seeds", "wall_s", "sha256"}}}
commit is `git rev-parse HEAD`, with "+dirty" when tracked files outside the folder differ
from it. record() adds or replaces entries and keeps the others; the file is replaced
atomically. problems() lists every file without an entry, every hash that differs and every
entry whose file is gone, so a result can never outlive the code and command behind it.

    python -m uav_crowd_common.manifest check [FOLDER]   # exit 2 with one line on a mismatch
    python -m uav_crowd_common.manifest copy results docs/results table5.md RESULTS.md ...
        # files of one results folder into another, with their entries (the source checked first)
"""
from __future__ import annotations

import hashlib
import json
import os
import pathlib
import re
import shlex
import shutil
import subprocess
import sys
import tempfile

NAME = "MANIFEST.json"
# Paths of the machine a run was made on (a worktree, a home, a temp folder): never in a result.
MACHINE_PATH = re.compile(rb"(?<![\w.])/(?:work|root|tmp|home|Users|private/var)/[\w.+-]")


def sha256(path: pathlib.Path) -> str:
    return hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest()


def _repo_root(start: pathlib.Path) -> pathlib.Path | None:
    for d in (start, *start.parents):
        if (d / ".git").exists():
            return d
    return None


def root_for(folder) -> pathlib.Path:
    """The results folder that `folder` lies in: the nearest folder from it upward, within
    its repository, that holds a MANIFEST.json; else (or outside a repository) `folder`."""
    own = pathlib.Path(folder).resolve()
    stop = _repo_root(own)
    if stop is None:   # no walking up into /tmp or a home: a stray manifest there is no one's
        return own
    for d in (own, *own.parents):
        if (d / NAME).is_file():
            return d
        if d == stop:
            break
    return own


def commit(root, repo=None) -> str:
    """HEAD of the code's repository (default: the one this module runs from), "+dirty" when
    a tracked file there differs from it; the results folder root does not count."""
    root = pathlib.Path(root).resolve()
    repo = pathlib.Path(repo).resolve() if repo else _repo_root(pathlib.Path(__file__).resolve().parent)
    if repo is None:
        return "<not a git checkout>"
    git = ["git", "-C", str(repo)]
    head = subprocess.run(git + ["rev-parse", "HEAD"], capture_output=True, text=True, check=True).stdout.strip()
    inside = root != repo and root.is_relative_to(repo)
    spec = ["--", "."] + ([f":(exclude){root.relative_to(repo).as_posix()}"] if inside else [])
    dirty = subprocess.run(git + ["status", "--porcelain", "--untracked-files=no", *spec],
                           capture_output=True, text=True, check=True).stdout.strip()
    return head + ("+dirty" if dirty else "")


def command_line(prog: str, argv) -> str:
    """prog and its arguments, shell-quoted, any path inside the code's repository made
    relative to it (a command names no path of the machine it ran on)."""
    repo = _repo_root(pathlib.Path(__file__).resolve().parent)

    def rel(a: str) -> str:
        p = pathlib.Path(a)
        if repo is not None and p.is_absolute() and p.resolve().is_relative_to(repo):
            return p.resolve().relative_to(repo).as_posix()
        return a
    return shlex.join([rel(str(prog)), *(rel(str(a)) for a in argv)])


def machine_paths(path: pathlib.Path) -> list:
    """The machine paths (/work/..., /tmp/..., a home) that a results file holds."""
    return sorted({m.group(0).decode(errors="replace") for m in MACHINE_PATH.finditer(pathlib.Path(path).read_bytes())})


def load(root) -> dict:
    path = pathlib.Path(root) / NAME
    if not path.exists():
        return {}
    data = json.loads(path.read_text())
    if not isinstance(data, dict) or not isinstance(data.get("files"), dict):
        raise ValueError(f"{path}: not a results manifest (no 'files' object)")
    return data["files"]


def record(files, command: str, seeds: dict, wall_s: float, root=None, head: str | None = None) -> pathlib.Path:
    """Add or replace the entries of `files` in root's MANIFEST.json (root: root_for(files[0])).
    head: the commit the run started from (commit(root) taken before it; default: now)."""
    files = [pathlib.Path(f).resolve() for f in files]
    if not files:
        raise ValueError("files: nothing to record")
    root = pathlib.Path(root).resolve() if root is not None else root_for(files[0].parent)
    for f in files:
        if not f.is_relative_to(root):
            raise ValueError(f"files: {f.name} lies outside the results folder {root.name}/")
        leaked = machine_paths(f)
        if leaked:
            raise ValueError(f"{f.relative_to(root)}: holds a machine path ({leaked[0]}...); "
                             "results name paths relative to the repository")
    entries = load(root)
    head = head or commit(root)
    for f in files:
        entries[f.relative_to(root).as_posix()] = {"commit": head, "command": command, "seeds": seeds,
                                                   "wall_s": round(float(wall_s), 1), "sha256": sha256(f)}
    return _write(root, entries)


def _write(root: pathlib.Path, entries: dict) -> pathlib.Path:
    """root's MANIFEST.json holding entries, replaced atomically (a reader sees old or new)."""
    text = json.dumps({"files": dict(sorted(entries.items()))}, indent=1) + "\n"
    fd, tmp = tempfile.mkstemp(dir=root, prefix=f".{NAME}.")
    with os.fdopen(fd, "w") as fh:
        fh.write(text)
    os.replace(tmp, root / NAME)
    return root / NAME


def copy(src, dst, rels) -> pathlib.Path:
    """Files `rels` (relative paths) of results folder src into dst, each with its entry
    unchanged (commit, command, seeds, hash); src must match its manifest first."""
    src, dst = pathlib.Path(src), pathlib.Path(dst)
    entries = check(src)
    if not rels:
        raise ValueError("files: name the files to copy")
    for rel in rels:
        if rel not in entries:
            raise ValueError(f"{rel}: not in {src.name}/{NAME}")
    dst.mkdir(parents=True, exist_ok=True)
    mine = load(dst)
    for rel in rels:
        (dst / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src / rel, dst / rel)
        mine[rel] = entries[rel]
    return _write(dst.resolve(), mine)


def results_files(root) -> list:
    """Every file under root but the manifest (and hidden files), as relative posix paths."""
    root = pathlib.Path(root)
    return sorted(p.relative_to(root).as_posix() for p in root.rglob("*")
                  if p.is_file() and p.name != NAME and not p.name.startswith("."))


def written_since(root, t0: float) -> list:
    """The results files under root modified at or after time t0 (time.time())."""
    root = pathlib.Path(root)
    return [root / r for r in results_files(root) if (root / r).stat().st_mtime >= t0]


def problems(root) -> list:
    """One line per mismatch between root's files and its manifest (empty: they match)."""
    root = pathlib.Path(root)
    entries = load(root)
    out = []
    for rel in results_files(root):
        if rel not in entries:
            out.append(f"{rel}: not in {NAME} (no command recorded for it)")
        elif sha256(root / rel) != entries[rel].get("sha256"):
            out.append(f"{rel}: sha256 {entries[rel].get('sha256')} in {NAME}, {sha256(root / rel)} on disk")
    out += [f"{rel}: in {NAME} but missing" for rel in sorted(entries) if not (root / rel).is_file()]
    return out


def check(root) -> dict:
    """root's manifest entries; ValueError (one line, the first mismatch) when they do not match."""
    found = problems(root)
    if found:
        more = f" (and {len(found) - 1} more)" if len(found) > 1 else ""
        here = pathlib.Path(root).resolve()
        shown = here.relative_to(pathlib.Path.cwd()) if here.is_relative_to(pathlib.Path.cwd()) else here.name
        raise ValueError(f"{shown.as_posix() if isinstance(shown, pathlib.Path) else shown}/{found[0]}{more}")
    return load(root)


def main(argv=None) -> int:
    import argparse
    from .cli import add_debug, guarded
    p = argparse.ArgumentParser(prog="manifest", description=__doc__.split("\n")[0])
    add_debug(p)
    sub = p.add_subparsers(dest="action", required=True)
    sub.add_parser("check", help="exit 2 when FOLDER's files and manifest differ").add_argument(
        "folder", nargs="?", default="docs/results")
    cp = sub.add_parser("copy", help="copy results files with their entries")
    cp.add_argument("src")
    cp.add_argument("dst")
    cp.add_argument("files", nargs="+")
    a = p.parse_args(argv)

    def body() -> int:
        if a.action == "copy":
            copy(a.src, a.dst, a.files)
            print(f"{a.dst}: {len(a.files)} files copied from {a.src} with their entries")
            return 0
        n = len(check(a.folder))
        print(f"{a.folder}: {n} files match {NAME}")
        return 0
    return guarded("manifest", body, a.debug)


if __name__ == "__main__":
    sys.exit(main())
