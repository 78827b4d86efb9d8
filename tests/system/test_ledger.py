"""The default system writes its reliability ledger: one hash-chained record L across the
episodes of a launch, beside the recording, and a later launch appends to it."""
from __future__ import annotations

import argparse
import json
import subprocess
import sys

import pytest

from edge_orchestrator.core.ledger import verify
from sim_world.recording.replay import iter_messages
from uav_crowd_bringup.system import ledger_path
from uav_crowd_common import names


def _launch(tmp_path, domain_id, bag, *extra):
    cmd = [sys.executable, "-m", "uav_crowd_bringup.launcher", "--uavs", "3", "--episodes", "3",
           "--seed", "4", "--domain-id", str(domain_id), "--record", str(bag), *extra]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
    assert run.returncode == 0, run.stdout[-4000:]


def _entries(path):
    with open(path, encoding="utf-8") as fh:
        return [json.loads(line) for line in fh]


def test_the_ledger_goes_beside_the_recording_unless_told():
    args = argparse.Namespace(record="runs/a.mcap", ledger=None)
    assert ledger_path(args) == "runs/a.ledger.jsonl"
    assert ledger_path(argparse.Namespace(record="", ledger=None)) == ""
    assert ledger_path(argparse.Namespace(record="runs/a.mcap", ledger="none")) == ""
    assert ledger_path(argparse.Namespace(record="", ledger="l.jsonl")) == "l.jsonl"


@pytest.mark.slow
def test_a_launch_writes_one_chain_over_its_episodes_and_the_next_appends(tmp_path):
    from conftest import TEST_DOMAIN_ID

    bag = tmp_path / "run.mcap"
    _launch(tmp_path, TEST_DOMAIN_ID, bag)
    ledger = tmp_path / "run.ledger.jsonl"
    report = verify(str(ledger))
    assert report.ok and report.entries > 0, report
    entries = _entries(ledger)
    # every payment the episodes published is one settlement in the chain, in order
    paid = [(r.uav_id, r.task_id, r.payment)
            for _t, _type, msg, _ in iter_messages(str(bag), [names.ORCH_PAYMENTS]) for r in msg.records]
    assert sorted((e["uav"], e["task"]) for e in entries) == sorted((u, t) for u, t, _ in paid)
    assert sum(e["payment"] for e in entries) == pytest.approx(sum(p for *_, p in paid))
    first = len(entries)
    _launch(tmp_path, TEST_DOMAIN_ID, tmp_path / "again.mcap", "--ledger", str(ledger))
    again = verify(str(ledger))
    assert again.ok and again.entries > first
    assert _entries(ledger)[:first] == entries
