"""docker/compose.yaml and tools/compose_run.py, without a container engine: one service per
role, each given only its own keys read-only, host networking with the domain id and the
discovery range from the environment, and the podman commands the driver makes of them."""
from __future__ import annotations

import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))

import compose_run  # noqa: E402
from uav_crowd_bringup import service  # noqa: E402

ENV = {"ROS_DOMAIN_ID": "77", "UAV_CROWD_KEYS": "/srv/keys", "UAV_CROWD_UAVS": "8"}


@pytest.fixture(scope="module")
def doc():
    return compose_run.load(env=ENV)


def test_one_service_per_role_running_that_role(doc):
    assert set(doc["services"]) == set(service.ROLES)
    for name, svc in doc["services"].items():
        assert svc["command"][0] == name and svc["image"] == "uav-crowd:latest"
        assert svc["network_mode"] == "host"


def test_the_environment_sets_domain_discovery_and_the_launch(doc):
    env = doc["services"]["world"]["environment"]
    assert env["ROS_DOMAIN_ID"] == "77" and env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert env["UAV_CROWD_UAVS"] == "8" and env["UAV_CROWD_SEED"] == "0"
    assert compose_run.load(env={})["services"]["agents"]["environment"]["ROS_DOMAIN_ID"] == "42"


def test_each_role_mounts_only_its_own_secret_read_only(doc):
    for name in doc["services"]:
        args = compose_run.run_args(doc, name, "p")
        mounts = [args[i + 1] for i, a in enumerate(args) if a == "-v" and "/run/secrets/" in args[i + 1]]
        if service.ROLES[name].keys:
            assert mounts == [f"/srv/keys/{name}:/run/secrets/keystore:ro"], (name, mounts)
        else:
            assert mounts == [], name


def test_only_the_writers_mount_the_recordings_volume(doc):
    for name in doc["services"]:
        args = compose_run.run_args(doc, name, "p")
        data = [args[i + 1] for i, a in enumerate(args) if a == "-v" and args[i + 1].endswith(":/data")]
        assert data == (["p_recordings:/data"] if service.ROLES[name].writes else []), name


def test_another_network_drops_the_shared_ipc_and_overrides_apply(doc):
    args = compose_run.run_args(doc, "agents", "p", network="ns:/run/netns/b",
                                env={"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"})
    assert args[args.index("--network") + 1] == "ns:/run/netns/b" and "--ipc" not in args
    assert "ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET" in args
    assert args[-4:] == ["uav-crowd:latest", "agents", "--agents-per-process", "auto"]
    assert compose_run.run_args(doc, "world", "p")[compose_run.run_args(doc, "world", "p").index("--ipc") + 1] == "host"


@pytest.mark.parametrize("text, want", [("${A:-x}", "1"), ("${B:-x}", "x"), ("${B-y}", "y"),
                                        ("$A/$$", "1/$"), ("${E:-d}", "d"), ("${A}", "1")])
def test_interpolation_follows_compose(text, want):
    assert compose_run.interpolate(text, {"A": "1", "E": ""}) == want


def _specs(*argv):
    import argparse

    from uav_crowd_bringup.system import add_system_arguments, system_specs

    parser = argparse.ArgumentParser()
    add_system_arguments(parser)
    return system_specs(parser.parse_args(list(argv)))


def test_the_viz_container_starts_the_viz_alone_and_the_world_container_none():
    assert [s.name for s in _specs("--nodes", "viz", "--uavs", "2")] == ["viz"]
    world = _specs(*service.launch_argv("world", ["--uavs", "2"], {}, "/k")[:5], "--uavs", "2")
    assert [s.name for s in world] == ["world"]
    assert world[0].parameters["wait_for_viz"] is True   # the viz runs elsewhere; still awaited
    assert [s.name for s in _specs("--nodes", "world", "--uavs", "2")] == ["world", "viz"]
    assert _specs("--nodes", "viz", "--no-viz") == []


def test_the_dockerfile_puts_dependencies_before_sources_and_ships_no_compilers():
    text = (ROOT / "docker" / "Dockerfile").read_text()
    lines = [line.strip() for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    assert lines[0] == "ARG BASE=debian:bookworm"
    stages = [i for i, line in enumerate(lines) if line.startswith("FROM ")]
    assert [lines[i] for i in stages] == ["FROM ${BASE} AS deps", "FROM deps AS build", "FROM deps"]
    at = {key: next(i for i, line in enumerate(lines) if line.startswith(key)) for key in
          ("COPY requirements.txt", "RUN tools/bootstrap.sh --venv-only", "COPY src/uav_crowd_msgs", "COPY src src")}
    assert at["COPY requirements.txt"] < at["RUN tools/bootstrap.sh --venv-only"] < at["COPY src/uav_crowd_msgs"] < at["COPY src src"]
    deps, final = " ".join(lines[:stages[1]]), " ".join(lines[stages[2]:])
    for tool in ("gcc=", "g++=", "cmake=", "make=", "-dev="):   # apt's pinned packages
        assert tool not in deps and tool not in final, tool   # only the build stage has them
    assert "gcc=" in " ".join(lines[stages[1]:stages[2]])
    assert "USER uav" in final and "useradd --create-home --uid 1000" in final
    ignored = (ROOT / ".dockerignore").read_text().split()
    assert "*" in ignored and "!src/" in ignored and not any(p.startswith(("!.venv", "!build", "!install", "!recordings", "!.git")) for p in ignored)
