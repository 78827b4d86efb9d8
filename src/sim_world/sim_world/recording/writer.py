"""MCAP bag writer in rosbag2's layout: profile ros2, `ros2msg` schemas, `cdr` channels (no rclpy).

Chunks are written straight to the file descriptor (no user-space buffer) as soon as they
are full or `flush_interval_s` has passed, so a SIGKILL loses at most the chunk in progress;
`close()` writes the summary section (schemas, channels, statistics, chunk indexes).
No message indexes: the writer would keep each chunk's per-channel offsets for the summary,
which grew the recording node by some 4 kB a chunk (a chunk a second; issue 29's soak);
readers find the messages by the chunk indexes, in log-time order as before.
"""
from __future__ import annotations

import os
import threading
import time
from collections import Counter
from typing import Callable, Dict, IO, Mapping, Optional, Union

from mcap.writer import CompressionType, IndexType, Writer

from .schema import normalize_type_name, schema_text

PROFILE = "ros2"
SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"
COMPRESSIONS = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}


class _DirectFile:
    """Write-through file: every write reaches the kernel at once (survives SIGKILL)."""

    def __init__(self, path: str):
        try:   # O_EXCL: a recording is never silently replaced
            self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        except FileExistsError:
            raise FileExistsError(f"recording {path} exists: not replaced (remove it, or the "
                                  "launcher's --force does)") from None
        self._pos = 0

    def write(self, data) -> int:
        view = memoryview(data)
        while view:
            n = os.write(self._fd, view)
            view = view[n:]
            self._pos += n
        return len(data)

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        pass

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1


class McapBagWriter:
    """Write raw CDR messages to an MCAP file the way rosbag2 does.

    `path` is a file name or a binary stream (e.g. io.BytesIO); `compression` one of
    zstd, lz4, none; `chunk_size` the uncompressed bytes per chunk."""

    def __init__(self, path: Union[str, os.PathLike, IO[bytes]], compression: str = "zstd",
                 chunk_size: int = 256 * 1024, flush_interval_s: float = 1.0,
                 schema_source: Callable[[str], str] = schema_text):
        if compression not in COMPRESSIONS:
            raise ValueError(f"compression must be one of {sorted(COMPRESSIONS)}, got {compression!r}")
        if not 1024 <= int(chunk_size) <= 64 * 1024 * 1024:
            raise ValueError(f"chunk_size must be in [1024, 67108864] bytes, got {chunk_size}")
        if flush_interval_s <= 0:
            raise ValueError(f"flush_interval_s must be > 0, got {flush_interval_s}")
        self.path = None if hasattr(path, "write") else os.fspath(path)
        self._file = _DirectFile(self.path) if self.path is not None else None
        stream = self._file if self._file is not None else path
        self._writer = Writer(stream, chunk_size=int(chunk_size), compression=COMPRESSIONS[compression],
                              index_types=IndexType.ALL & ~IndexType.MESSAGE)
        self._writer.start(profile=PROFILE, library="uav-crowd sim_world.recording")
        self._schema_source = schema_source
        self._schemas: Dict[str, int] = {}
        self._channels: Dict[str, int] = {}
        self._types: Dict[str, str] = {}
        self._counts: Counter = Counter()
        self._flush_interval_s = float(flush_interval_s)
        self._last_flush = time.monotonic()
        self._lock = threading.Lock()
        self.closed = False

    def add_channel(self, topic: str, type_name: str,
                    metadata: Optional[Mapping[str, str]] = None) -> int:
        """Register `topic` with its type (and rosbag2-style channel metadata); returns its id."""
        with self._lock:
            return self._add_channel(topic, type_name, metadata)

    def _add_channel(self, topic, type_name, metadata=None) -> int:
        type_name = normalize_type_name(type_name)
        if topic in self._channels:
            if self._types[topic] != type_name:
                raise ValueError(f"topic {topic} already recorded as {self._types[topic]}, not {type_name}")
            return self._channels[topic]
        if type_name not in self._schemas:
            self._schemas[type_name] = self._writer.register_schema(
                name=type_name, encoding=SCHEMA_ENCODING,
                data=self._schema_source(type_name).encode("utf-8"))
        self._channels[topic] = self._writer.register_channel(
            topic=topic, message_encoding=MESSAGE_ENCODING,
            schema_id=self._schemas[type_name], metadata=dict(metadata or {}))
        self._types[topic] = type_name
        return self._channels[topic]

    def write(self, topic: str, type_name: str, cdr_bytes: bytes, log_time_ns: int,
              publish_time_ns: Optional[int] = None) -> None:
        """Append one serialized (CDR) message; times in ns since the epoch."""
        with self._lock:
            if self.closed:
                raise ValueError(f"writer of {self.path or 'stream'} is closed")
            channel = self._channels.get(topic)
            if channel is None:
                channel = self._add_channel(topic, type_name)
            self._counts[topic] += 1
            self._writer.add_message(
                channel_id=channel, log_time=int(log_time_ns), data=bytes(cdr_bytes),
                publish_time=int(log_time_ns if publish_time_ns is None else publish_time_ns),
                sequence=self._counts[topic])
            now = time.monotonic()
            if now - self._last_flush >= self._flush_interval_s:
                self._writer.flush()
                self._last_flush = now

    def flush(self) -> None:
        """Close the chunk in progress and write it out (a chunk per call: not in hot loops)."""
        with self._lock:
            if not self.closed:
                self._writer.flush()
                self._last_flush = time.monotonic()

    def counts(self) -> Dict[str, int]:
        """Messages written so far, per topic."""
        with self._lock:
            return dict(self._counts)

    def topics(self) -> Dict[str, str]:
        """topic -> type name of every channel."""
        with self._lock:
            return dict(self._types)

    def close(self) -> None:
        """Write the last chunk and the summary/index section; idempotent."""
        with self._lock:
            if self.closed:
                return
            self.closed = True
            try:
                self._writer.finish()
            finally:
                if self._file is not None:
                    os.fsync(self._file._fd)
                    self._file.close()

    def __enter__(self) -> "McapBagWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
