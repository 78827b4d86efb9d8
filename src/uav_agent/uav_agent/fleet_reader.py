"""One reader per fleet-wide topic for all the agents of a container (uav_agent.container).

Every agent takes the whole WorldTick and AssignmentArray. With a subscription per agent, a
container of K agents held 2K readers of the same bytes: the world's tick fanned out to N DDS
readers, and the container's executor walked 2K subscriptions at each wake-up (rclpy's wait
set is built in Python, O(entities); 3.3 of 7.8 CPU-s of a 10-agent container, profiled).
Here the first agent node of the container owns one raw subscription per topic; its callback
decodes once (uav_agent.shared), has the owner's guard admit it once (seal, sequence and
field limits: a check over the whole fleet's message, which K agents repeated K times, so a
container's tick grew with K N; issue 28), and hands the admitted message to each agent's
handler in turn. A refused message reaches none of them; the owner counts the refusal.

Only for agents on one executor: a handler runs on the owner's executor thread, so the
`--in-process` system (an executor per node, in threads) keeps each agent's own subscriptions.
"""
from __future__ import annotations

import traceback

from uav_crowd_common import names, qos
from uav_agent import shared


def _topics():
    """(type, topic, shared decoder, the agent's handler) of each fleet-wide message."""
    from uav_crowd_msgs.msg import AssignmentArray, WorldTick

    return ((WorldTick, names.WORLD_TICK, shared.TICKS, "_on_tick"),
            (AssignmentArray, names.ORCH_ASSIGNMENTS, shared.ASSIGNMENTS, "_on_assignments"))



def subscribe(agent, fleet: "FleetReader | None" = None) -> None:
    """The agent's readers of the fleet-wide messages: a share of its container's `fleet`, or
    (one process per UAV, `--in-process`) its own, deserialized once per process all the same."""
    if fleet is not None:
        return fleet.join(agent)
    for msg_type, topic, decode, handler in _topics():
        agent.create_subscription(msg_type, topic, decode.callback(getattr(agent, handler)), qos.LOCKSTEP_IN,
                                  raw=True, event_callbacks=qos.QUIET_SUB)


class FleetReader:
    """join(agent): `agent._on_tick` and `agent._on_assignments` get every WorldTick and
    AssignmentArray from the one subscription each, made on the first agent that joins."""

    def __init__(self):
        self.agents: list = []   # in the order they joined: the order their handlers are called

    def join(self, agent) -> None:
        if not self.agents:
            for msg_type, topic, decode, handler in _topics():
                agent.create_subscription(msg_type, topic, self._fan_out(decode, handler, topic), qos.LOCKSTEP_IN,
                                          raw=True, event_callbacks=qos.QUIET_SUB)
        self.agents.append(agent)

    def _fan_out(self, decode, handler: str, topic: str):
        def deliver(raw: bytes) -> None:
            msg = decode(raw)
            if not self.agents[0].secure.admit(topic, msg):   # once for the container
                return
            for agent in self.agents:
                try:
                    getattr(agent, handler)(msg, checked=True)
                except Exception:  # noqa: BLE001 - one agent's fault must not starve the others
                    agent.stats["handler_errors"] += 1
                    agent.get_logger().error(f"{handler} failed (the container's other agents still get "
                                             f"the message):\n{traceback.format_exc()}", throttle_duration_sec=1.0)
        return deliver
