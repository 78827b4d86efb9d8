"""Faults the multi-node system survives (issue 8): an agent SIGKILLed mid-episode, the
planner absent or hung, the world SIGINTed or SIGKILLed while recording, the recorder under
load. Every node is its own process on this run's domain; every wait has a timeout and the
fixture kills whatever a test started."""
from __future__ import annotations

import argparse
import os
import re
import signal
import subprocess
import sys
import threading
import time

import pytest

from launched import Launched
from sim_world.recording.bagio import has_summary, iter_raw_messages, scan_records
from sim_world.recording.replay import iter_messages
from sim_world.recording.summary import summarize
from uav_crowd_common import names

ASSIGNED = re.compile(r"^\[orchestrator\] .*: t (\d+): (task\d+) -> (uav_\d+)$")
DROPPED = re.compile(r"tick (\d+): (uav_\d+) dropped: silent past the heartbeat deadline \(([\d.]+) ticks\)")


class Proc(Launched):
    def wait_for(self, pattern, timeout_s: float):
        """The first match of `pattern` in the output, waiting up to timeout_s (None: none;
        at once when the process ended without printing it)."""
        self.until(lambda: self.find(pattern), timeout_s)
        found = self.find(pattern)
        return found[0] if found else None

    def wait(self, timeout_s: float) -> int:
        try:
            return self.proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            pytest.fail(f"still running after {timeout_s} s:\n" + "\n".join(self.lines[-40:]))


@pytest.fixture
def start():
    """start(cmd) -> Proc; every Proc is killed when the test ends, whatever happened."""
    from conftest import TEST_DOMAIN_ID

    started: list[Proc] = []
    env = {**os.environ, "ROS_DOMAIN_ID": str(TEST_DOMAIN_ID), "PYTHONUNBUFFERED": "1",
           "RCUTILS_COLORIZED_OUTPUT": "0"}
    assert env.get("UAV_CROWD_SECRET"), "conftest sets the operator secret every process shares"

    def run(cmd):
        p = Proc(cmd, env)
        started.append(p)
        return p

    yield run
    for p in reversed(started):
        p.stop()


def launcher(*args: str) -> list[str]:
    from conftest import TEST_DOMAIN_ID

    return [sys.executable, "-m", "uav_crowd_bringup.launcher", "--domain-id", str(TEST_DOMAIN_ID), *args]


def agent_commands(n_uavs: int, seed: int, method: str = "proposed") -> list[list[str]]:
    """The agents' command lines exactly as the launcher builds them (one process each)."""
    from uav_crowd_bringup.launcher import find_executable, ros_args
    from uav_crowd_bringup.system import system_specs

    ns = argparse.Namespace(uavs=n_uavs, param=[], remap=[], nodes="agents", method=method,
                            episodes=1, seed=seed, scenario="", record="", params_file=None)
    return [[str(find_executable(s.package, s.executable)), *ros_args(s)] for s in system_specs(ns)]


def _assignments(bag):
    return [m for _t, _ty, m, _ in iter_messages(str(bag), [names.ORCH_ASSIGNMENTS])]


