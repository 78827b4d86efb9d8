"""benchmarks/tick_phases.py: the four legs of each lockstep tick, from a recording's stamps."""
from __future__ import annotations

import pathlib
import sys

import pytest
from rclpy.serialization import serialize_message

import uav_crowd_msgs.msg as msgs
from sim_world.recording.writer import McapBagWriter
from uav_crowd_common import names

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "benchmarks"))
import tick_phases  # noqa: E402

MS = 1_000_000
TYPES = {names.WORLD_TICK: "uav_crowd_msgs/msg/WorldTick", names.UAV_STATUS: "uav_crowd_msgs/msg/UavStatus",
         names.ORCH_ASSIGNMENTS: "uav_crowd_msgs/msg/AssignmentArray", names.UAV_ACTION: "uav_crowd_msgs/msg/UavAction"}


def _bag(path, ticks: int) -> None:
    """Tick t at 20t ms; two agents' statuses at +1, +4 ms, the assignments at +6, their actions
    at +7, +9 (so: fan-out 4, orchestrator 2, fan-out 3, world 11, tick 20 ms)."""
    t0 = 1_700_000_000_000 * MS
    with McapBagWriter(str(path)) as w:
        def put(topic, msg, at_ms):
            w.write(topic, TYPES[topic], serialize_message(msg), t0 + at_ms * MS, t0 + at_ms * MS)
        for t in range(ticks):
            base = 20 * t
            put(names.WORLD_TICK, msgs.WorldTick(episode=0, tick=t), base)
            for uav, dt in (("uav_1", 4), ("uav_0", 1)):   # arrival order does not matter
                put(names.UAV_STATUS, msgs.UavStatus(uav_id=uav, episode=0, tick=t), base + dt)
            put(names.ORCH_ASSIGNMENTS, msgs.AssignmentArray(episode=0, tick=t), base + 6)
            for uav, dt in (("uav_0", 7), ("uav_1", 9)):
                put(names.UAV_ACTION, msgs.UavAction(uav_id=uav, episode=0, tick=t), base + dt)


def test_each_leg_ends_at_the_last_of_its_messages(tmp_path):
    _bag(tmp_path / "run.mcap", ticks=6)
    rows = tick_phases.phases(str(tmp_path / "run.mcap"))
    # ticks 0-4 have a next tick, the first 2 are start-up: ticks 2, 3, 4
    assert list(rows) == [0] and len(rows[0]) == 3
    for row in rows[0]:
        assert row == pytest.approx((4.0, 2.0, 3.0, 11.0, 20.0), abs=1e-3)   # ns stamps in float ms
