"""Record the ROS graph to MCAP: raw CDR subscriptions to every discovered topic, loss counted."""
from __future__ import annotations

import importlib
import os
import re
import sys
import threading
import time
from dataclasses import dataclass
from typing import Callable, Dict, Iterable, Mapping, Optional, Sequence

from rclpy.node import Node
from rclpy.serialization import serialize_message
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from uav_crowd_common.drain import create_drained_subscription
from uav_crowd_common.params import NodeParams, Param, declare_all
from uav_crowd_common.qos import QUIET_SUB
from uav_crowd_common.runtime import run_nodes

from .writer import COMPRESSIONS, McapBagWriter

DEFAULT_EXCLUDE = ("/rosout", "/parameter_events")
# rmw value when the middleware does not fill a sequence number.
_SEQ_UNSUPPORTED = 0xFFFFFFFFFFFFFFFF
COUNT_PERIOD_S = 1.0   # publishers per recorded topic: a second publisher only ends seq tracking
# A reader keeps up to DEPTH messages per topic the recorder has not taken yet (DDS allocates
# them as they come): a writer's burst outruns a Python reader, and a reliable keep-last writer
# drops what no reader has room for.
DEPTH = 50_000

RECORDER = NodeParams("sim_world", "recorder", "Records every topic (or `topics`) to one MCAP "
                      "file until SIGINT/SIGTERM.", (
    Param("output", "", "MCAP file to write (must not exist yet); empty: recording_<time>.mcap here", read_only=True),
    Param("topics", "", "comma-separated topics to record; empty: all", read_only=True),
    Param("exclude", ",".join(DEFAULT_EXCLUDE), "comma-separated regexes of topics not recorded", read_only=True),
    Param("compression", "zstd", "chunk compression", choices=tuple(COMPRESSIONS), read_only=True),
    Param("chunk_size_kib", 256, "uncompressed KiB per chunk", low=1, high=65536, read_only=True),
))


def import_message_type(type_name: str):
    """'pkg/msg/Type' -> the rclpy message class."""
    pkg, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


def message_type_name(msg_type) -> str:
    """The rclpy message class -> 'pkg/msg/Type' (inverse of import_message_type)."""
    module = msg_type.__module__.split(".")
    return f"{module[0]}/{module[1]}/{msg_type.__name__}"


@dataclass
class TopicStats:
    type_name: str
    received: int = 0
    publishers: int = 0
    first_seq: Optional[int] = None   # publication sequence number of the first message received
    last_seq: Optional[int] = None
    gaps: int = 0                     # messages missing between received sequence numbers
    seq_tracked: bool = True          # False once >1 publisher made sequence numbers ambiguous

    def as_dict(self, published: Optional[int] = None) -> dict:
        d = {"type": self.type_name, "received": self.received, "publishers": self.publishers,
             "seq_gaps": self.gaps if self.seq_tracked else None,
             "missed_before_subscribe": (self.first_seq - 1) if self.seq_tracked and self.first_seq else None}
        if published is not None:
            d["published"] = published
            d["lost"] = max(0, published - self.received)
        return d


