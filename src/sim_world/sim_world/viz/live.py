"""A Foxglove WebSocket server (foxglove-sdk) with every topic of the graph: each topic a channel
with its `ros2msg` schema (the one the MCAP recordings store) and the raw CDR it carries, so
the Foxglove app decodes them with "Open connection -> Foxglove WebSocket" and no plugin.
A viewer connects while the run goes on: the last message of each transient-local topic (the
maps, the routes, the episode results) is sent again when a client subscribes to it.

The topics are found and subscribed by the recorder's GraphRecorder, with a FoxgloveSink in
place of the MCAP writer: one discovery, one QoS rule, one schema builder for both."""
from __future__ import annotations

import threading
import time
from collections import Counter
from typing import Dict, Mapping, Optional, Tuple

import foxglove

from sim_world.recording.recorder import GraphRecorder
from sim_world.recording.schema import normalize_type_name, schema_text
from sim_world.recording.writer import MESSAGE_ENCODING, SCHEMA_ENCODING

DEFAULT_HOST = "127.0.0.1"   # loopback unless a host is named


def parse_address(text: str) -> Tuple[str, int]:
    """'[HOST:]PORT' -> (host, port); ValueError naming the field otherwise."""
    host, sep, port = text.strip().rpartition(":")
    host = host if sep else DEFAULT_HOST
    if not port.isdigit() or not 0 <= int(port) <= 65535 or (sep and not host):
        raise ValueError(f"live: expected [HOST:]PORT with PORT in 0..65535, got {text!r}")
    return host, int(port)


class FoxgloveSink:
    """The writer interface GraphRecorder records into, on a Foxglove context's channels."""

    def __init__(self, context: foxglove.Context, address: str):
        self.context, self.path = context, address
        self.closed = False
        self._channels: Dict[str, foxglove.Channel] = {}
        self._counts: Counter = Counter()
        self._latched: Dict[str, Optional[bytes]] = {}   # transient-local topic -> last message
        self._lock = threading.Lock()

    def add_channel(self, topic: str, type_name: str, metadata: Optional[Mapping[str, str]] = None) -> int:
        with self._lock:
            if topic not in self._channels:
                type_name = normalize_type_name(type_name)
                schema = foxglove.Schema(name=type_name, encoding=SCHEMA_ENCODING,
                                         data=schema_text(type_name).encode("utf-8"))
                self._channels[topic] = foxglove.Channel(topic, schema=schema, message_encoding=MESSAGE_ENCODING,
                                                         context=self.context, metadata=dict(metadata or {}))
                if "durability: transient_local" in (metadata or {}).get("offered_qos_profiles", ""):
                    self._latched[topic] = None
            return self._channels[topic].id()

    def write(self, topic: str, type_name: str, cdr_bytes: bytes, log_time_ns: int,
              publish_time_ns: Optional[int] = None) -> None:
        channel = self._channels.get(topic)
        if channel is None:
            self.add_channel(topic, type_name)
            channel = self._channels[topic]
        channel.log(bytes(cdr_bytes), log_time=int(log_time_ns))
        with self._lock:
            self._counts[topic] += 1
            if topic in self._latched:
                self._latched[topic] = bytes(cdr_bytes)

    def resend(self, topic: str) -> None:
        """Log a transient-local topic's last message again (for a client that just subscribed)."""
        with self._lock:
            data, channel = self._latched.get(topic), self._channels.get(topic)
        if data is not None and channel is not None and not self.closed:
            channel.log(data, log_time=time.time_ns())

    def counts(self) -> Dict[str, int]:
        with self._lock:
            return dict(self._counts)

    def topics(self) -> Dict[str, str]:
        with self._lock:
            return {t: c.schema_name() for t, c in self._channels.items()}

    def close(self) -> None:
        with self._lock:
            self.closed = True
            for channel in self._channels.values():
                channel.close()


class _Resender:
    """foxglove ServerListener: a new subscription to a latched topic gets its last message.
    Sent a moment later, from a timer thread: the subscription is then in place."""

    def __init__(self, sink: FoxgloveSink, delay_s: float = 0.05):
        self.sink, self.delay_s = sink, delay_s

    def on_subscribe(self, client, channel) -> None:
        timer = threading.Timer(self.delay_s, self.sink.resend, args=(channel.topic,))
        timer.daemon = True
        timer.start()

    def on_unsubscribe(self, client, channel) -> None:
        """Nothing to undo (the SDK calls it when a client leaves)."""


class LiveServer:
    """Serve `node`'s graph to Foxglove on `address` ([HOST:]PORT) until close()."""

    def __init__(self, node, address: str, discovery_period_s: float = 0.5):
        host, port = parse_address(address)
        context = foxglove.Context()
        self.sink = FoxgloveSink(context, f"{host}:{port}")
        try:
            self.server = foxglove.start_server(name="uav-crowd", host=host, port=port, context=context,
                                                server_listener=_Resender(self.sink))
        except RuntimeError as err:   # FoxgloveError: the port is in use, the host unknown
            raise ValueError(f"live: cannot serve on {host}:{port}: {err}") from err
        self.address = self.sink.path = f"{host}:{self.server.port}"
        self.recorder = GraphRecorder(node, self.sink, discovery_period_s=discovery_period_s)

    @property
    def port(self) -> int:
        return self.server.port

    def close(self) -> None:
        self.recorder.stop()
        self.sink.close()
        self.server.stop()
