"""A launch records the standard types (decodable by a stock reader with no project messages),
the viz node leaves the lockstep outcome as it is, bag_render draws one frame per tick, and
bag_replay drives the views without the system."""
from __future__ import annotations

import json
import subprocess
import sys
import threading
import time

import pytest
from PIL import Image

from edge_orchestrator.conversions import metrics_from_msg
from sim_world.recording.replay import iter_messages
from uav_crowd_common import names

from launched import LAPSES, PATIENT
from stock_reader import stock_reader

pytestmark = [pytest.mark.ros, pytest.mark.slow]
N_UAVS, EPISODES, SEED = 3, 2, 7
STANDARD = {names.VIZ_MAP: "nav_msgs/msg/OccupancyGrid", names.VIZ_UAVS: "visualization_msgs/msg/MarkerArray",
            names.VIZ_TASKS: "visualization_msgs/msg/MarkerArray",
            **{f"{names.VIZ_ROUTE_PREFIX}uav_{i}": "nav_msgs/msg/Path" for i in range(N_UAVS)}}

# -I: neither this project's messages nor rclpy importable; the schemas alone decode them.
STOCK_READER = stock_reader("""
    if schema.name == "nav_msgs/msg/OccupancyGrid":
        row = [msg.header.frame_id, int(msg.info.width), float(msg.info.resolution), msg.data.tolist()]
    elif schema.name == "visualization_msgs/msg/MarkerArray":
        row = [[m.header.frame_id, m.ns, int(m.action), m.text] for m in msg.markers]
    else:
        row = [msg.header.frame_id, [[p.pose.position.x, p.pose.position.y] for p in msg.poses]]
    out.setdefault(channel.topic, []).append([schema.name, row])
""")


def _launch(tmp_path, tag, *extra):
    from conftest import TEST_DOMAIN_ID

    bag = tmp_path / f"{tag}.mcap"
    # PATIENT: a route that comes late under load would send a UAV off on its window policy
    # alone, which changes the outcome since the default policy sees only its window
    cmd = [sys.executable, "-m", "uav_crowd_bringup.launcher", "--uavs", str(N_UAVS), "--episodes", str(EPISODES),
           "--seed", str(SEED), "--domain-id", str(TEST_DOMAIN_ID), "--record", str(bag), *PATIENT, *extra]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
    assert run.returncode == 0, run.stdout[-4000:]
    for lapse in LAPSES:   # the two launches are compared: neither may have lost an answer or a route
        said = [line for line in run.stdout.splitlines() if lapse in line]
        assert not said, f"{tag}: {lapse!r}:\n" + "\n".join(said[:10])
    return bag


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    return _launch(tmp_path_factory.mktemp("viz"), "with-viz")


def bag_render(*args):
    """The installed executable, as `ros2 run sim_world bag_render` finds it."""
    from uav_crowd_bringup.launcher import find_executable

    return subprocess.run([str(find_executable("sim_world", "bag_render")), *map(str, args)],
                          capture_output=True, text=True, timeout=120)


def _messages(bag, topic):
    return [msg for _t, _type, msg, _ in iter_messages(str(bag), [topic])]


def test_metrics_are_the_same_with_and_without_the_viz_node(bag, tmp_path):
    without = _launch(tmp_path, "without-viz", "--no-viz")
    assert not [t for t in _topics(without) if t.startswith("/viz/")]
    ours = [metrics_from_msg(m) for m in _messages(bag, names.ORCH_METRICS)]
    ref = [metrics_from_msg(m) for m in _messages(without, names.ORCH_METRICS)]
    assert len(ours) == EPISODES and ours == ref


def _topics(bag):
    from sim_world.recording.summary import summarize

    return summarize(str(bag)).counts()


