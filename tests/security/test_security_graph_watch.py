"""The graph watch's verdict on an endpoint: a node the policy does not permit is foreign at once;
one that rmw cannot name yet (its participant's node list still on the way: every start-up) only
if it stays unnamed UNKNOWN_LOOKS_S; a name whose unnamed endpoint went away starts afresh."""
from __future__ import annotations

import pytest

from uav_crowd_common import names, secure_node
from uav_crowd_common.graph import UNNAMED
from uav_crowd_common.secure_node import UNKNOWN_LOOKS_S, SecureNode

from security_helpers import guards


class Logger:
    def __init__(self):
        self.lines = []

    def warning(self, text):
        self.lines.append(text)


class Node:
    def __init__(self):
        self.logger = Logger()

    def get_logger(self):
        return self.logger


@pytest.fixture()
def watch(tmp_path, monkeypatch):
    now = [100.0]
    monkeypatch.setattr(secure_node.time, "monotonic", lambda: now[0])
    s = object.__new__(SecureNode)   # the watch's verdict only: no rclpy node
    s.node, s.guard = Node(), guards(str(tmp_path / "ks"), n_uavs=1)["uav_0"]
    s._foreign, s._unknown_since, s._unknown_now = set(), {}, set()
    return s, now


def look(s, *publishers):
    s._unknown_now = set()
    for other in publishers:
        s._foreign_if(other, names.UAV_ACTION, s.guard.policy.rule(names.UAV_ACTION).publish)
    s._unknown_since = {n: t for n, t in s._unknown_since.items() if n in s._unknown_now}


def test_a_node_not_permitted_is_foreign_at_the_first_look(watch):
    s, _ = watch
    look(s, "uav_0", "intruder")
    assert s.guard.counts["foreign_endpoint"] == 1 and "'intruder'" in s.node.logger.lines[0]


def test_an_unnamed_endpoint_is_foreign_only_when_it_stays_unnamed(watch):
    s, now = watch
    look(s, UNNAMED)
    now[0] += UNKNOWN_LOOKS_S / 2
    look(s, UNNAMED)
    assert s.guard.counts["foreign_endpoint"] == 0
    look(s, "uav_0")                       # it was named: a later unnamed one starts afresh
    now[0] += UNKNOWN_LOOKS_S
    look(s, UNNAMED)
    assert s.guard.counts["foreign_endpoint"] == 0
    now[0] += UNKNOWN_LOOKS_S + 1
    look(s, UNNAMED)
    assert s.guard.counts["foreign_endpoint"] == 1
