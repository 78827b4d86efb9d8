"""Reading recordings, complete or cut short by a SIGKILL (no rclpy)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Iterator, List, Optional, Tuple

from mcap.reader import make_reader
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader


@dataclass(frozen=True)
class RawMessage:
    topic: str
    type_name: str       # schema name, 'pkg/msg/Type'
    schema_text: str     # the ros2msg definition stored in the file
    data: bytes          # CDR
    log_time: int        # ns
    publish_time: int    # ns
    sequence: int


def has_summary(path: str) -> bool:
    """True when the file ends with a footer that points at a summary section."""
    with open(path, "rb") as f:
        try:
            return make_reader(f).get_summary() is not None
        except Exception:  # truncated: no footer where one should be
            return False


def scan_records(path: str) -> Tuple[List[Tuple[Optional[Schema], Channel, Message]], bool]:
    """Every message readable from the start of the file, in file order, and whether the
    scan reached the footer (False: the file was cut off and the tail was dropped)."""
    out = []
    schemas, channels = {}, {}
    with open(path, "rb") as f:
        reader = StreamReader(f)
        try:
            for record in reader.records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message) and record.channel_id in channels:
                    channel = channels[record.channel_id]
                    out.append((schemas.get(channel.schema_id), channel, record))
        except OSError:
            raise
        except Exception:  # EndOfFile, a half-written record or chunk: keep what came before
            return out, False
    return out, True


def _raw(schema, channel, message) -> RawMessage:
    return RawMessage(topic=channel.topic, type_name=schema.name if schema else "",
                      schema_text=schema.data.decode("utf-8") if schema else "",
                      data=bytes(message.data), log_time=message.log_time,
                      publish_time=message.publish_time, sequence=message.sequence)


def iter_raw_messages(path: str, topics: Optional[Iterable[str]] = None) -> Iterator[RawMessage]:
    """Messages of `topics` (None: all) in log-time order; a cut-off file yields what survived."""
    wanted = None if topics is None else set(topics)
    if has_summary(path):
        with open(path, "rb") as f:
            for schema, channel, message in make_reader(f).iter_messages(
                    topics=None if wanted is None else sorted(wanted), log_time_order=True):
                yield _raw(schema, channel, message)
        return
    records, _complete = scan_records(path)
    records = [r for r in records if wanted is None or r[1].topic in wanted]
    records.sort(key=lambda r: r[2].log_time)
    for schema, channel, message in records:
        yield _raw(schema, channel, message)