# ---------------------------------------------------------------- an agent SIGKILLed
@pytest.mark.slow
def test_sigkill_of_an_agent_is_dropped_in_time_and_its_task_redispatched_once(start, tmp_path):
    bag = tmp_path / "agent_killed.mcap"
    # the world waits longer than the orchestrator, so a tick's dispatch always reaches it
    system = start(launcher("--uavs", "3", "--episodes", "1", "--seed", "1", "--record", str(bag),
                            "--nodes", "world,orchestrator,planner",
                            "--param", "orchestrator:tick_timeout_s=0.5",
                            "--param", "world:tick_timeout_s=1.0"))
    agents = [start(cmd) for cmd in agent_commands(3, seed=1)]   # outside the launch: may die
    first = system.wait_for(ASSIGNED, 60.0)
    assert first, system.text()[-4000:]
    task, victim = first.group(2), first.group(3)
    agents[int(victim.split("_")[1])].proc.send_signal(signal.SIGKILL)

    assert system.wait(60.0) == 0, system.text()[-4000:]
    out = system.text()
    drops = [m for m in (DROPPED.search(line) for line in system.lines) if m]
    assert [m.group(2) for m in drops] == [victim], out[-4000:]
    drop_tick, deadline = int(drops[0].group(1)), float(drops[0].group(3))
    # the world and the orchestrator say what they missed, and count it
    assert re.search(rf"\[world\] .*no answer from \['{victim}'\]", out), out[-4000:]
    assert re.search(rf"\[world\] .*{victim} silent for 3 ticks: not waited for", out), out[-4000:]
    assert re.search(r"\[world\] .*episode 0: \d+ answers lost", out), out[-4000:]
    assert re.search(rf"\[orchestrator\] .*applied without \{{'{victim}': \(1, 0\)\}}", out), out[-4000:]
    # the episode ended and the table was printed; the recording is complete
    assert re.search(r"\[orchestrator\] .*episode 0 ended at tick \d+", out), out[-4000:]
    assert re.search(r"\[world\] mean\s+\d", out), out[-4000:]
    assert summarize(str(bag)).complete

    last_heard = max(m.tick for _t, _ty, m, _ in iter_messages(str(bag), [names.UAV_STATUS])
                     if m.uav_id == victim)
    assert 0 < drop_tick - last_heard <= deadline + 1, (last_heard, drop_tick, deadline)
    arrays = _assignments(bag)
    given = [(a.tick, a.uav_id, a.reassignment) for m in arrays for a in m.assignments if a.task_id == task]
    again = [g for g in given if g[2]]
    assert given[0][1:] == (victim, False), given
    assert len(again) == 1 and again[0][1] != victim and again[0][0] >= drop_tick, given
    withdrawn = [(m.tick, w.uav_id) for m in arrays for w in m.withdrawals if w.task_id == task]
    assert withdrawn == [(drop_tick, victim)], withdrawn
    assert arrays[-1].episode_done


# ---------------------------------------------------------------- the planner absent or hung
def _agents_fell_back(out: str, why: str) -> int:
    fallbacks = re.findall(rf"\[uav_\d\] .*: (?:{why}); flying on the policy alone", out)
    counted = sum(int(n) for n in re.findall(r"\[uav_\d\] uav_\d stats: .*planner_fallbacks (\d+)", out))
    assert fallbacks and counted == len(fallbacks), out[-4000:]
    return counted


@pytest.mark.slow
def test_without_the_planner_agents_fly_on_the_policy_alone(start):
    system = start(launcher("--uavs", "3", "--episodes", "2", "--seed", "1",
                            "--nodes", "world,orchestrator,agents"))
    assert system.wait(60.0) == 0, system.text()[-4000:]
    out = system.text()
    assert "[launch] world finished" in out
    # each waited its bounded planner_timeout_s (1 s) for the service, then flew on
    _agents_fell_back(out, rf"{names.SRV_PLAN_ROUTE} is not available within 1\.0 s")
    assert len(re.findall(r"\[orchestrator\] .*episode \d ended at tick", out)) == 2, out[-4000:]
    assert re.search(r"\[world\] mean\s+\d", out), out[-4000:]