def subscription_qos(publisher_qos: Sequence[QoSProfile], depth: int = 1000) -> QoSProfile:
    """QoS that matches every publisher: reliable/transient-local only where all offer it."""
    reliable = bool(publisher_qos) and all(q.reliability == ReliabilityPolicy.RELIABLE for q in publisher_qos)
    latched = bool(publisher_qos) and all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in publisher_qos)
    return QoSProfile(
        depth=depth, history=HistoryPolicy.KEEP_LAST,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def qos_metadata(q: QoSProfile) -> str:
    """rosbag2's `offered_qos_profiles` channel metadata (YAML list) for one profile."""
    def name(policy) -> str:
        return policy.name.lower()
    return ("- history: keep_last\n"
            f"  depth: {q.depth}\n"
            f"  reliability: {name(q.reliability)}\n"
            f"  durability: {name(q.durability)}\n")


class GraphRecorder:
    """Subscribe (raw CDR) to the graph's topics as they appear and write them to `writer`.

    topics: names to record (None: all discovered); exclude: regexes of names to skip."""

    def __init__(self, node: Node, writer: McapBagWriter, topics: Optional[Iterable[str]] = None,
                 exclude: Iterable[str] = DEFAULT_EXCLUDE, discovery_period_s: float = 0.2,
                 depth: int = DEPTH):
        if discovery_period_s <= 0:
            raise ValueError(f"discovery_period_s must be > 0, got {discovery_period_s}")
        self.node, self.writer, self.depth = node, writer, int(depth)
        self.topics = None if topics is None else set(topics)
        self._exclude = [re.compile(p) for p in exclude]
        self._subs = {}
        self._stats: Dict[str, TopicStats] = {}
        self._skipped: Dict[str, str] = {}
        self._lock = threading.Lock()
        self._counted = float("-inf")   # when discover() last counted the publishers
        self._timer = node.create_timer(discovery_period_s, self.discover)
        self.discover()

    def _wanted(self, topic: str) -> bool:
        if self.topics is not None:
            return topic in self.topics
        return not any(p.fullmatch(topic) for p in self._exclude)

    def discover(self) -> None:
        """Subscribe to every wanted topic that has a publisher and a known type."""
        for topic, types in self.node.get_topic_names_and_types():
            if topic in self._subs or topic in self._skipped or not self._wanted(topic):
                continue
            if len(types) != 1:
                self._skip(topic, f"{len(types)} types on one topic: {types}")
                continue
            infos = self.node.get_publishers_info_by_topic(topic)
            if not infos:
                continue  # only subscribers so far: wait for a publisher to learn its QoS
            self._subscribe(topic, types[0], [i.qos_profile for i in infos])
        now = time.monotonic()   # counts once a second: ~N topics at N UAVs, in the world's executor
        if now - self._counted < COUNT_PERIOD_S:
            return
        self._counted = now
        with self._lock:
            for topic, st in self._stats.items():
                n = self.node.count_publishers(topic)
                st.publishers = n
                if n > 1:
                    st.seq_tracked = False

    def share(self, topic: str, type_name: str, pub_qos) -> "Callable[[bytes, Mapping], None]":
        """Record `topic` from the node's own endpoint instead of a subscription of the recorder:
        returns `record(data, info)` for the node to call with each serialized message it
        publishes (info {}) or takes raw (its MessageInfo). A process that both handles and
        records a per-tick topic then receives each message once, not twice."""
        own = self._subs.get(topic)
        if own is not None:   # discovered already: the node's endpoint takes over
            self.node.destroy_subscription(own)
        elif topic not in self._subs:
            self.writer.add_channel(topic, type_name, {"offered_qos_profiles": "".join(qos_metadata(q) for q in pub_qos)})
        with self._lock:
            self._stats.setdefault(topic, TopicStats(type_name, publishers=len(pub_qos)))
        self._subs[topic] = None   # discover() leaves it alone
        return lambda data, info, topic=topic, type_name=type_name: self._record(topic, type_name, data, info)

    def write_last(self, topic: str, msg) -> None:
        """msg written as if received: what the node says last, once its executor has stopped
        (a publish then would reach no one)."""
        type_name = message_type_name(type(msg))
        if topic not in self._stats:
            self.writer.add_channel(topic, type_name, {"offered_qos_profiles": ""})
            with self._lock:
                self._stats[topic] = TopicStats(type_name)
        self._record(topic, type_name, serialize_message(msg), {})

    def _skip(self, topic: str, why: str) -> None:
        self._skipped[topic] = why
        self.node.get_logger().warning(f"not recording {topic}: {why}")

    def _subscribe(self, topic: str, type_name: str, pub_qos) -> None:
        try:
            msg_type = import_message_type(type_name)
            self.writer.add_channel(topic, type_name, {"offered_qos_profiles": "".join(
                qos_metadata(q) for q in pub_qos)})
        except (ImportError, AttributeError, ValueError, FileNotFoundError) as err:
            self._skip(topic, f"type {type_name}: {err}")
            return
        qos = subscription_qos(pub_qos, self.depth)
        with self._lock:
            self._stats[topic] = TopicStats(type_name, publishers=len(pub_qos))

        def on_message(data: bytes, info: dict, topic=topic, type_name=type_name) -> None:
            self._record(topic, type_name, data, info)

        # drained: a burst costs an executor wake-up per few hundred messages, not one each
        self._subs[topic] = create_drained_subscription(
            self.node, msg_type, topic, on_message, qos, with_info=True, raw=True,
            event_callbacks=QUIET_SUB)
        self.node.get_logger().info(
            f"recording {topic} [{type_name}] ({qos.reliability.name.lower()}, {qos.durability.name.lower()})")

    def _record(self, topic: str, type_name: str, data: bytes, info: Mapping) -> None:
        log_time = int(info.get("received_timestamp") or 0) or time.time_ns()
        publish_time = int(info.get("source_timestamp") or 0) or log_time
        self.writer.write(topic, type_name, data, log_time, publish_time)
        seq = info.get("publication_sequence_number")
        with self._lock:
            st = self._stats[topic]
            st.received += 1
            if seq is None or seq in (0, _SEQ_UNSUPPORTED) or not st.seq_tracked:
                return
            if st.first_seq is None:
                st.first_seq = seq
            elif seq > st.last_seq + 1:
                st.gaps += seq - st.last_seq - 1
            elif seq <= st.last_seq:  # a second writer (or a restart): sequences no longer tell loss
                st.seq_tracked = False
            st.last_seq = seq if st.last_seq is None else max(seq, st.last_seq)

    def stats(self, published: Optional[Mapping[str, int]] = None) -> Dict[str, dict]:
        """Per topic: received count, publishers, sequence gaps; with `published` (counts the
        publishers report), also `published` and `lost`."""
        published = dict(published or {})
        with self._lock:
            out = {t: s.as_dict(published.get(t)) for t, s in self._stats.items()}
        for t, n in published.items():
            if t not in out:
                out[t] = {"type": None, "received": 0, "publishers": 0, "seq_gaps": None,
                          "missed_before_subscribe": None, "published": n, "lost": n}
        return out

    def loss(self, published: Optional[Mapping[str, int]] = None) -> Dict[str, int]:
        """Topics with evidence of loss -> messages lost (sequence gaps and publisher counts)."""
        out = {}
        for t, s in self.stats(published).items():
            lost = max(s.get("lost") or 0, s.get("seq_gaps") or 0)
            if lost:
                out[t] = lost
        return out

    def report(self) -> list[str]:
        """What a recorder prints when it closes: the totals, and every loss it can see."""
        counts = self.writer.counts()
        lines = [f"recorded {sum(counts.values())} messages on {len(counts)} topics to {self.writer.path}"]
        for topic, st in sorted(self.stats().items()):
            if st.get("seq_gaps"):
                lines.append(f"loss on {topic}: {st['seq_gaps']} messages missing")
            if st.get("missed_before_subscribe"):   # e.g. overwritten before the match completed
                lines.append(f"not recorded on {topic}: {st['missed_before_subscribe']} messages "
                             f"published before the first one received")
        return lines

    def skipped(self) -> Dict[str, str]:
        return dict(self._skipped)

    def stop(self) -> None:
        """Stop discovering and receiving (the writer stays open)."""
        self._timer.cancel()
        for sub in self._subs.values():
            if sub is not None:
                self.node.destroy_subscription(sub)
        self._subs.clear()


class RecorderNode(Node):
    """Standalone recorder: every topic (or `topics`) to `output` until SIGINT/SIGTERM."""

    def __init__(self, node_name: str = "recorder", **kwargs):
        super().__init__(node_name, **kwargs)
        v = declare_all(self, RECORDER)
        output, topics, exclude = v["output"], v["topics"], v["exclude"]
        compression, chunk_kib = v["compression"], v["chunk_size_kib"]
        self.output = output or time.strftime("recording_%Y%m%d_%H%M%S.mcap")
        os.makedirs(os.path.dirname(os.path.abspath(self.output)), exist_ok=True)
        self.writer = McapBagWriter(self.output, compression=compression, chunk_size=chunk_kib * 1024)
        wanted = [t.strip() for t in topics.split(",") if t.strip()] or None
        self.recorder = GraphRecorder(self, self.writer, topics=wanted,
                                      exclude=[p.strip() for p in exclude.split(",") if p.strip()])
        self._flush_timer = self.create_timer(1.0, self.writer.flush)
        self.get_logger().info(f"recording to {self.output}")

    def close(self) -> None:
        """Stop and write the summary; called by the run loop on SIGINT/SIGTERM."""
        if self.writer.closed:
            return
        self.recorder.stop()
        self.writer.close()
        for line in self.recorder.report():
            print(line, file=sys.stderr, flush=True)


def main(args=None) -> None:
    sys.exit(run_nodes([RecorderNode], args=args))


if __name__ == "__main__":
    main()
