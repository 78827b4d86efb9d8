"""Fixtures of the orchestrator node tests."""
import pytest


@pytest.fixture
def make_rig(ros_context, spin_until):
    """make_rig(RigClass, **params): a rig on this test's context, closed after the test."""
    made = []

    def make(cls, **params):
        made.append(cls(ros_context, spin_until, **params))
        return made[-1]
    yield make
    for r in made:
        r.close()
