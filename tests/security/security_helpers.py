"""Guards of a throwaway keystore, one per enclave, on a clock the test moves."""
from __future__ import annotations

import os

import pytest

from uav_crowd_bringup.keystore_cli import create_system_keystore
from uav_crowd_common.security import guard as guard_module
from uav_crowd_common.security.guard import Guard
from uav_crowd_common.security.keystore import KEYSTORE_ENV, Keystore


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def guards(path: str, n_uavs: int = 2, clock=None) -> dict:
    create_system_keystore(path, n_uavs)
    out = {}
    for ident in ("world", "orchestrator", "planner", *(f"uav_{i}" for i in range(n_uavs))):
        ks = Keystore(path, ident)
        out[ident] = Guard.of(ks, clock or Clock())
    return out


def sealed(guard: Guard, name: str, msg, bound: bytes = b""):
    """msg sealed as SecureNode.seal does (with a broadcast's per-UAV tags)."""
    from uav_crowd_common.secure_node import seal_with

    return seal_with(guard, name, msg, bound)


def check(guard: Guard, name: str, msg, side: str = "publish", bound: bytes = b""):
    """The refusal's reason, None when admitted."""
    from uav_crowd_common.secure_node import check_seal

    r = check_seal(guard, name, msg, side, bound)
    return None if r is None else r.reason


@pytest.fixture()
def verifies(monkeypatch):
    """The signatures the guards verify with Ed25519 during a test, in order (a fixture: import
    it into the test module)."""
    calls = []
    real = guard_module.keys.verify

    def counted(public, signature, data):
        calls.append(signature)
        return real(public, signature, data)

    monkeypatch.setattr(guard_module.keys, "verify", counted)
    return calls


def secured_nodes(tmp_path_factory, makers: dict):
    """(nodes, guards, context): a throwaway keystore, the test's guards of it, and {name:
    make(context)} made under it (UAV_CROWD_KEYSTORE set while they are made) on a context of
    this run's test domain."""
    import rclpy

    from conftest import TEST_DOMAIN_ID

    path = str(tmp_path_factory.mktemp("ks") / "keystore")
    g = guards(path)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=TEST_DOMAIN_ID)
    old, os.environ[KEYSTORE_ENV] = os.environ.get(KEYSTORE_ENV), path
    try:
        nodes = {name: make(context) for name, make in makers.items()}
    finally:
        os.environ.pop(KEYSTORE_ENV) if old is None else os.environ.__setitem__(KEYSTORE_ENV, old)
    return nodes, g, context


def completed(out):
    """A handler's return: itself, or, for a coroutine (a service rclpy awaits), what it
    returns when it runs to its end without waiting (it must not wait here)."""
    if not hasattr(out, "send"):
        return out
    with pytest.raises(StopIteration) as done:
        out.send(None)
    return done.value.value
