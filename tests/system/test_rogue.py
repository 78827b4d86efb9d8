"""A rogue participant cannot change an outcome (issue 14): a process without keys, and one
holding uav_1's key, spoof every topic, forge ticks, maps and episode ends, replay an earlier
recording of the same keystore, flood, and serve a second planner or orchestrator. The metrics
table equals a clean run's of the same seed (the second planner: its routes are refused and
counted, the agents fall back; the second orchestrator: its replies are refused and counted, the
clients wait for the orchestrator's), every node stays up, the recording holds every node's
final counters, and no private key reaches the output or recording."""
from __future__ import annotations

import collections
import os
import re
import sys

import pytest

from launched import LAPSES, PATIENT, TICK_WAIT, Launched
from uav_crowd_bringup.keystore_cli import create_system_keystore
from uav_crowd_common.refusal_columns import SEPARATOR
from uav_crowd_common.security.guard import REASONS
from uav_crowd_common.security.policy import REFUSALS

HERE = os.path.dirname(__file__)
# the planner always answers (as in the parity tests): an outcome then depends on what the
# messages say, not on how long a loaded machine takes to plan
ARGS = ("--uavs", "2", "--episodes", "3", "--seed", "5", "--no-viz")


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


def _table(text: str, refusals: bool = False) -> list:
    """The world's metrics table (header, one row per episode, mean): its metric columns, or
    (`refusals`) its refusal columns."""
    lines = [re.sub(r"^\[world\] ", "", line) for line in text.splitlines()]
    start = next(i for i, line in enumerate(lines) if line.strip().startswith("Success"))
    end = next(i for i in range(start, len(lines)) if lines[i].startswith("mean"))
    return [line.split(SEPARATOR)[1 if refusals else 0] for line in lines[start:end + 1]]


def _refusal_columns(text: str) -> dict:
    """{reason: [count of each episode]} from the metrics table's refusal columns."""
    head, *rows = _table(text, refusals=True)
    cols = [[int(v) for v in row.split()] for row in rows[:-1]]   # the mean row left out
    return {r: [c[i] for c in cols] for i, r in enumerate(head.split())}


def _recorded_refusals(path: str) -> dict:
    """{node: {reason: count}}: each node's last counters on /security/refusals in a recording."""
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message

    from uav_crowd_msgs.msg import SecurityCounters

    last = {}
    with open(path, "rb") as f:
        for _s, _c, m in make_reader(f).iter_messages(topics=[REFUSALS]):
            msg = deserialize_message(m.data, SecurityCounters)
            last[msg.node] = dict(zip(msg.reasons, msg.counts))
    return last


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
    text = _finish(_launch(keystore, str(d / "clean.mcap"), *PATIENT))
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
        infra = _launch(keystore, str(d / f"{name}.mcap"), "--force", "--nodes", "world,orchestrator,planner",
                        *TICK_WAIT)
        assert rogue.until(lambda: rogue.find("^rogue: sees "), 30.0), rogue.text() + infra.text()
        agents = _launch(keystore, str(d / f"{name}-agents.mcap"), "--nodes", "agents", *PATIENT)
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
    for what in ("episode_done spoofed", "actions spoofed", "uav_1's own action aimed outside the grid",
                 "tick and map forged", "recording replayed"):
        assert f"rogue: {what}" in text
    assert _table(text) == _table(clean_text)
    # and nothing it sent replaced an authentic message unseen: no route refused (the planner
    # once lost an episode's map to its forged ones, and an equal table hid it), no answer lost
    said = (*LAPSES, "no route (", "no answer from")
    lapses = [line for line in text.splitlines() if any(w in line for w in said)]
    assert not lapses, "\n".join(lapses[:10])
    world, orch = _refused(text, "world"), _refused(text, "orchestrator")
    assert world["unsigned"] > 0 and world["not_permitted"] > 0 and world["replayed"] > 0, world
    assert world["out_of_range"] > 0, world
    columns = _refusal_columns(text)   # the metrics table counts them too, one column per reason
    assert list(columns) == list(REASONS) and sum(columns["unsigned"]) > 0, columns
    # and so does the recording: the last counters there of each node of the world's launch are
    # the final ones it printed (the world closes the recording once each node has sent its last
    # change, its own last); the agents' launch outlives the recording, so for them a prefix (a
    # rogue they find late, at their last graph look, is counted after it closed)
    recorded = _recorded_refusals(str(d / "attacked.mcap"))
    assert recorded["world"]["unsigned"] > 0 and {"world", "orchestrator", "uav_0", "uav_1"} <= set(recorded)
    for node, counts in recorded.items():
        final = _refused(text, node)
        if node.startswith("uav_"):
            assert all(n <= final[reason] for reason, n in counts.items()), (node, counts, final)
        else:
            assert {r: n for r, n in counts.items() if n} == dict(final), (node, counts, final)
    assert orch["unsigned"] > 0 and orch["bad_signature"] > 0 and orch["foreign_endpoint"] > 0, orch
    assert _refused(text, "uav_0")["unsigned"] > 0, text[-3000:]
    assert re.search(r"node 'rogue' is publishing or serving", text)


