"""The container entry point's checks (uav_crowd_bringup.service) and `keystore split`: a
service given no secret, another role's keys, keys it cannot read, or a data volume it cannot
write exits at once with one line naming it. No container engine needed: the checks are plain
Python, run here on folders shaped as the containers see them."""
from __future__ import annotations

import os
import shutil
import tempfile

import pytest

from uav_crowd_bringup import service
from uav_crowd_bringup.keystore_cli import create_system_keystore, main as keystore_main, split_keystore

N_UAVS = 3
NOBODY = 65534


@pytest.fixture(scope="module")
def secrets(tmp_path_factory):
    base = tmp_path_factory.mktemp("secrets")
    create_system_keystore(str(base / "all"), N_UAVS)
    return str(base / "all"), split_keystore(str(base / "all"), str(base / "keys"), N_UAVS)


def _env(secret: str, data: str = "") -> dict:
    return {"UAV_CROWD_SECRET_DIR": secret, "UAV_CROWD_DATA": data or tempfile.mkdtemp()}


def _as_user(check, *args):
    """check(*args) as a user that is not the files' owner: as root (who may read and write
    anywhere) with the effective uid of nobody for the call; otherwise as this user."""
    if os.geteuid() != 0:
        return check(*args)
    os.seteuid(NOBODY)
    try:
        return check(*args)
    finally:
        os.seteuid(0)


def _open_folder() -> str:
    """A fresh folder every user can reach (tmp_path's parents are owner-only)."""
    base = tempfile.mkdtemp(dir="/var/tmp")
    os.chmod(base, 0o755)
    return base


def test_split_gives_each_role_only_its_enclaves_and_never_the_root_key(secrets):
    _, split = secrets
    held = {role: sorted(os.listdir(os.path.join(path, "enclaves"))) for role, path in split.items()}
    assert held == {"world": ["world"], "orchestrator": ["orchestrator"], "planner": ["planner"],
                    "agents": ["uav_0", "uav_1", "uav_2"]}
    for path in split.values():
        assert not os.path.exists(os.path.join(path, "operator"))
        assert os.path.isfile(os.path.join(path, "public", "identities.sig"))
        assert os.stat(os.path.join(path, "policy.json")).st_size > 0


def test_split_refuses_a_folder_in_use(secrets, tmp_path, capsys):
    everything, _ = secrets
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "old").write_text("kept")
    assert keystore_main(["split", everything, str(tmp_path / "out"), "--uavs", str(N_UAVS)]) == 2
    assert "exists and is not empty" in capsys.readouterr().err
    assert (tmp_path / "out" / "old").read_text() == "kept"


@pytest.mark.parametrize("role", ["world", "orchestrator", "planner", "agents"])
def test_every_role_starts_with_its_own_secret(secrets, role):
    _, split = secrets
    args = service.launch_argv(role, ["--uavs", str(N_UAVS)], {}, split[role])
    assert service.problem(role, args, _env(split[role])) == ""


def test_a_missing_secret_is_named(tmp_path):
    found = service.problem("world", [], _env(str(tmp_path / "absent")))
    assert found.startswith("missing keystore secret:") and "absent" in found


def test_another_roles_keys_are_refused(secrets):
    _, split = secrets
    found = service.problem("world", [], _env(split["orchestrator"]))
    assert "holds orchestrator keys, not the world's" in found
    found = service.problem("orchestrator", ["--uavs", str(N_UAVS)], _env(split["agents"]))
    assert "holds uav_0, uav_1, uav_2 keys, not the orchestrator's" in found


def test_the_whole_keystore_is_refused_as_a_secret(secrets):
    everything, _ = secrets
    found = service.problem("planner", [], _env(everything))
    assert "also holds other roles' keys" in found and "orchestrator" in found


def test_a_fleet_larger_than_its_secret_is_refused(secrets):
    _, split = secrets
    found = service.problem("agents", ["--uavs", str(N_UAVS + 2)], _env(split["agents"]))
    assert found.endswith(f"lacks the keys of uav_3, uav_4 (--uavs {N_UAVS + 2})")


def test_keys_the_service_user_cannot_read_are_named(secrets):
    _, split = secrets
    base = _open_folder()
    try:
        secret = shutil.copytree(split["planner"], os.path.join(base, "planner"))
        for d, _dirs, _files in os.walk(secret):
            os.chmod(d, 0o755)
        os.chmod(os.path.join(secret, "enclaves", "planner", "key.pem"), 0o600)   # as split leaves it
        line = _as_user(service.keystore_problem, "planner", secret, N_UAVS)
        assert "enclaves/planner/key.pem is not readable by uid" in line
    finally:
        shutil.rmtree(base)


def test_a_volume_that_is_not_a_folder_or_not_writable_is_named(secrets, tmp_path):
    _, split = secrets
    plain = tmp_path / "file"
    plain.write_text("")
    assert service.problem("world", [], _env(split["world"], str(plain))).startswith("missing data volume")
    base = _open_folder()
    try:
        data = os.path.join(base, "data")
        os.mkdir(data, 0o555)
        os.chmod(data, 0o555)
        line = _as_user(service.volume_problem, data)
        assert line.startswith(f"data volume {data} is not writable") and os.listdir(data) == []
    finally:
        shutil.rmtree(base)


def test_a_writable_volume_is_left_as_it_was(tmp_path):
    (tmp_path / "demo.mcap").write_bytes(b"recorded")
    assert service.volume_problem(str(tmp_path)) == ""
    assert [p.name for p in tmp_path.iterdir()] == ["demo.mcap"]


def test_roles_without_a_volume_or_keys_skip_those_checks(tmp_path):
    assert service.problem("viz", [], _env(str(tmp_path / "absent"), str(tmp_path / "absent"))) == ""


def test_main_exits_2_with_one_line_and_starts_nothing(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("UAV_CROWD_SECRET_DIR", str(tmp_path / "absent"))
    monkeypatch.setattr(os, "execv", lambda *a: pytest.fail(f"started {a}"))
    assert service.main(["world"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("service world: missing keystore secret")
    assert service.main(["pilot"]) == 2
    assert "unknown role 'pilot'" in capsys.readouterr().err


def test_launch_arguments_come_from_the_role_the_environment_and_the_command():
    env = {"UAV_CROWD_UAVS": "4", "UAV_CROWD_SEED": "7", "UAV_CROWD_LAUNCH_ARGS": "--param 'all:x=a b'"}
    args = service.launch_argv("world", ["--record", "/data/demo.mcap"], env, "/run/secrets/keystore")
    assert args == ["--nodes", "world", "--no-viz", "--param", "world:wait_for_viz=true",
                    "--keystore", "/run/secrets/keystore", "--uavs", "4", "--seed", "7",
                    "--param", "all:x=a b", "--record", "/data/demo.mcap"]
    assert service.launch_argv("viz", [], {}, "/k")[:2] == ["--nodes", "viz"] and "--keystore" not in service.launch_argv("viz", [], {}, "/k")
    assert service.n_uavs_of(args) == 4
