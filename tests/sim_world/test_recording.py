"""MCAP recording and replay: rosbag2 layout, readable by mcap / mcap_ros2 / rosbags without this
project, counts kept, SIGKILL and SIGINT survived, replay filtered and faster, in order."""
from __future__ import annotations

import json
import signal
import struct
import subprocess
import sys
import textwrap
import time

import pytest
import rclpy
from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader, make_reader
from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import serialize_message

import uav_crowd_msgs.msg as msgs
from sim_world.recording.bagio import has_summary
from sim_world.recording.recorder import GraphRecorder, TopicStats
from sim_world.recording.replay import iter_messages
from sim_world.recording.schema import SEPARATOR, schema_text, split_schema
from sim_world.recording.summary import summarize
from sim_world.recording.writer import McapBagWriter
from uav_crowd_common import names, qos

STATUS = "uav_crowd_msgs/msg/UavStatus"
TICK = "uav_crowd_msgs/msg/WorldTick"


def _status(i: int) -> msgs.UavStatus:
    return msgs.UavStatus(uav_id=f"uav_{i % 3}", episode=1, tick=i, cell=msgs.Cell(x=i, y=2 * i),
                          energy=1.0 - i / 100, state=msgs.UavStatus.STATE_EN_ROUTE, seq=i,
                          task_id=f"task-{i}")


def _tick(i: int) -> msgs.WorldTick:
    obs = msgs.UavObservation(uav_id="uav_0", cell=msgs.Cell(x=1, y=i), energy=0.5, active=True,
                              reached=bool(i % 2))
    return msgs.WorldTick(episode=1, tick=i, map_version=3, uavs=[obs])


def _write_small_bag(path, n_status=6, n_tick=4, step_ns=10_000_000):
    t0 = 1_700_000_000_000_000_000
    with McapBagWriter(str(path)) as w:
        for i in range(max(n_status, n_tick)):
            if i < n_status:
                w.write(names.UAV_STATUS, STATUS, serialize_message(_status(i)), t0 + 2 * i * step_ns, t0 + 2 * i * step_ns - 7)
            if i < n_tick:
                w.write(names.WORLD_TICK, TICK, serialize_message(_tick(i)), t0 + (2 * i + 1) * step_ns)
    return t0


def test_schema_is_the_definition_then_each_dependency_once():
    text = schema_text(TICK)
    parts = split_schema(text)
    assert parts[0][0] is None and "UavObservation[] uavs" in parts[0][1]
    deps = [name for name, _ in parts[1:]]
    assert sorted(deps) == ["builtin_interfaces/msg/Time", "uav_crowd_msgs/msg/Cell",
                            "uav_crowd_msgs/msg/Seal", "uav_crowd_msgs/msg/UavObservation"]
    assert text.count(SEPARATOR + "\nMSG: ") == 4 and not text.startswith(SEPARATOR)
    assert schema_text("uav_crowd_msgs/UavStatus") == schema_text(STATUS)
    with pytest.raises(FileNotFoundError, match="NoSuchType"):
        schema_text("uav_crowd_msgs/msg/NoSuchType")
    with pytest.raises(ValueError, match="type_name"):
        schema_text("UavStatus")


def test_service_event_schema_is_the_generated_type_with_both_halves_of_the_srv():
    text = schema_text("uav_crowd_msgs/srv/PlanRoute_Event")
    parts = dict(split_schema(text))
    assert parts[None].split() == ["service_msgs/ServiceEventInfo", "info", "PlanRoute_Request[<=1]",
                                   "request", "PlanRoute_Response[<=1]", "response"]
    request, response = parts["uav_crowd_msgs/srv/PlanRoute_Request"], parts["uav_crowd_msgs/srv/PlanRoute_Response"]
    assert "uav_crowd_msgs/Cell start" in request and "uint8 ALGO_GA_ACO=2" in request
    assert "bool success" in response and "uav_crowd_msgs/Cell[] waypoints" in response
    assert "---" not in request + response and "bool success" not in request
    assert {"service_msgs/msg/ServiceEventInfo", "builtin_interfaces/msg/Time", "uav_crowd_msgs/msg/Cell"} <= set(parts)
    with pytest.raises(ValueError, match="type_name"):
        schema_text("uav_crowd_msgs/srv/PlanRoute")   # a service is no message; its parts are


