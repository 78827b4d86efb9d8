"""Service requests and responses are recorded (service introspection), decodable from the
bag's schemas alone, and the registration events carry no credential token."""
from __future__ import annotations

import json
import re
import subprocess
import sys

from service_msgs.msg import ServiceEventInfo
from uav_crowd_msgs.srv import PlanRoute

from sim_world.recording.bagio import iter_raw_messages
from sim_world.recording.replay import iter_messages

from stock_reader import stock_reader

N_UAVS = 3
PLAN, REGISTER, SUBMIT = ("/planner/plan_route/_service_event", "/orchestrator/register_uav/_service_event",
                          "/orchestrator/submit_task/_service_event")

DECODE_WITHOUT_PROJECT = stock_reader("""
    out.setdefault(channel.topic, []).append([int(msg.info.event_type), len(msg.request), len(msg.response)])
""")


def _events(bag, topic):
    return [msg for _t, _type, msg, _ in iter_messages(str(bag), [topic])]


def test_service_events_are_recorded_and_decodable(tmp_path):
    from conftest import TEST_DOMAIN_ID

    bag = tmp_path / "services.mcap"
    run = subprocess.run([sys.executable, "-m", "uav_crowd_bringup.launcher", "--uavs", str(N_UAVS),
                          "--episodes", "1", "--seed", "3", "--domain-id", str(TEST_DOMAIN_ID),
                          "--record", str(bag)], capture_output=True, text=True, timeout=240)
    assert run.returncode == 0, run.stdout[-4000:]
    plans_made = sum(int(n) for n in re.findall(r"stats: .*?\bplans (\d+)", run.stdout))
    assert plans_made >= 1, run.stdout[-2000:]

    plan = _events(bag, PLAN)
    requests = [e for e in plan if e.info.event_type == ServiceEventInfo.REQUEST_RECEIVED]
    responses = [e for e in plan if e.info.event_type == ServiceEventInfo.RESPONSE_SENT]
    assert len(requests) == len(responses) == plans_made, "one request and one response per plan"
    key = lambda e: (bytes(e.info.client_gid), e.info.sequence_number)  # noqa: E731
    asked = {key(e): e.request[0] for e in requests}
    assert set(asked) == {key(e) for e in responses}, "every response answers a recorded request"
    assert all(r.algorithm == PlanRoute.Request.ALGO_GA_ACO for r in asked.values())
    for e in responses:
        route, req = e.response[0], asked[key(e)]
        assert route.success, route.message
        assert (route.waypoints[0], route.waypoints[-1]) == (req.start, req.goal)

    submit = _events(bag, SUBMIT)
    submitted = [e.request[0].task.task_id for e in submit if e.info.event_type == ServiceEventInfo.REQUEST_RECEIVED]
    assert submitted and len(set(submitted)) == len(submitted)
    assert sum(e.info.event_type == ServiceEventInfo.RESPONSE_SENT and e.response[0].accepted
               for e in submit) == len(submitted)

    register = _events(bag, REGISTER)
    assert len(register) == 2 * N_UAVS
    assert all(len(e.request) == 0 and len(e.response) == 0 for e in register), "metadata only"
    assert not any(b"v1|uav_" in m.data for m in iter_raw_messages(str(bag))), \
        "no credential token anywhere in the recording"

    # -I: neither this project's messages nor rclpy importable; the schemas alone decode them
    dec = subprocess.run([sys.executable, "-I", "-c", DECODE_WITHOUT_PROJECT, str(bag), PLAN, SUBMIT, REGISTER],
                         capture_output=True, text=True, timeout=60)
    assert dec.returncode == 0, dec.stderr
    out = json.loads(dec.stdout)
    assert sorted(out[PLAN]) == sorted([[int(e.info.event_type), len(e.request), len(e.response)] for e in plan])
    assert len(out[SUBMIT]) == len(submit) and len(out[REGISTER]) == len(register)
