"""benchmarks/rogue_under_load.py: the planner's refusing replies, read from a recording."""
from __future__ import annotations

import pathlib
import sys

from rclpy.serialization import serialize_message

from sim_world.recording.writer import McapBagWriter
from uav_crowd_msgs.srv import PlanRoute

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "benchmarks"))
import rogue_under_load  # noqa: E402

TOPIC, TYPE = "/planner/plan_route/_service_event", "uav_crowd_msgs/srv/PlanRoute_Event"


def test_only_the_refusing_replies_are_counted(tmp_path):
    refused = "request made for map version 3, but the planner holds version 2"
    events = [PlanRoute.Event(request=[PlanRoute.Request(map_version=3)]),
              PlanRoute.Event(response=[PlanRoute.Response(success=True, message="route found")]),
              PlanRoute.Event(response=[PlanRoute.Response(success=False, message=refused)])]
    with McapBagWriter(str(tmp_path / "run.mcap")) as w:
        for i, event in enumerate(events):
            w.write(TOPIC, TYPE, serialize_message(event), 1000 + i, 1000 + i)
    assert rogue_under_load.refused_routes(tmp_path / "run.mcap") == [refused]