def test_a_second_planner_is_never_followed(clean):
    text = _with_rogue(clean, "planner", "planner")
    assert "rogue: bogus route served" in text
    refused = [_refused(text, f"uav_{i}") for i in range(2)]
    assert sum(r["unsigned"] for r in refused) > 0, text[-4000:]
    # each refused reply is a fallback (the policy alone), counted as one
    fallbacks = re.findall(r"^\[uav_\d\] uav_\d stats: .*planner_fallbacks (\d+)", text, re.M)
    assert sum(map(int, fallbacks)) == sum(r["unsigned"] for r in refused), (fallbacks, refused)
    assert re.search(r"node 'rogue_planner' is publishing or serving /planner/plan_route", text)


def test_a_second_orchestrator_is_never_followed(clean):
    """Its replies to registrations and tasks (unsigned, uav_1's, forged) are refused and counted
    where they come first (mostly: it answers at once); each client waits for the orchestrator's."""
    keystore, _, clean_text, _ = clean
    text = _with_rogue(clean, "orchestrator", "orchestrator", keystore)
    # (the world's tasks reach it; an agent may find the orchestrator before it, and register)
    assert "rogue: /orchestrator/submit_task reply served unsigned" in text, text[-4000:]
    assert _table(text) == _table(clean_text)
    refused = [_refused(text, n) for n in ("world", "uav_0", "uav_1")]
    assert sum(r[k] for r in refused for k in ("unsigned", "not_permitted", "bad_signature")) > 0, refused
    assert re.search(r"node 'rogue_orchestrator' is publishing or serving /orchestrator/", text)
    assert "registration of" not in text and "task refused" not in text and "the task is lost" not in text


def test_a_clean_run_refuses_nothing_and_says_so_in_its_table_and_recording(clean):
    _, record, text, _ = clean
    columns = _refusal_columns(text)
    assert list(columns) == list(REASONS) and len(columns["unsigned"]) == 3, columns
    # not even counters a node sent before the world started (sealed before the world's guard:
    # stale): each node sends its counters again, sealed anew, once the world listens
    assert not re.findall(r"refused \((\w+)\): (\S+):", text)
    assert all(sum(counts) == 0 for counts in columns.values()), columns
    recorded = _recorded_refusals(record)
    assert {"world", "orchestrator", "planner", "uav_0", "uav_1"} <= set(recorded), recorded
    assert all(n == 0 for c in recorded.values() for n in c.values()), recorded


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
        secrets += [v for k in (*ks.mac_keys().values(), *ks.tag_keys().values()) for v in (k, k.hex().encode())]
        for s in secrets:
            assert s not in blob and s.decode("latin-1") not in text, ident
