"""A rogue participant cannot change an outcome (issue 14): a process without keys, and one
holding uav_1's key, spoof every topic, forge ticks, maps and episode ends, replay an earlier
recording of the same keystore, flood, and serve a second planner. The metrics table equals a
clean run's of the same seed (the second planner: its routes are refused and counted, the
agents fall back), every node stays up, and no private key reaches the output or recording."""
from __future__ import annotations

import collections
import os
import re
import sys

import pytest

from launched import Launched
from uav_crowd_bringup.keystore_cli import create_system_keystore

HERE = os.path.dirname(__file__)
# the planner always answers (as in the parity tests): an outcome then depends on what the
# messages say, not on how long a loaded machine takes to plan
ARGS = ("--uavs", "2", "--episodes", "3", "--seed", "5", "--no-viz")
PLANNER_WAIT = ("--param", "all:planner_timeout_s=30")   # for a launch with the agents


def _launch(keystore: str, record: str, *extra: str) -> Launched:
    from conftest import TEST_DOMAIN_ID

    return Launched([sys.executable, "-m", "uav_crowd_bringup.launcher", "--domain-id", str(TEST_DOMAIN_ID),
                     "--keystore", keystore, "--record", record, *ARGS, *extra], _env())


def _env() -> dict:
    from conftest import TEST_DOMAIN_ID

    return {**os.environ, "ROS_DOMAIN_ID": str(TEST_DOMAIN_ID), "PYTHONUNBUFFERED": "1"}


def _finish(run: Launched, timeout_s: float = 240.0) -> str:
    try:
        run.proc.wait(timeout=timeout_s)
    except Exception:
        run.stop()
        pytest.fail("the launch did not finish:\n" + run.text()[-5000:])
    run.until(lambda: not run._reader.is_alive(), 5.0)
    assert run.proc.returncode == 0, run.text()[-5000:]
    return run.text()


def _table(text: str) -> list:
    """The world's metrics table (header, one row per episode, mean)."""
    lines = [re.sub(r"^\[world\] ", "", line) for line in text.splitlines()]
    start = next(i for i, line in enumerate(lines) if line.strip().startswith("Success"))
    end = next(i for i in range(start, len(lines)) if lines[i].startswith("mean"))
    table = lines[start:end + 1]
    return table


def _refused(text: str, node: str) -> collections.Counter:
    """The node's refusal counters, from the line SecureNode.report prints at its shutdown."""
    found = re.findall(rf"^\[{node}\] {node} refused messages: (.*)$", text, re.M)
    assert found, f"no refusal line of {node}:\n" + text[-3000:]
    return collections.Counter({k: int(v) for k, v in (p.rsplit(" ", 1) for p in found[-1].split(", ")
                                                        if p != "none")})


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    d = tmp_path_factory.mktemp("rogue")
    keystore = str(d / "keystore")
    create_system_keystore(keystore, 2)
    text = _finish(_launch(keystore, str(d / "clean.mcap"), *PLANNER_WAIT))
    return keystore, str(d / "clean.mcap"), text, d


def _with_rogue(clean, name: str, *rogue_args: str) -> str:
    """The launch split in two (infrastructure, then agents) around the rogue: the agents, and
    so the first tick, start once the rogue sees the world (or the planner), so what it does
    does not depend on how fast discovery is."""
    keystore, _, _, d = clean
    rogue = Launched([sys.executable, os.path.join(HERE, "rogue.py"), *rogue_args], _env())
    infra = agents = None
    try:
        assert rogue.until(lambda: rogue.find("^rogue: up"), 30.0), rogue.text()
        infra = _launch(keystore, str(d / f"{name}.mcap"), "--force", "--nodes", "world,orchestrator,planner")
        assert rogue.until(lambda: rogue.find("^rogue: sees "), 30.0), rogue.text() + infra.text()
        agents = _launch(keystore, str(d / f"{name}-agents.mcap"), "--nodes", "agents", *PLANNER_WAIT)
        text = _finish(infra)
        agents.stop()   # agents of a split launch wait for more episodes until stopped
        text += "\n" + agents.text()
        assert rogue.proc.poll() is None, "the rogue itself died:\n" + rogue.text()
    finally:
        for run in (agents, infra, rogue):
            if run is not None:
                run.stop()
    return text + "\n" + rogue.text()


def test_a_rogue_without_keys_or_with_a_uav_key_changes_no_outcome(clean):
    keystore, record, clean_text, d = clean
    text = _with_rogue(clean, "attacked", "attack", keystore, record)
    for what in ("episode_done spoofed", "actions spoofed", "tick and map forged", "recording replayed"):
        assert f"rogue: {what}" in text
    assert _table(text) == _table(clean_text)
    world, orch = _refused(text, "world"), _refused(text, "orchestrator")
    assert world["unsigned"] > 0 and world["not_permitted"] > 0 and world["replayed"] > 0, world
    assert orch["unsigned"] > 0 and orch["bad_signature"] > 0 and orch["foreign_endpoint"] > 0, orch
    assert _refused(text, "uav_0")["unsigned"] > 0, text[-3000:]
    assert re.search(r"node 'rogue' is publishing or serving", text)


def test_a_second_planner_is_never_followed(clean):
    text = _with_rogue(clean, "planner", "planner")
    assert "rogue: bogus route served" in text
    refused = [_refused(text, f"uav_{i}") for i in range(2)]
    assert sum(r["unsigned"] for r in refused) > 0, text[-4000:]
    assert re.search(r"node 'rogue_planner' is publishing or serving /planner/plan_route", text)


def test_no_private_key_reaches_the_output_or_the_recording(clean):
    from cryptography.hazmat.primitives import serialization

    from edge_orchestrator.core.enrolment import credential_from, secret_from
    from uav_crowd_common.security.keystore import Keystore

    keystore, record, text, _ = clean
    blob = open(record, "rb").read()
    for ident in ("world", "orchestrator", "planner", "uav_0", "uav_1"):
        ks = Keystore(keystore, ident)
        raw = ks.identity().key.private_bytes(serialization.Encoding.Raw, serialization.PrivateFormat.Raw,
                                              serialization.NoEncryption())
        secrets = [raw, raw.hex().encode(), open(os.path.join(ks.enclave_dir, "key.pem"), "rb").read()[30:80]]
        cred = credential_from(ks)
        if cred is not None:
            secrets += [cred.message_key, cred.message_key.hex().encode()]
        if ident == "orchestrator":
            secrets.append(secret_from(ks))
        secrets += [v for k in ks.mac_keys().values() for v in (k, k.hex().encode())]
        for s in secrets:
            assert s not in blob and s.decode("latin-1") not in text, ident
