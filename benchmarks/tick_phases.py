"""Where a lockstep tick's time goes, from a recording: the four legs of each tick.

For every tick t of every episode (the first 2 of each left out as start-up), from the DDS
source timestamps the world's recorder kept:
  fan-out 1    WorldTick t -> the last /uav/status of tick t (every agent has answered)
  orchestrator the last status -> AssignmentArray t
  fan-out 2    AssignmentArray t -> the last /uav/action of tick t
  world        the last action -> WorldTick t + 1
and the whole tick, as medians per episode, in ms. Compare the fan-outs with
`benchmarks/dds_fanout.py`'s bare N-way fan-out/fan-in.
Usage: python benchmarks/tick_phases.py RECORDING.mcap [...]
  (a recording: `python -m uav_crowd_bringup.launcher --uavs 10 --record run.mcap ...`)
"""
from __future__ import annotations

import collections
import pathlib
import statistics
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src" / "sim_world"))

LEGS = ("fan-out 1", "orchestrator", "fan-out 2", "world", "tick")
START_UP = 2


def phases(bag: str) -> dict:
    """episode -> [(fan-out 1, orchestrator, fan-out 2, world, tick) in ms, per tick]."""
    from rclpy.serialization import deserialize_message
    from uav_crowd_msgs.msg import AssignmentArray, UavAction, UavStatus, WorldTick

    from sim_world.recording.bagio import iter_raw_messages
    from uav_crowd_common import names

    types = {names.WORLD_TICK: WorldTick, names.UAV_STATUS: UavStatus,
             names.ORCH_ASSIGNMENTS: AssignmentArray, names.UAV_ACTION: UavAction}
    seen = collections.defaultdict(lambda: collections.defaultdict(list))
    for m in iter_raw_messages(bag, list(types)):
        msg = deserialize_message(m.data, types[m.topic])
        seen[(int(msg.episode), int(msg.tick))][m.topic].append(m.publish_time / 1e6)
    out = collections.defaultdict(list)
    for (episode, t), at in sorted(seen.items()):
        nxt = seen.get((episode, t + 1), {}).get(names.WORLD_TICK)
        if not (nxt and all(at.get(topic) for topic in types)):
            continue
        tick, status = at[names.WORLD_TICK][0], max(at[names.UAV_STATUS])
        assign, action = at[names.ORCH_ASSIGNMENTS][0], max(at[names.UAV_ACTION])
        out[episode].append((status - tick, assign - status, action - assign, nxt[0] - action, nxt[0] - tick))
    return {episode: rows[START_UP:] for episode, rows in out.items() if rows[START_UP:]}


def main() -> None:
    if len(sys.argv) < 2:
        raise SystemExit(__doc__)
    for bag in sys.argv[1:]:
        for episode, rows in phases(bag).items():
            medians = [statistics.median(column) for column in zip(*rows)]
            print(f"{pathlib.Path(bag).name} episode {episode} ({len(rows)} ticks), medians in ms: "
                  + ", ".join(f"{leg} {value:.1f}" for leg, value in zip(LEGS, medians)))


if __name__ == "__main__":
    main()
