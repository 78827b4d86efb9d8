"""The reliability record L of Algorithm 1: an append-only, hash-chained JSON-lines file.

Each line is one entry {seq, time, uav, task, rep, contribution, payment, goal, delivered,
prev_hash, hash} (goal: the task's goal cell, delivered: the outcome Eq. (14) deposits for;
from them a restarted orchestrator rebuilds its pheromone trail):
    hash = SHA-256 of the canonical JSON (sorted keys, no spaces) of the entry without "hash"
    prev_hash = the previous entry's hash (64 zeros for the first); seq counts 0, 1, 2, ...
`verify` recomputes the chain and names the first bad line: an edited entry breaks its own
hash, a removed, inserted or reordered one breaks the prev_hash link and/or the seq count.
A sidecar `<file>.head` (count and last hash, rewritten after every append) lets verify
also catch entries cut from the end. The chain shows tampering to anyone holding the
file; it does not stop someone who rewrites the whole chain and its head.
A campaign's ledger starts from its own genesis, `campaign_genesis(campaign_id)`, instead of
64 zeros, so a ledger of another campaign fails verification at its first line; `reps`
gives the last rep_i of each UAV and `entries` every settlement, from which a restarted
orchestrator resumes.
"""
from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from typing import Optional

GENESIS = "0" * 64
FIELDS = ("seq", "time", "uav", "task", "rep", "contribution", "payment", "goal", "delivered",
          "prev_hash", "hash")


def campaign_genesis(campaign_id: str) -> str:
    """The prev_hash of a campaign ledger's first entry (binds the chain to the campaign)."""
    return hashlib.sha256(f"uav-crowd campaign {campaign_id}".encode()).hexdigest()


def _canonical(obj: dict) -> bytes:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False).encode()


def entry_hash(entry: dict) -> str:
    return hashlib.sha256(_canonical({k: v for k, v in entry.items() if k != "hash"})).hexdigest()


@dataclass(frozen=True)
class VerifyReport:
    ok: bool
    entries: int
    bad_line: Optional[int] = None   # 1-based line number of the first bad entry
    bad_seq: Optional[int] = None    # the seq that line carries (None if unreadable)
    reason: str = ""

    def __str__(self) -> str:
        if self.ok:
            return f"OK: {self.entries} entries"
        return f"BAD: line {self.bad_line} (seq {self.bad_seq}): {self.reason}"


def _head_path(path: str) -> str:
    return path + ".head"


def verify(path: str, genesis: str = GENESIS) -> VerifyReport:
    """Check the whole chain of a ledger file (from `genesis`); report the first bad entry."""
    prev, count = genesis, 0
    with open(path, "r", encoding="utf-8") as fh:
        for lineno, line in enumerate(fh, start=1):
            try:
                entry = json.loads(line)
                if not isinstance(entry, dict) or set(entry) != set(FIELDS):
                    raise ValueError("fields")
            except ValueError:
                return VerifyReport(False, count, lineno, None, "unreadable entry")
            seq = entry["seq"]
            if entry["hash"] != entry_hash(entry):
                return VerifyReport(False, count, lineno, seq, "entry edited (hash mismatch)")
            if count == 0 and entry["prev_hash"] != genesis:
                return VerifyReport(False, count, lineno, seq,
                                    "another campaign's ledger, or one written under another operator secret "
                                    "(first prev_hash is not this campaign's genesis)")
            if entry["prev_hash"] != prev:
                return VerifyReport(False, count, lineno, seq,
                                    "chain broken (prev_hash mismatch: entry removed, inserted or reordered before it)")
            if seq != count:
                return VerifyReport(False, count, lineno, seq, f"seq {seq}, expected {count}")
            prev, count = entry["hash"], count + 1
    head = _head_path(path)
    if os.path.exists(head):
        with open(head, "r", encoding="utf-8") as fh:
            try:
                h = json.load(fh)
                h_count, h_hash = int(h["count"]), str(h["last_hash"])
            except (ValueError, KeyError, TypeError):
                return VerifyReport(False, count, None, None, "head file unreadable")
        if h_count != count or h_hash != prev:
            return VerifyReport(False, count, count + 1, count,
                                f"truncated: head records {h_count} entries, file has {count}")
    return VerifyReport(True, count)


class Ledger:
    """Appends entries to the record; resumes an existing file after verifying it."""

    def __init__(self, path: str, genesis: str = GENESIS):
        self.path = path
        self.count, self.last_hash = 0, genesis
        if os.path.exists(path):
            rep = verify(path, genesis)
            if not rep.ok:
                raise ValueError(f"ledger {path} fails verification: {rep}")
            with open(path, "r", encoding="utf-8") as fh:
                for line in fh:
                    self.last_hash = json.loads(line)["hash"]
                    self.count += 1

    def entries(self) -> list:
        """Every entry, in order (verified when the ledger was opened)."""
        if not os.path.exists(self.path):
            return []
        with open(self.path, "r", encoding="utf-8") as fh:
            return [json.loads(line) for line in fh]

    def reps(self) -> dict:
        """uav -> (rep_i of its last entry, its number of entries): what a restarted
        orchestrator resumes from."""
        out = {}
        for e in self.entries():
            out[e["uav"]] = (float(e["rep"]), out.get(e["uav"], (0.0, 0))[1] + 1)
        return out

    def append(self, *, uav: str, task: str, time: float, rep: float, contribution: float,
               payment: float, goal=None, delivered=None) -> dict:
        """Add one (rep_i, C_i, R_i) record, chained to the previous one."""
        entry = {"seq": self.count, "time": float(time), "uav": uav, "task": task,
                 "rep": float(rep), "contribution": float(contribution),
                 "payment": float(payment), "prev_hash": self.last_hash,
                 "goal": None if goal is None else [int(v) for v in goal],
                 "delivered": None if delivered is None else bool(delivered)}
        entry["hash"] = entry_hash(entry)
        with open(self.path, "a", encoding="utf-8") as fh:
            fh.write(json.dumps(entry, sort_keys=True, separators=(",", ":")) + "\n")
        self.count += 1
        self.last_hash = entry["hash"]
        tmp = _head_path(self.path) + ".tmp"
        with open(tmp, "w", encoding="utf-8") as fh:
            json.dump({"count": self.count, "last_hash": self.last_hash}, fh)
        os.replace(tmp, _head_path(self.path))
        return entry
