"""The reliability record L: every kind of tampering is caught and named."""
import json

import pytest

from edge_orchestrator import ledger_cli
from edge_orchestrator.core.ledger import Ledger, verify


def _write(path, n=5):
    led = Ledger(str(path))
    for k in range(n):
        led.append(uav=f"u{k % 2}", task=f"t{k}", time=float(k), rep=0.5 + k / 100,
                   contribution=1.0 + k, payment=2.0 + k)
    return path.read_text().splitlines()


def _put(path, lines):
    path.write_text("".join(line + "\n" for line in lines))


def test_clean_ledger_verifies_and_resumes(tmp_path, capsys):
    p = tmp_path / "L.jsonl"
    _write(p, 3)
    assert verify(str(p)).ok and verify(str(p)).entries == 3
    Ledger(str(p)).append(uav="u9", task="t9", time=9.0, rep=0.1, contribution=0.0, payment=1.0)
    assert verify(str(p)).entries == 4
    assert ledger_cli.main([str(p)]) == 0
    assert capsys.readouterr().out.startswith("OK: 4 entries")


def test_edit_detected(tmp_path):
    p = tmp_path / "L.jsonl"
    lines = _write(p)
    e = json.loads(lines[2]); e["payment"] = 99.0
    lines[2] = json.dumps(e)
    _put(p, lines)
    rep = verify(str(p))
    assert not rep.ok and rep.bad_line == 3 and rep.bad_seq == 2 and "edited" in rep.reason


def test_edit_with_recomputed_hash_detected_at_next(tmp_path):
    from edge_orchestrator.core.ledger import entry_hash
    p = tmp_path / "L.jsonl"
    lines = _write(p)
    e = json.loads(lines[1]); e["rep"] = 1.0; e["hash"] = entry_hash(e)
    lines[1] = json.dumps(e)
    _put(p, lines)
    rep = verify(str(p))
    assert not rep.ok and rep.bad_line == 3 and rep.bad_seq == 2


def test_remove_detected(tmp_path):
    p = tmp_path / "L.jsonl"
    lines = _write(p)
    _put(p, lines[:2] + lines[3:])
    rep = verify(str(p))
    assert not rep.ok and rep.bad_line == 3 and rep.bad_seq == 3 and "chain" in rep.reason


def test_remove_last_detected_by_head(tmp_path):
    p = tmp_path / "L.jsonl"
    lines = _write(p)
    _put(p, lines[:-1])
    rep = verify(str(p))
    assert not rep.ok and "truncated" in rep.reason and rep.bad_line == 5


def test_reorder_detected(tmp_path):
    p = tmp_path / "L.jsonl"
    lines = _write(p)
    lines[1], lines[2] = lines[2], lines[1]
    _put(p, lines)
    rep = verify(str(p))
    assert not rep.ok and rep.bad_line == 2 and rep.bad_seq == 2


def test_insert_detected(tmp_path, capsys):
    p = tmp_path / "L.jsonl"
    lines = _write(p)
    _put(p, lines[:2] + [lines[1]] + lines[2:])   # a duplicated (replayed) entry
    rep = verify(str(p))
    assert not rep.ok and rep.bad_line == 3 and rep.bad_seq == 1
    assert ledger_cli.main([str(p)]) == 1
    assert "line 3 (seq 1)" in capsys.readouterr().out


def test_garbage_line_and_resume_refused(tmp_path):
    p = tmp_path / "L.jsonl"
    lines = _write(p)
    _put(p, lines[:1] + ["{not json"] + lines[1:])
    rep = verify(str(p))
    assert not rep.ok and rep.bad_line == 2 and rep.bad_seq is None
    with pytest.raises(ValueError):
        Ledger(str(p))


def test_cli_missing_file(tmp_path):
    assert ledger_cli.main([str(tmp_path / "nope.jsonl")]) == 2
