"""Fixtures shared by the ROS-facing tests: a domain id of this run's own, private contexts."""
from __future__ import annotations

import os
import time

import pytest

# Every process this test run starts keeps to loopback and to a domain of its own.
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
TEST_DOMAIN_ID = int(os.environ.get("UAV_CROWD_TEST_DOMAIN_ID", 101 + os.getpid() % 100))
os.environ["ROS_DOMAIN_ID"] = str(TEST_DOMAIN_ID)
# The operator secret of this run's participants (HMAC credentials), as the launcher makes one.
os.environ.setdefault("UAV_CROWD_SECRET", os.urandom(32).hex())


@pytest.fixture
def ros_context():
    """A private rclpy Context on this run's domain; fails (never skips) if ROS cannot start."""
    import rclpy

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=TEST_DOMAIN_ID)
    yield context
    context.try_shutdown()


def _spin_until(executor, predicate, timeout_s: float = 10.0, step_s: float = 0.01) -> bool:
    """Spin `executor` until `predicate()` holds or the timeout passes; returns predicate()."""
    deadline = time.monotonic() + timeout_s
    while not predicate() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=step_s)
    return predicate()


@pytest.fixture
def spin_until():
    return _spin_until


@pytest.fixture
def make_rig(ros_context, spin_until):
    """make_rig(RigClass, **params): a node test rig on this test's context, closed after it."""
    made = []

    def make(cls, **params):
        made.append(cls(ros_context, spin_until, **params))
        return made[-1]
    yield make
    for r in made:
        r.close()
