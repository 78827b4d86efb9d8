"""DropoutMonitor: deadlines, single report per drop, return on heartbeat."""
import pytest

from edge_orchestrator.core.dropout import DropoutMonitor


def test_deadline_drop_and_return():
    mon = DropoutMonitor(deadline=2.0)
    mon.watch("a", 0.0)
    mon.watch("b", 0.0)
    assert mon.check_deadlines(2.0) == []           # not longer than the deadline yet
    assert mon.on_heartbeat("a", 1.5) is False
    assert mon.check_deadlines(2.5) == ["b"]
    assert mon.check_deadlines(9.0) == ["a"]         # b is reported once only
    assert mon.is_dropped("a") and mon.is_dropped("b")
    assert mon.on_heartbeat("b", 9.5) is True and not mon.is_dropped("b")
    with pytest.raises(KeyError):
        mon.on_heartbeat("zzz", 1.0)
    with pytest.raises(ValueError):
        DropoutMonitor(deadline=float("nan"))
