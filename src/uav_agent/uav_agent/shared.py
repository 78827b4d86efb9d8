"""One deserialization of a fleet-wide message for all the agents of a process.

Every agent takes the whole WorldTick (one UavObservation per UAV) and AssignmentArray, so
in a container of K agents (uav_agent.container) each tick's messages were deserialized K
times: O(K N) Python objects per process and tick, most of a 200-UAV tick. The agents'
subscriptions take the CDR bytes (raw) and ask here: the same bytes give the same, shared
message object, which the agents only read.
"""
from __future__ import annotations

from rclpy.serialization import deserialize_message


class SharedDecoder:
    """decode(raw) -> the message of type `msg_type`, deserialized once per distinct bytes
    (the last one kept: a container's agents take the same message one after the other)."""

    def __init__(self, msg_type):
        self.msg_type = msg_type
        self._held = (None, None)   # (bytes, message): one reference, swapped whole (threads)

    def __call__(self, raw: bytes):
        held = self._held
        if held[0] != raw:
            held = (raw, deserialize_message(raw, self.msg_type))
            self._held = held
        return held[1]

    def callback(self, handler):
        """A raw subscription's callback: `handler(message)`."""
        return lambda raw: handler(self(raw))


def _decoders():
    from uav_crowd_msgs.msg import AssignmentArray, WorldTick

    return SharedDecoder(WorldTick), SharedDecoder(AssignmentArray)


TICKS, ASSIGNMENTS = _decoders()   # one each per process
