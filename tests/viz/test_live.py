"""--live: a real Foxglove WebSocket client (websockets) sees every topic of a launch advertised
with its ros2msg schema, subscribes, and gets CDR that decodes to the advertised types; a busy
port or a bad address is one line and exit code 2."""
from __future__ import annotations

import asyncio
import socket
import subprocess
import sys

import pytest
from rclpy.serialization import deserialize_message
from rosbags.typesys import get_types_from_msg

from foxglove_client import watch
from launched import Launched
from sim_world.recording.recorder import import_message_type
from sim_world.recording.schema import schema_text
from uav_crowd_common import names

pytestmark = [pytest.mark.ros, pytest.mark.slow]
# long enough that the server has discovered every node's topics on a loaded machine too (with
# 3 a clean-clone CI run ended before it had seen the orchestrator's)
LIVE_EPISODES = 12
EXPECTED = {names.VIZ_MAP: "nav_msgs/msg/OccupancyGrid", names.VIZ_UAVS: "visualization_msgs/msg/MarkerArray",
            names.VIZ_TASKS: "visualization_msgs/msg/MarkerArray", names.WORLD_TICK: "uav_crowd_msgs/msg/WorldTick",
            names.WORLD_MAP: "uav_crowd_msgs/msg/GridMap", names.ORCH_METRICS: "uav_crowd_msgs/msg/EpisodeMetrics"}


def _launch(*extra):
    from conftest import TEST_DOMAIN_ID

    return [sys.executable, "-m", "uav_crowd_bringup.launcher", "--uavs", "2", "--seed", "5",
            "--domain-id", str(TEST_DOMAIN_ID), *extra]


def test_live_launch_serves_every_topic_to_a_foxglove_client():
    run = Launched(_launch("--episodes", str(LIVE_EPISODES), "--live", "0"))
    try:
        assert run.until(lambda: run.find(r"Foxglove WebSocket server on ws://127\.0\.0\.1:(\d+)"), 60), run.text()[-3000:]
        port = int(run.find(r"ws://127\.0\.0\.1:(\d+)")[0].group(1))
        channels, received = asyncio.run(watch(port, run.proc, timeout_s=180))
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
    assert {m.episode for m in decoded[names.ORCH_METRICS]} <= set(range(LIVE_EPISODES))


def test_live_port_in_use_is_one_line_and_exit_code_2():
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        run = subprocess.run(_launch("--episodes", "1", "--live", str(port)), capture_output=True,
                             text=True, timeout=60)
    assert run.returncode == 2
    assert run.stderr.strip().splitlines() == [
        f"launch: error: --live {port}: cannot listen on 127.0.0.1:{port}: Address already in use"]
    assert "[launch] started" not in run.stdout, "nothing started"


@pytest.mark.parametrize("address", ["80a", "host:", "127.0.0.1:70000"])
def test_live_bad_address_is_one_line_and_exit_code_2(address):
    run = subprocess.run(_launch("--live", address), capture_output=True, text=True, timeout=60)
    assert run.returncode == 2
    assert run.stderr.strip().splitlines() == [
        f"launch: error: live: expected [HOST:]PORT with PORT in 0..65535, got {address!r}"]
