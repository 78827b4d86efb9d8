"""A container's agents read /world/tick and /orchestrator/assignments through one
subscription each (uav_agent.fleet_reader): every agent gets every message, in turn, and one
agent's failing handler does not keep it from the others. The container admits each message
once (its first agent's guard): a refused one reaches no agent (issue 28)."""
from __future__ import annotations

import collections

from rclpy.serialization import serialize_message

from uav_agent.fleet_reader import FleetReader, subscribe
from uav_crowd_common import names
from uav_crowd_msgs.msg import AssignmentArray, WorldTick


class Logger:
    def __init__(self):
        self.errors = []

    def error(self, text, **_):
        self.errors.append(text)


class Secure:
    """The guard's verdict: refuses the ticks in `refused`, counts what it was asked."""

    def __init__(self, refused=()):
        self.refused, self.asked = set(refused), []

    def admit(self, name, msg):
        self.asked.append((name, int(msg.tick)))
        return int(msg.tick) not in self.refused


class FakeAgent:
    """What the reader touches of an AgentNode: its subscriptions, handlers, guard, stats and logger."""

    def __init__(self, name, fails=False, refused=()):
        self.name, self.fails = name, fails
        self.subscriptions = {}   # topic -> callback
        self.got = []
        self.stats = collections.Counter()
        self.logger = Logger()
        self.secure = Secure(refused)

    def create_subscription(self, msg_type, topic, callback, qos_profile, raw, event_callbacks):
        assert raw, "the fleet-wide messages are taken as bytes and deserialized once"
        self.subscriptions[topic] = callback

    def get_logger(self):
        return self.logger

    def _on_tick(self, msg, checked=False):
        if not (checked or self.secure.admit(names.WORLD_TICK, msg)):
            return
        if self.fails:
            raise RuntimeError("a broken agent")
        self.got.append(("tick", msg.tick))

    def _on_assignments(self, msg, checked=False):
        if not (checked or self.secure.admit(names.ORCH_ASSIGNMENTS, msg)):
            return
        self.got.append(("assignments", msg.tick))


def test_the_first_agent_holds_the_one_subscription_per_topic_and_every_agent_gets_each_message():
    fleet = FleetReader()
    agents = [FakeAgent(f"uav_{i}") for i in range(3)]
    for a in agents:
        subscribe(a, fleet)
    assert set(agents[0].subscriptions) == {names.WORLD_TICK, names.ORCH_ASSIGNMENTS}
    assert agents[1].subscriptions == {} and agents[2].subscriptions == {}
    agents[0].subscriptions[names.WORLD_TICK](serialize_message(WorldTick(episode=0, tick=4)))
    agents[0].subscriptions[names.ORCH_ASSIGNMENTS](serialize_message(AssignmentArray(episode=0, tick=4)))
    assert [a.got for a in agents] == [[("tick", 4), ("assignments", 4)]] * 3


def test_an_agent_on_its_own_holds_its_own_subscriptions():
    alone = FakeAgent("uav_0")
    subscribe(alone)
    alone.subscriptions[names.WORLD_TICK](serialize_message(WorldTick(episode=0, tick=2)))
    assert set(alone.subscriptions) == {names.WORLD_TICK, names.ORCH_ASSIGNMENTS}
    assert alone.got == [("tick", 2)]


def test_a_failing_handler_is_logged_and_counted_and_the_others_still_get_the_message():
    fleet = FleetReader()
    agents = [FakeAgent("uav_0"), FakeAgent("uav_1", fails=True), FakeAgent("uav_2")]
    for a in agents:
        fleet.join(a)
    for t in (0, 1):
        agents[0].subscriptions[names.WORLD_TICK](serialize_message(WorldTick(episode=0, tick=t)))
    assert agents[0].got == agents[2].got == [("tick", 0), ("tick", 1)]
    assert agents[1].stats["handler_errors"] == 2 and agents[0].stats["handler_errors"] == 0
    assert "RuntimeError: a broken agent" in agents[1].logger.errors[0] and not agents[0].logger.errors


def test_the_container_admits_each_message_once_and_a_refused_one_reaches_no_agent():
    fleet = FleetReader()
    agents = [FakeAgent("uav_0", refused={3}), FakeAgent("uav_1"), FakeAgent("uav_2")]
    for a in agents:
        fleet.join(a)
    for t in (2, 3, 4):
        agents[0].subscriptions[names.WORLD_TICK](serialize_message(WorldTick(episode=0, tick=t)))
    agents[0].subscriptions[names.ORCH_ASSIGNMENTS](serialize_message(AssignmentArray(episode=0, tick=4)))
    assert [a.got for a in agents] == [[("tick", 2), ("tick", 4), ("assignments", 4)]] * 3
    assert agents[0].secure.asked == [(names.WORLD_TICK, 2), (names.WORLD_TICK, 3), (names.WORLD_TICK, 4),
                                      (names.ORCH_ASSIGNMENTS, 4)]
    assert agents[1].secure.asked == agents[2].secure.asked == []
    alone = FakeAgent("uav_9", refused={3})   # on its own, an agent checks what it takes
    subscribe(alone)
    for t in (3, 4):
        alone.subscriptions[names.WORLD_TICK](serialize_message(WorldTick(episode=0, tick=t)))
    assert alone.got == [("tick", 4)] and alone.secure.asked == [(names.WORLD_TICK, 3), (names.WORLD_TICK, 4)]