def test_standard_types_are_recorded_and_decode_with_a_stock_reader(bag):
    ticks = _messages(bag, names.WORLD_TICK)
    views = [v.markers[0].header.stamp for v in _messages(bag, names.VIZ_UAVS)]
    tick_stamps = [(t.episode, t.stamp) for t in ticks]
    of_ticks = [s for s in views if any(s == ts for _, ts in tick_stamps)]
    assert len(views) - len(of_ticks) == EPISODES, "the other views: one clear per map"
    assert len(of_ticks) == len(set((s.sec, s.nanosec) for s in of_ticks)), "one view per tick at most"
    # every tick has its view, but the last ticks may not: the world closes its recording when it
    # finishes, and a view the observer publishes after that is not in it
    first = [ts for k, ts in tick_stamps if k < EPISODES - 1]
    assert all(ts in of_ticks for ts in first), "every tick of the episodes before the last has its view"
    assert len(of_ticks) >= len(first) + 1
    assert _topics(bag)[names.VIZ_MAP] == EPISODES
    run = subprocess.run([sys.executable, "-I", "-c", STOCK_READER, str(bag), *STANDARD],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    for topic, type_name in STANDARD.items():
        assert all(t == type_name for t, _ in out.get(topic, [])), topic
    routes = [row for t in STANDARD if t.startswith(names.VIZ_ROUTE_PREFIX) for _, row in out.get(t, [])]
    assert any(poses for _frame, poses in routes), "at least one planner route shown"
    assert all(frame == names.VIZ_FRAME for frame, _ in routes)
    # the occupancy grid says what the world's map says: obstacles 100, restricted 70/40, else 0
    for (_, (frame, width, resolution, data)), gm in zip(out[names.VIZ_MAP], _messages(bag, names.WORLD_MAP)):
        assert (frame, width, resolution) == (names.VIZ_FRAME, gm.size, 1.0)
        assert {(i % width, i // width) for i, v in enumerate(data) if v == 100} == {(c.x, c.y) for c in gm.obstacles}
        zone = {(c.x, c.y) for c in gm.restricted} - {(c.x, c.y) for c in gm.obstacles}
        assert {(i % width, i // width) for i, v in enumerate(data) if v in (40, 70)} == zone
        assert set(data) <= {0, 40, 70, 100}
    last = out[names.VIZ_UAVS][-1][1]
    assert last[0][2] == 3, "DELETEALL first"
    labels = [text for _frame, ns, _a, text in last if ns == "uav_labels"]
    assert [t.split("\n")[0] for t in labels] == [f"uav_{i}" for i in range(N_UAVS)]
    assert all("E " in t and "rep " in t for t in labels)
    assert {ns for _f, ns, _a, _t in last if ns.startswith("uavs/")} <= {"uavs/individual", "uavs/enterprise", "uavs/public"}
    tasks = out[names.VIZ_TASKS][-1][1]
    assert [ns for _f, ns, _a, _t in tasks].count("region") == 1


def test_bag_render_draws_one_frame_per_tick(bag, tmp_path):
    per_episode = {}
    for t in _messages(bag, names.WORLD_TICK):
        per_episode[t.episode] = per_episode.get(t.episode, 0) + 1
    for k, n in per_episode.items():
        out = tmp_path / f"ep{k}.gif"
        run = bag_render(bag, "--episode", k, "--out", out)
        assert run.returncode == 0, run.stderr
        with Image.open(out) as gif:
            assert gif.n_frames == n


@pytest.mark.parametrize("case", ["unknown episode", "no ticks", "unwritable", "mp4", "not mcap"])
def test_bag_render_bad_input_is_one_line_exit_2_nothing_written(bag, tmp_path, case):
    from sim_world.recording.writer import McapBagWriter

    out, src = tmp_path / "out.gif", bag
    if case == "unknown episode":
        args, expect = ["--episode", "9"], "--episode 9: not in"
    elif case == "no ticks":
        src = tmp_path / "clock-only.mcap"
        with McapBagWriter(str(src)) as w:
            w.write("/clock", "rosgraph_msgs/msg/Clock", b"\x00\x01\x00\x00" + bytes(8), 1)
        args, expect = ["--episode", "0"], "no /world/map, /world/tick recorded"
    elif case == "unwritable":
        out = tmp_path / "missing" / "out.gif"
        args, expect = ["--episode", "0"], "--out: cannot write"
    elif case == "mp4":
        out = tmp_path / "out.mp4"
        args, expect = ["--episode", "0"], "write a .gif"
    else:
        src = tmp_path / "text.mcap"
        src.write_text("not a recording")
        args, expect = ["--episode", "0"], "not a readable recording"
    run = bag_render(src, *args, "--out", out)
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and expect in lines[0], run.stderr
    assert not out.exists() and not [p for p in tmp_path.iterdir() if p.name.startswith(".bag_render")]


def test_bag_replay_live_serves_the_recorded_views_to_a_foxglove_client(bag):
    import asyncio

    from foxglove_client import watch
    from launched import Launched
    from uav_crowd_bringup.launcher import find_executable

    run = Launched([str(find_executable("sim_world", "bag_replay")), str(bag), "--live", "0", "--delay", "2",
                    "--topics", names.VIZ_MAP, names.VIZ_UAVS])
    try:
        assert run.until(lambda: run.find(r"ws://127\.0\.0\.1:(\d+)"), 30), run.text()
        port = int(run.find(r"ws://127\.0\.0\.1:(\d+)")[0].group(1))
        channels, received = asyncio.run(watch(port, run.proc, timeout_s=60))
        code = run.proc.wait(timeout=30)
        assert code == 0, f"bag_replay exited {code}:\n{run.text()}"
    finally:
        run.stop()
    got = {channels[c]["topic"]: len(p) for c, p in received.items()}
    assert got[names.VIZ_UAVS] == _topics(bag)[names.VIZ_UAVS], "every recorded view, replayed"
    assert got[names.VIZ_MAP] >= 1


def test_bag_replay_drives_the_views_without_the_system(bag, ros_context):
    from nav_msgs.msg import OccupancyGrid
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from visualization_msgs.msg import MarkerArray

    from sim_world.recording.replay import Replayer

    node = Node("viewer", context=ros_context)
    got, maps = [], []
    node.create_subscription(MarkerArray, names.VIZ_UAVS, got.append, 1000)
    node.create_subscription(OccupancyGrid, names.VIZ_MAP, maps.append, 10)
    player = Node("player", context=ros_context)
    replayer = Replayer(player, str(bag), rate=20.0, topics=[names.VIZ_UAVS, names.VIZ_MAP])
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    executor.add_node(player)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    try:
        assert replayer.wait_for_subscribers(10.0)
        assert replayer.run() == _topics(bag)[names.VIZ_UAVS] + _topics(bag)[names.VIZ_MAP]
        deadline = time.monotonic() + 10
        while len(got) < replayer.published[names.VIZ_UAVS] and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        executor.shutdown()
    assert len(got) == replayer.published[names.VIZ_UAVS] > 0
    assert all(m.markers[0].action == 3 for m in got)
    assert len(maps) == EPISODES and all(m.header.frame_id == names.VIZ_FRAME for m in maps)
