"""Summary of a recording: topics, types, counts, start/end and duration (no rclpy).

From the MCAP summary section when the file is complete; from a scan of the readable
chunks when it was cut off (SIGKILL)."""
from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict, dataclass, field
from typing import Dict, List, Optional

from mcap.exceptions import McapError
from mcap.reader import make_reader

from uav_crowd_common.cli import USER_ERRORS, add_debug, guarded

from .bagio import has_summary, scan_records


@dataclass
class TopicSummary:
    topic: str
    type_name: str
    message_count: int
    message_encoding: str = "cdr"


@dataclass
class BagSummary:
    path: str
    complete: bool                 # summary section present (closed cleanly)
    profile: str
    message_count: int
    start_ns: Optional[int]
    end_ns: Optional[int]
    topics: List[TopicSummary] = field(default_factory=list)
    chunk_count: Optional[int] = None

    @property
    def duration_s(self) -> float:
        return 0.0 if self.start_ns is None else (self.end_ns - self.start_ns) / 1e9

    def counts(self) -> Dict[str, int]:
        return {t.topic: t.message_count for t in self.topics}

    def as_dict(self) -> dict:
        d = asdict(self)
        d["duration_s"] = self.duration_s
        return d

    def format(self) -> str:
        """Human-readable table, like `ros2 bag info`."""
        def stamp(ns):
            return "-" if ns is None else f"{ns // 10**9}.{ns % 10**9:09d}"
        lines = [f"File:        {self.path}",
                 f"Complete:    {'yes (indexed)' if self.complete else 'no (summary missing: scanned readable chunks)'}",
                 f"Profile:     {self.profile}",
                 f"Duration:    {self.duration_s:.3f} s",
                 f"Start:       {stamp(self.start_ns)}",
                 f"End:         {stamp(self.end_ns)}",
                 f"Messages:    {self.message_count}"]
        if self.chunk_count is not None:
            lines.append(f"Chunks:      {self.chunk_count}")
        width = max([len(t.topic) for t in self.topics] + [5])
        lines.append(f"Topics:      {len(self.topics)}")
        for t in self.topics:
            lines.append(f"  {t.topic:<{width}}  {t.type_name:<40} {t.message_count:>9} msgs  {t.message_encoding}")
        return "\n".join(lines)


def summarize(path: str) -> BagSummary:
    """BagSummary of the MCAP file at `path`."""
    with open(path, "rb") as f:
        header = make_reader(f).get_header()
    if has_summary(path):
        with open(path, "rb") as f:
            summary = make_reader(f).get_summary()
        stats = summary.statistics
        topics = [TopicSummary(c.topic, summary.schemas[c.schema_id].name if c.schema_id else "",
                               stats.channel_message_counts.get(c.id, 0), c.message_encoding)
                  for c in summary.channels.values()]
        empty = stats.message_count == 0
        return BagSummary(path, True, header.profile, stats.message_count,
                          None if empty else stats.message_start_time,
                          None if empty else stats.message_end_time,
                          sorted(topics, key=lambda t: t.topic), stats.chunk_count)
    records, _ = scan_records(path)
    counts: Dict[str, TopicSummary] = {}
    times = [m.log_time for _, _, m in records]
    for schema, channel, _m in records:
        t = counts.setdefault(channel.topic, TopicSummary(
            channel.topic, schema.name if schema else "", 0, channel.message_encoding))
        t.message_count += 1
    return BagSummary(path, False, header.profile, len(records),
                      min(times) if times else None, max(times) if times else None,
                      sorted(counts.values(), key=lambda t: t.topic))


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(prog="bag_summary", description=__doc__.splitlines()[0])
    parser.add_argument("path", help="MCAP file")
    parser.add_argument("--json", action="store_true", help="print a JSON object instead of a table")
    add_debug(parser)
    args = parser.parse_args(argv)

    def run() -> int:
        s = summarize(args.path)
        print(json.dumps(s.as_dict()) if args.json else s.format())
        return 0
    sys.exit(guarded("bag_summary", run, args.debug, (*USER_ERRORS, McapError)))


if __name__ == "__main__":
    main()
