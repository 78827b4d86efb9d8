"""The installed `ledger_verify` executable: exit 0 and OK on a good record, 1 naming the entry on a tampered one."""
import json
import os
import subprocess

from edge_orchestrator.core.ledger import Ledger
from uav_crowd_bringup.launcher import find_executable


def test_installed_ledger_verify_on_good_and_tampered_file(tmp_path):
    exe = find_executable("edge_orchestrator", "ledger_verify")
    path = tmp_path / "L.jsonl"
    led = Ledger(str(path))
    for k in range(4):
        led.append(uav=f"u{k}", task=f"t{k}", time=float(k), rep=0.5, contribution=1.0, payment=1.0)
    good = subprocess.run([str(exe), str(path)], capture_output=True, text=True, timeout=60,
                          env=os.environ)
    assert good.returncode == 0 and good.stdout.startswith("OK: 4 entries"), good
    lines = path.read_text().splitlines()
    entry = json.loads(lines[1]); entry["payment"] = 50.0
    lines[1] = json.dumps(entry)
    path.write_text("".join(x + "\n" for x in lines))
    bad = subprocess.run([str(exe), str(path)], capture_output=True, text=True, timeout=60,
                         env=os.environ)
    assert bad.returncode == 1 and "line 2" in bad.stdout, bad
