"""--live: a real Foxglove WebSocket client (websockets) sees
every topic of a launch advertised with its ros2msg schema, subscribes, and gets CDR that
decodes to the advertised types; a busy port is one line and exit code 2."""
from __future__ import annotations

import asyncio
import json
import socket
import struct
import subprocess
import sys
import time

import pytest
from rclpy.serialization import deserialize_message
from rosbags.typesys import get_types_from_msg

from launched import Launched
from sim_world.recording.recorder import import_message_type
from sim_world.recording.schema import schema_text
from uav_crowd_common import names

pytestmark = [pytest.mark.ros, pytest.mark.slow]
# The protocol the issue names foxglove.websocket.v1 is spoken by foxglove-sdk 0.30.3 under its
# current name (it refuses the old one with HTTP 400); the Foxglove app offers both.
SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01   # binary opcode: subscription id u32, log time u64, payload
EXPECTED = {names.VIZ_MAP: "nav_msgs/msg/OccupancyGrid", names.VIZ_UAVS: "visualization_msgs/msg/MarkerArray",
            names.VIZ_TASKS: "visualization_msgs/msg/MarkerArray", names.WORLD_TICK: "uav_crowd_msgs/msg/WorldTick",
            names.WORLD_MAP: "uav_crowd_msgs/msg/GridMap", names.ORCH_METRICS: "uav_crowd_msgs/msg/EpisodeMetrics"}


def _launch(*extra):
    from conftest import TEST_DOMAIN_ID

    return [sys.executable, "-m", "uav_crowd_bringup.launcher", "--uavs", "2", "--seed", "5",
            "--domain-id", str(TEST_DOMAIN_ID), *extra]


async def _watch(port: int, run: Launched, timeout_s: float):
    """Subscribe to every channel as it is advertised; collect (channel, payloads) until the
    launch ends."""
    from websockets.asyncio.client import connect
    from websockets.exceptions import ConnectionClosedOK

    channels, received, subs = {}, {}, {}
    async with connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL]) as ws:
        assert ws.subprotocol == SUBPROTOCOL
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and run.proc.poll() is None:
            try:
                frame = await asyncio.wait_for(ws.recv(), timeout=0.5)
            except asyncio.TimeoutError:
                continue
            except ConnectionClosedOK:   # the launch ended: the viz node stopped its server
                break
            if isinstance(frame, bytes):
                assert frame[0] == MESSAGE_DATA
                sub_id, _log_time = struct.unpack_from("<IQ", frame, 1)
                received.setdefault(subs[sub_id], []).append(frame[13:])
                continue
            msg = json.loads(frame)
            if msg["op"] == "advertise":
                new = []
                for ch in msg["channels"]:
                    channels[ch["id"]] = ch
                    subs[len(subs) + 1] = ch["id"]
                    new.append({"id": len(subs), "channelId": ch["id"]})
                await ws.send(json.dumps({"op": "subscribe", "subscriptions": new}))
    return channels, received


def test_live_launch_serves_every_topic_to_a_foxglove_client():
    run = Launched(_launch("--episodes", "3", "--live", "0"))
    try:
        assert run.until(lambda: run.find(r"Foxglove WebSocket server on ws://127\.0\.0\.1:(\d+)"), 60), run.text()[-3000:]
        port = int(run.find(r"ws://127\.0\.0\.1:(\d+)")[0].group(1))
        channels, received = asyncio.run(_watch(port, run, timeout_s=180))
        assert run.proc.wait(timeout=60) == 0, run.text()[-3000:]
    finally:
        run.stop()
    by_topic = {ch["topic"]: ch for ch in channels.values()}
    for topic, type_name in EXPECTED.items():
        ch = by_topic.get(topic)
        assert ch is not None, f"{topic} not advertised; advertised: {sorted(by_topic)}"
        assert (ch["schemaName"], ch["encoding"], ch["schemaEncoding"]) == (type_name, "cdr", "ros2msg")
        assert ch["schema"] == schema_text(type_name)
        assert get_types_from_msg(ch["schema"], type_name), "a generic ros2msg parser reads the schema"
    decoded = {}
    for ch_id, payloads in received.items():
        ch = channels[ch_id]
        cls = import_message_type(ch["schemaName"])
        decoded[ch["topic"]] = [deserialize_message(p, cls) for p in payloads]
    for topic in (names.VIZ_MAP, names.VIZ_UAVS, names.WORLD_TICK, names.ORCH_METRICS):
        assert decoded.get(topic), f"no message on {topic}; got {sorted(decoded)}"
    grid = decoded[names.VIZ_MAP][-1]
    assert grid.header.frame_id == names.VIZ_FRAME and grid.info.resolution == 1.0
    assert len(grid.data) == grid.info.width * grid.info.height > 0
    uavs = decoded[names.VIZ_UAVS][-1]
    assert {m.text.split("\n")[0] for m in uavs.markers if m.text} == {"uav_0", "uav_1"}
    assert {m.episode for m in decoded[names.ORCH_METRICS]} <= {0, 1, 2}


def test_live_port_in_use_is_one_line_and_exit_code_2():
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        run = subprocess.run(_launch("--episodes", "1", "--live", str(port)), capture_output=True,
                             text=True, timeout=60)
    assert run.returncode == 2
    assert run.stderr.strip().splitlines() == [
        f"error: --live {port}: cannot listen on 127.0.0.1:{port}: Address already in use"]
    assert "[launch] started" not in run.stdout, "nothing started"


@pytest.mark.parametrize("address", ["80a", "host:", "127.0.0.1:70000"])
def test_live_bad_address_is_one_line_and_exit_code_2(address):
    run = subprocess.run(_launch("--live", address), capture_output=True, text=True, timeout=60)
    assert run.returncode == 2
    assert run.stderr.strip().splitlines() == [
        f"error: live: expected [HOST:]PORT with PORT in 0..65535, got {address!r}"]
