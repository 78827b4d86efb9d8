"""A wait a user can meet says what it waits for, while it waits."""
from __future__ import annotations

from uav_crowd_common import graph


class FakeNode:
    def __init__(self, seen):
        self.seen, self.logged = seen, []

    def get_node_names(self):
        return self.seen

    def get_logger(self):
        return self

    def info(self, text):
        self.logged.append(text)

    def has_parameter(self, name):
        return name == "discovery_timeout_s"

    def get_parameter(self, name):
        return type("P", (), {"value": 20.0})()


EXPECTED = ["orchestrator", "planner"] + [f"uav_{i}" for i in range(5)]


def test_describe_wait_counts_the_agents_seen():
    text = graph.describe_wait(EXPECTED, ["planner", "uav_2", "uav_3", "uav_4"])
    assert text == "waiting for 5 UAV agents: 2 seen (uav_2, uav_3, uav_4 missing); planner"


def test_waiting_is_reported_at_most_every_interval(monkeypatch):
    clock = iter([0.0, 0.5, 2.5, 3.0])
    monkeypatch.setattr(graph.time, "monotonic", lambda: next(clock))
    node = FakeNode(["orchestrator", "planner", "uav_0", "uav_1"])
    for _ in range(3):
        assert graph.missing_peers(node, EXPECTED) == ["uav_2", "uav_3", "uav_4"]
    assert len(node.logged) == 1, node.logged   # at 2.5 s, not at 0 or 0.5
    assert node.logged[0].startswith("waiting for 5 UAV agents: 2 seen (uav_2, uav_3, uav_4 missing)")
    assert "discovery_timeout_s 20" in node.logged[0]
    node.seen = EXPECTED
    assert graph.missing_peers(node, EXPECTED) == [] and len(node.logged) == 1


class _FirstTick:
    """What WorldNode._report_first_tick reads of the world node while tick 0 waits."""

    def __init__(self):
        self.episode, self.first_tick_timeout_s, self._first_tick_reported = 2, 10.0, 0.0
        self._answers, self._assignments, self.logged, self.now = {0: "answer"}, None, [], 0.0

    def _waited(self):
        return self.now

    def _awaited(self):
        return [0, 1, 2]

    def get_logger(self):
        return self

    def info(self, text):
        self.logged.append(text)


def test_the_first_tick_wait_says_who_answered_every_interval():
    from sim_world.node import WorldNode

    world = _FirstTick()
    for now in (0.5, 2.1, 3.0, 4.2):
        world.now = now
        WorldNode._report_first_tick(world)
    assert world.logged == [
        "episode 2 tick 0: waiting for the agents' first answers (they register first): 1 of 3 in, "
        "no dispatch yet, 2 s of first_tick_timeout_s 10",
        "episode 2 tick 0: waiting for the agents' first answers (they register first): 1 of 3 in, "
        "no dispatch yet, 4 s of first_tick_timeout_s 10"]
