"""The keystore: layout, file modes, the root's signature, enrolment, the CLI."""
from __future__ import annotations

import json
import os
import stat

import pytest

from edge_orchestrator.core import enrolment
from edge_orchestrator.core.credentials import CredentialAuthority
from uav_crowd_bringup.keystore_cli import create_system_keystore, main
from uav_crowd_common.security.keystore import Keystore
from uav_crowd_common.security.policy import Policy, default_policy


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = str(tmp_path_factory.mktemp("ks") / "keystore")
    create_system_keystore(path, 2)
    return path


def test_layout_and_private_files_are_owner_only(store):
    enclaves = sorted(os.listdir(os.path.join(store, "enclaves")))
    assert enclaves == ["orchestrator", "planner", "uav_0", "uav_1", "world"]
    for ident in enclaves:
        mode = stat.S_IMODE(os.stat(os.path.join(store, "enclaves", ident, "key.pem")).st_mode)
        assert mode == 0o600, (ident, oct(mode))
    assert stat.S_IMODE(os.stat(os.path.join(store, "operator", "root.key")).st_mode) == 0o600


def test_enclaves_read_back_with_roles(store):
    ks = Keystore(store, "uav_1")
    assert ks.identity().role == "uav" and "key" not in repr(ks.identity()).lower().replace("key=", "")
    assert ks.directory().roles == {"world": "world", "orchestrator": "orchestrator",
                                    "planner": "planner", "uav_0": "uav", "uav_1": "uav"}
    with pytest.raises(ValueError, match="no enclave 'uav_7'"):
        Keystore(store, "uav_7")


def test_a_tampered_directory_is_refused(store, tmp_path):
    import shutil

    copy = str(tmp_path / "copy")
    shutil.copytree(store, copy)
    path = os.path.join(copy, "public", "identities.json")
    doc = json.load(open(path))
    doc["identities"]["uav_0"]["role"] = "orchestrator"   # a UAV promoting itself
    open(path, "w").write(json.dumps(doc, sort_keys=True, separators=(",", ":")))
    with pytest.raises(ValueError, match="not signed by the root"):
        Keystore(copy, "world").directory()


def test_enrolment_gives_a_uav_its_own_credential_and_not_the_secret(store):
    uav = Keystore(store, "uav_0")
    assert enrolment.secret_from(uav) is None
    cred = enrolment.credential_from(uav)
    secret = enrolment.secret_from(Keystore(store, "orchestrator"))
    assert CredentialAuthority(secret).verify_token(cred.token, "uav_0") == cred.message_key
    assert enrolment.credential_from(Keystore(store, "world")) is None


def test_policy_round_trips_and_refuses_unknown_keys(tmp_path):
    p = default_policy()
    assert Policy.from_json(p.to_json()).rules == p.rules
    bad = p.to_json()
    bad["rules"]["/world/tick"]["publsh"] = ["uav_0"]
    with pytest.raises(ValueError, match="unknown keys"):
        Policy.from_json(bad)


def test_cli_create_list_and_errors(tmp_path, capsys):
    path = str(tmp_path / "ks")
    assert main(["create", path, "--uavs", "1"]) == 0
    assert main(["list", path]) == 0
    out = capsys.readouterr().out
    assert "uav_0" in out and "/uav/action" in out and "bind uav_id" in out
    assert main(["create", path, "--uavs", "1"]) == 2      # not empty
    assert main(["create", str(tmp_path / "x"), "--uavs", "0"]) == 2
    assert "--uavs: must be >= 1" in capsys.readouterr().err


def _args(**kw):
    import argparse

    base = dict(keystore="", signed=True, nodes="world,orchestrator,planner,agents", uavs=2)
    return argparse.Namespace(**{**base, **kw})


def test_a_launch_is_signed_by_default_with_a_throwaway_keystore(capsys):
    from uav_crowd_bringup.system import system_environment

    env = system_environment({"UAV_CROWD_SECRET": "s" * 32}, _args())
    path = env["UAV_CROWD_KEYSTORE"]
    assert sorted(os.listdir(os.path.join(path, "enclaves")))[-2:] == ["uav_1", "world"]
    assert "throwaway keystore" in capsys.readouterr().out
    assert "UAV_CROWD_KEYSTORE" not in system_environment({}, _args(signed=False))   # the benchmark's switch
    split = system_environment({}, _args(nodes="agents"))
    assert "UAV_CROWD_KEYSTORE" not in split and "unsigned" in capsys.readouterr().out
    assert system_environment({}, _args(keystore=path, nodes="agents"))["UAV_CROWD_KEYSTORE"] == path
    with pytest.raises(SystemExit, match="is not a keystore"):
        system_environment({}, _args(keystore=str(os.path.dirname(path) + "/nowhere")))


def test_make_demo_is_signed_by_default(monkeypatch, tmp_path, capsys):
    """`make demo` (uav_crowd_bringup.demo with no arguments) hands every node a keystore."""
    from uav_crowd_bringup import demo

    started = []

    class Launcher:   # what demo would start, not started
        def __init__(self, specs, env):
            started.append(env)

        def run(self):
            return 1

    monkeypatch.setattr(demo, "Launcher", Launcher)
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("UAV_CROWD_KEYSTORE", raising=False)
    assert demo.main(["--uavs", "2"]) == 1
    path = started[0]["UAV_CROWD_KEYSTORE"]
    assert os.path.isfile(os.path.join(path, "policy.json")) and "uav_1" in os.listdir(os.path.join(path, "enclaves"))
    assert "throwaway keystore" in capsys.readouterr().out