@pytest.mark.slow
def test_a_hung_planner_costs_each_agent_one_bounded_wait(start, ros_context):
    """The planner here is a PlanRoute server in this process that takes every request and
    never answers (a coroutine waiting on a future nobody completes), so the executor is free."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.task import Future

    from uav_crowd_common import qos
    from uav_crowd_msgs.srv import PlanRoute

    # long enough for the agents' clients to match this server first (discovery can lag
    # ~2 s behind the node appearing in the graph under load), so requests reach it and hang
    timeout_s, never, requests = 3.0, Future(), []

    async def hang(req, res):
        requests.append(req)
        await never
        return res

    node = rclpy.create_node(names.NODE_PLANNER, context=ros_context)
    node.create_service(PlanRoute, names.SRV_PLAN_ROUTE, hang, qos_profile=qos.SERVICE)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    try:
        params = [a for i in range(3) for a in ("--param", f"uav_{i}:planner_timeout_s={timeout_s}")]
        system = start(launcher("--uavs", "3", "--episodes", "2", "--seed", "1",
                                "--nodes", "world,orchestrator,agents",
                                "--param", "world:wait_for_planner=true",
                                "--param", "world:tick_timeout_s=6.0", *params))   # > the planner wait
        assert system.wait(60.0) == 0, system.text()[-4000:]
    finally:
        executor.shutdown(timeout_sec=5.0)
        node.destroy_node()
        spinner.join(timeout=5.0)
    out = system.text()
    assert re.search(r"\[world\] .*discovered all 6 peers: orchestrator, planner, viz", out), out[-4000:]
    # every route asked for fell back after its bounded wait: "no route within" once the hung
    # server took the request; "not available" while rclpy holds the server as busy
    n = _agents_fell_back(out, rf"no route within {timeout_s} s|/planner/plan_route is not available within {timeout_s} s")
    assert n > 0 and re.search(rf"no route within {timeout_s} s", out), out[-4000:]
    assert len(re.findall(r"\[orchestrator\] .*episode \d ended at tick", out)) == 2, out[-4000:]
    assert re.search(r"\[world\] mean\s+\d", out), out[-4000:]


# ---------------------------------------------------------------- the world signalled
def _long_run(start, bag, *extra):
    system = start(launcher("--uavs", "2", "--episodes", "1000", "--seed", "2", "--record", str(bag), *extra))
    assert system.wait_for(r"^\[orchestrator\] .*episode 1: G", 60.0), system.text()[-4000:]
    return system, system.pids()["world"]


@pytest.mark.slow
def test_sigint_to_the_world_leaves_a_complete_indexed_recording(start, tmp_path):
    bag = tmp_path / "sigint.mcap"
    system, world = _long_run(start, bag)
    os.kill(world, signal.SIGINT)
    assert system.wait(30.0) == 0, system.text()[-4000:]
    out = system.text()
    assert "[launch] world finished" in out
    assert has_summary(str(bag))
    s = summarize(str(bag))
    assert s.complete and s.counts()[names.WORLD_TICK] > 0 and s.counts()[names.UAV_ACTION] > 0
    recorded = re.search(r"\[world\] recorded (\d+) messages on \d+ topics", out)
    assert recorded and int(recorded.group(1)) == sum(s.counts().values()), out[-4000:]


@pytest.mark.slow
def test_sigkill_to_the_world_leaves_its_written_chunks_readable(start, tmp_path):
    bag = tmp_path / "sigkill.mcap"
    system, world = _long_run(start, bag)
    time.sleep(1.5)   # past the writer's flush interval (1 s): chunks are on disk
    os.kill(world, signal.SIGKILL)
    assert system.wait(30.0) != 0
    assert "node world crashed (signal SIGKILL)" in system.text()
    records, complete = scan_records(str(bag))
    assert records and not complete
    ticks = [m for m in iter_raw_messages(str(bag), [names.WORLD_TICK])]
    assert ticks and all(m.data for m in ticks)
    s = summarize(str(bag))
    assert not s.complete and s.counts()[names.WORLD_TICK] == len(ticks)


# ---------------------------------------------------------------- the recorder under load
@pytest.mark.slow
def test_the_world_recorder_under_load_records_or_reports_every_message(start, tmp_path, ros_context):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    from uav_crowd_msgs.msg import UavStatus

    n, topic = 20000, "/test/load"
    bag = tmp_path / "load.mcap"
    system, world = _long_run(start, bag)
    node = rclpy.create_node("load_blaster", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    try:
        # reliable, keep-last 10: a writer that outruns the recorder overwrites samples, which
        # the recorder sees as gaps in the publication sequence numbers
        pub = node.create_publisher(UavStatus, topic, QoSProfile(
            depth=10, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE))
        deadline = time.monotonic() + 20.0
        while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        assert pub.get_subscription_count() > 0, "the world's recorder never subscribed"
        for i in range(n):
            pub.publish(UavStatus(uav_id="blaster", tick=i, seq=i + 1))
        time.sleep(2.0)   # the last samples are delivered reliably
        os.kill(world, signal.SIGINT)
        assert system.wait(30.0) == 0, system.text()[-4000:]
    finally:
        executor.remove_node(node)
        executor.shutdown()
        node.destroy_node()
    out = system.text()
    recorded = summarize(str(bag)).counts().get(topic, 0)
    loss = re.search(rf"\[world\] loss on {topic}: (\d+) messages missing", out)
    before = re.search(rf"\[world\] not recorded on {topic}: (\d+) messages published before", out)
    reported = sum(int(m.group(1)) for m in (loss, before) if m)
    print(f"recorder under load: {n} published, {recorded} recorded, {reported} reported lost")
    assert recorded > 0 and recorded + reported == n, (recorded, reported, out[-3000:])
    ticks = [m.tick for _t, _ty, m, _ in iter_messages(str(bag), [topic])]
    assert ticks == sorted(ticks) and ticks[-1] == n - 1
