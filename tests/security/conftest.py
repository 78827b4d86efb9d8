"""Fixtures of the security tests."""
from __future__ import annotations

import pytest

from uav_crowd_common.security import guard as guard_module


@pytest.fixture()
def verifies(monkeypatch):
    """The signatures the guards verify with Ed25519 during a test, in order."""
    calls = []
    real = guard_module.keys.verify

    def counted(public, signature, data):
        calls.append(signature)
        return real(public, signature, data)

    monkeypatch.setattr(guard_module.keys, "verify", counted)
    return calls