DECODE_WITHOUT_PROJECT = textwrap.dedent("""
    import json, sys
    try:
        import uav_crowd_msgs
        sys.exit("uav_crowd_msgs importable: not a test without the project")
    except ImportError:
        pass
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.typesys import Stores, get_typestore, get_types_from_msg
    out = {"mcap_ros2": [], "rosbags": [], "schemas": {}}
    store = get_typestore(Stores.EMPTY)
    with open(sys.argv[1], "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        out["profile"] = reader.get_header().profile
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            out["schemas"][schema.name] = [schema.encoding, channel.message_encoding]
            if schema.name not in store.types:
                store.register(get_types_from_msg(schema.data.decode(), schema.name))
            other = store.deserialize_cdr(message.data, schema.name)
            if channel.topic == "/uav/status":
                out["mcap_ros2"].append([decoded.seq, decoded.cell.y, decoded.task_id])
                out["rosbags"].append([other.seq, other.cell.y, other.task_id])
            else:
                out["mcap_ros2"].append(["tick", decoded.tick, decoded.uavs[0].reached, decoded.uavs[0].energy])
                out["rosbags"].append(["tick", other.tick, bool(other.uavs[0].reached), other.uavs[0].energy])
    print(json.dumps(out))
""")


def test_recording_decodes_with_mcap_ros2_and_rosbags_from_its_schemas_alone(tmp_path):
    path = tmp_path / "small.mcap"
    _write_small_bag(path)
    # -I: no PYTHONPATH, so neither this project's messages nor rclpy can be imported there.
    run = subprocess.run([sys.executable, "-I", "-c", DECODE_WITHOUT_PROJECT, str(path)],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    assert out["profile"] == "ros2"
    assert out["schemas"] == {STATUS: ["ros2msg", "cdr"], TICK: ["ros2msg", "cdr"]}
    assert out["mcap_ros2"] == out["rosbags"]
    status = [r for r in out["mcap_ros2"] if len(r) == 3]
    assert status == [[i, 2 * i, f"task-{i}"] for i in range(6)]
    assert [r for r in out["mcap_ros2"] if len(r) == 4] == [["tick", i, bool(i % 2), 0.5] for i in range(4)]


def test_summary_counts_times_and_cli(tmp_path):
    path = tmp_path / "small.mcap"
    t0 = _write_small_bag(path)
    s = summarize(str(path))
    assert s.complete and s.profile == "ros2" and s.message_count == 10
    assert s.counts() == {names.UAV_STATUS: 6, names.WORLD_TICK: 4}
    assert {t.type_name for t in s.topics} == {STATUS, TICK}
    assert s.start_ns == t0 and s.end_ns == t0 + 10 * 10_000_000
    assert s.duration_s == pytest.approx(0.1)
    cli = subprocess.run([sys.executable, "-m", "sim_world.recording.summary", str(path), "--json"],
                         capture_output=True, text=True, timeout=60)
    assert cli.returncode == 0, cli.stderr
    assert json.loads(cli.stdout)["topics"][0]["message_count"] == 6
    table = subprocess.run([sys.executable, "-m", "sim_world.recording.summary", str(path)],
                           capture_output=True, text=True, timeout=60).stdout
    assert "/world/tick" in table and "Duration:    0.100 s" in table
    recorded = [(topic, m) for topic, _t, m, _lt in iter_messages(str(path), [names.UAV_STATUS])]
    assert recorded == [(names.UAV_STATUS, _status(i)) for i in range(6)]


KILLED_WRITER = textwrap.dedent("""
    import struct, sys, time
    from sim_world.recording.writer import McapBagWriter
    w = McapBagWriter(sys.argv[1], chunk_size=4096, flush_interval_s=0.05)
    i = 0
    while True:
        w.write("/cell", "uav_crowd_msgs/msg/Cell", b"\\x00\\x01\\x00\\x00" + struct.pack("<ii", i, -i),
                time.time_ns())
        i += 1
        if i == 2000:
            w.flush()
            print("ready", flush=True)
        if i % 100 == 0:
            time.sleep(0.001)
""")


def test_sigkilled_writer_leaves_its_written_chunks_readable(tmp_path):
    path = tmp_path / "killed.mcap"
    proc = subprocess.Popen([sys.executable, "-c", KILLED_WRITER, str(path)], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(0.2)
    finally:
        proc.kill()
        proc.wait(timeout=10)
    assert proc.returncode == -signal.SIGKILL and not has_summary(str(path))
    values = []
    with open(path, "rb") as f:
        with pytest.raises(McapError):  # the reader stops where the file was cut (EndOfFile)
            for _schema, channel, message in NonSeekingReader(f).iter_messages(log_time_order=False):
                values.append(struct.unpack("<ii", message.data[4:12]))
    assert len(values) >= 2000 and values == [(i, -i) for i in range(len(values))]
    s = summarize(str(path))
    assert not s.complete and s.counts() == {"/cell": len(values)}


def _recorder_process(out, *params):
    args = [sys.executable, "-m", "sim_world.recording.recorder", "--ros-args", "-p", f"output:={out}"]
    for p in params:
        args += ["-p", p]
    return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_recorder_process_closes_an_indexed_file_on_signal(ros_context, spin_until, tmp_path, sig):
    path = tmp_path / "rec.mcap"
    proc = _recorder_process(path, "chunk_size_kib:=64")
    node = rclpy.create_node("pub", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    try:
        pub = node.create_publisher(msgs.UavStatus, names.UAV_STATUS, qos.LOCKSTEP)
        assert spin_until(executor, lambda: pub.get_subscription_count() > 0, timeout_s=20.0), "recorder never subscribed"
        for i in range(300):
            pub.publish(_status(i))
        spin_until(executor, lambda: False, timeout_s=1.0)
        proc.send_signal(sig)
        output, _ = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
        executor.remove_node(node)
        node.destroy_node()
    assert proc.returncode == 0, output
    assert has_summary(str(path)), output
    s = summarize(str(path))
    assert s.complete and s.counts() == {names.UAV_STATUS: 300}
    assert "recorded 300 messages on 1 topics" in output


def _nodes_on_one_executor(context, *node_names):
    executor = SingleThreadedExecutor(context=context)
    nodes = [rclpy.create_node(name, context=context) for name in node_names]
    for n in nodes:
        executor.add_node(n)
    return executor, nodes


def _destroy(executor, nodes):
    for n in nodes:
        executor.remove_node(n)
        n.destroy_node()


def test_graph_recorder_counts_equal_published_and_latched_map_is_caught(ros_context, spin_until, tmp_path):
    path = tmp_path / "graph.mcap"
    executor, (pub_node, rec_node) = _nodes_on_one_executor(ros_context, "talker", "recorder_test")
    map_pub = pub_node.create_publisher(msgs.GridMap, names.WORLD_MAP, qos.MAP)
    map_pub.publish(msgs.GridMap(episode=1, version=4, size=8))  # before the recorder exists
    status_pub = pub_node.create_publisher(msgs.UavStatus, names.UAV_STATUS, qos.LOCKSTEP)
    tick_pub = pub_node.create_publisher(msgs.WorldTick, names.WORLD_TICK, qos.LOCKSTEP)
    writer = McapBagWriter(str(path))
    recorder = GraphRecorder(rec_node, writer, exclude=("/rosout", "/parameter_events"))
    try:
        assert spin_until(executor, lambda: status_pub.get_subscription_count() > 0
                          and tick_pub.get_subscription_count() > 0, timeout_s=15.0)
        published = {names.UAV_STATUS: 500, names.WORLD_TICK: 50, names.WORLD_MAP: 1}
        for i in range(500):
            status_pub.publish(_status(i))
            if i % 10 == 0:
                tick_pub.publish(_tick(i // 10))
            if i % 50 == 0:
                executor.spin_once(timeout_sec=0)
        assert spin_until(executor, lambda: {t: s["received"] for t, s in recorder.stats().items()}
                          == published, timeout_s=15.0), recorder.stats()
        assert recorder.loss(published) == {}
        assert recorder.stats()[names.UAV_STATUS]["seq_gaps"] == 0
        # loss is reported when a publisher says it sent more than arrived
        assert recorder.loss({**published, names.UAV_STATUS: 503}) == {names.UAV_STATUS: 3}
    finally:
        recorder.stop()
        writer.close()
        _destroy(executor, (pub_node, rec_node))
    assert summarize(str(path)).counts() == published
    with open(path, "rb") as f:
        ticks = [m.log_time for _s, c, m in make_reader(f).iter_messages(topics=[names.UAV_STATUS])]
    assert ticks == sorted(ticks)
    seqs = [m.seq for t, _ty, m, _lt in iter_messages(str(path), [names.UAV_STATUS])]
    assert seqs == list(range(500))


def test_a_burst_the_recorder_has_not_taken_yet_is_kept_whole(ros_context, spin_until, tmp_path):
    """5,000 statuses published before the recorder's executor runs once: its readers hold
    them all (DEPTH), then it takes them a few hundred per wake-up."""
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    burst = 5000
    executor, (pub_node, rec_node) = _nodes_on_one_executor(ros_context, "burster", "recorder_burst")
    status_pub = pub_node.create_publisher(msgs.UavStatus, names.UAV_STATUS, QoSProfile(
        depth=burst, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE))
    writer = McapBagWriter(str(tmp_path / "burst.mcap"))
    recorder = GraphRecorder(rec_node, writer, topics=[names.UAV_STATUS])
    try:
        assert spin_until(executor, lambda: status_pub.get_subscription_count() > 0, timeout_s=15.0)
        for i in range(burst):
            status_pub.publish(_status(i))
        assert spin_until(executor, lambda: recorder.stats()[names.UAV_STATUS]["received"] == burst,
                          timeout_s=30.0), recorder.stats()
        assert recorder.stats()[names.UAV_STATUS]["seq_gaps"] == 0
    finally:
        recorder.stop()
        writer.close()
        _destroy(executor, (pub_node, rec_node))
    assert summarize(str(tmp_path / "burst.mcap")).counts() == {names.UAV_STATUS: burst}


def test_shared_endpoints_record_each_message_once_and_take_over_a_discovered_topic(ros_context, spin_until, tmp_path):
    """A node that records the topics it publishes or takes itself (the world node)."""
    path = tmp_path / "shared.mcap"
    executor, (node, other) = _nodes_on_one_executor(ros_context, "shares_its_endpoints", "agent_like")
    status_pub = other.create_publisher(msgs.UavStatus, names.UAV_STATUS, qos.LOCKSTEP)
    tick_pub = node.create_publisher(msgs.WorldTick, names.WORLD_TICK, qos.LOCKSTEP)
    writer = McapBagWriter(str(path))
    recorder = GraphRecorder(node, writer)
    try:
        assert spin_until(executor, lambda: names.UAV_STATUS in recorder._subs
                          and recorder._subs[names.UAV_STATUS] is not None, timeout_s=10.0)
        status_pub.publish(_status(0))   # recorded by the recorder's own subscription
        assert spin_until(executor, lambda: recorder.stats()[names.UAV_STATUS]["received"] == 1)
        record_tick = recorder.share(names.WORLD_TICK, "uav_crowd_msgs/msg/WorldTick", [qos.LOCKSTEP])
        record_status = recorder.share(names.UAV_STATUS, "uav_crowd_msgs/msg/UavStatus", [qos.LOCKSTEP])
        taken = []
        node.create_subscription(msgs.UavStatus, names.UAV_STATUS,
                                 lambda data, info: (record_status(data, info), taken.append(data)),
                                 qos.LOCKSTEP, raw=True)
        assert spin_until(executor, lambda: status_pub.get_subscription_count() == 1, timeout_s=10.0), \
            "the recorder's own subscription is gone: the node's endpoint took over"
        for i in range(1, 6):
            status_pub.publish(_status(i))
            data = serialize_message(_tick(i))
            tick_pub.publish(data)
            record_tick(data, {})
        assert spin_until(executor, lambda: len(taken) == 5)
        for _ in range(30):   # a discovery round must not subscribe the shared topics again
            executor.spin_once(timeout_sec=0.01)
        recorder.discover()
        assert status_pub.get_subscription_count() == 1
        assert tick_pub.get_subscription_count() == 0
    finally:
        recorder.stop()
        writer.close()
        _destroy(executor, (node, other))
    assert summarize(str(path)).counts() == {names.UAV_STATUS: 6, names.WORLD_TICK: 5}
    seqs = [m.seq for t, _ty, m, _lt in iter_messages(str(path), [names.UAV_STATUS])]
    assert seqs == list(range(6))


def test_replay_republishes_filtered_faster_and_in_order(ros_context, spin_until, tmp_path):
    path = tmp_path / "replay.mcap"
    step_ns = 50_000_000
    _write_small_bag(path, n_status=20, n_tick=20, step_ns=step_ns)  # statuses 2*step apart: 1.9 s span
    node = rclpy.create_node("listener", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    got, ticks = [], []
    node.create_subscription(msgs.UavStatus, names.UAV_STATUS, lambda m: got.append((time.monotonic(), m)), qos.LOCKSTEP)
    node.create_subscription(msgs.WorldTick, names.WORLD_TICK, ticks.append, qos.LOCKSTEP)
    proc = subprocess.Popen([sys.executable, "-m", "sim_world.recording.replay", str(path), "--rate", "4",
                             "--topics", names.UAV_STATUS, "--wait-subscribers", "15", "--delay", "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        assert spin_until(executor, lambda: len(got) == 20, timeout_s=30.0), (len(got), proc.poll())
        output, _ = proc.communicate(timeout=15)
    finally:
        if proc.poll() is None:
            proc.kill()
        executor.remove_node(node)
        node.destroy_node()
    assert proc.returncode == 0, output
    assert "replayed 20 messages on 1 topics" in output
    assert [m for _, m in got] == [_status(i) for i in range(20)] and ticks == []
    span = got[-1][0] - got[0][0]
    recorded_span = 19 * 2 * step_ns / 1e9
    assert recorded_span / 4 * 0.8 <= span < recorded_span  # scaled timing kept: faster than 1x


def test_sequence_gaps_are_reported_as_loss(ros_context, tmp_path):
    node = rclpy.create_node("gaps", context=ros_context)
    writer = McapBagWriter(str(tmp_path / "gaps.mcap"))
    recorder = GraphRecorder(node, writer, topics=[])
    recorder._stats["/x"] = TopicStats("uav_crowd_msgs/msg/Cell")
    cdr = serialize_message(msgs.Cell(x=1, y=2))
    try:
        for seq in (4, 5, 8, 9):  # 3 missed before subscribing, 6 and 7 lost
            recorder._record("/x", "uav_crowd_msgs/msg/Cell", cdr, {"publication_sequence_number": seq,
                                                                    "source_timestamp": 5, "received_timestamp": 9})
        st = recorder.stats()["/x"]
        assert (st["received"], st["seq_gaps"], st["missed_before_subscribe"]) == (4, 2, 3)
        assert recorder.loss() == {"/x": 2}
        report = recorder.report()
        assert "loss on /x: 2 messages missing" in report
        assert "not recorded on /x: 3 messages published before the first one received" in report
    finally:
        recorder.stop()
        writer.close()
        node.destroy_node()
    with open(tmp_path / "gaps.mcap", "rb") as f:
        times = [(m.log_time, m.publish_time) for _s, _c, m in make_reader(f).iter_messages()]
    assert times == [(9, 5)] * 4
