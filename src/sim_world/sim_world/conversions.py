"""sim_world core dataclasses <-> uav_crowd_msgs messages."""
from __future__ import annotations

import numpy as np

from uav_crowd_msgs.msg import Cell
from uav_crowd_msgs.msg import GridMap as GridMapMsg

from sim_world.core.grid_map import GridMap

_MODES = {"hard": GridMapMsg.ZONE_HARD, "penalty": GridMapMsg.ZONE_PENALTY}


def cell_msg(cell) -> Cell:
    return Cell(x=int(cell[0]), y=int(cell[1]))


def cell_tuple(msg: Cell) -> tuple[int, int]:
    return (int(msg.x), int(msg.y))


def _cells(mask: np.ndarray) -> list[Cell]:
    return [Cell(x=int(x), y=int(y)) for x, y in np.argwhere(mask)]


def grid_map_to_msg(grid_map: GridMap, *, episode: int = 0, t_max: int = 200,
                    action_set: int = 8, recharge_points=(), energy_reserve: float = 0.0) -> GridMapMsg:
    """recharge_points, energy_reserve: operations mode's (sim_world.core.operations.energy_rule)."""
    return GridMapMsg(
        recharge_points=[cell_msg(c) for c in recharge_points], energy_reserve=float(energy_reserve),
        episode=episode, version=int(grid_map.version), size=int(grid_map.size),
        obstacles=_cells(grid_map.obstacles), restricted=_cells(grid_map.restricted),
        restricted_mode=_MODES[grid_map.restricted_mode],
        region_center=cell_msg(grid_map.region_center),
        region_radius=float(grid_map.region_radius), t_max=int(t_max), action_set=int(action_set))


def grid_map_from_msg(msg: GridMapMsg) -> GridMap:
    """Raises ValueError on a map message that does not describe a valid grid."""
    size = int(msg.size)
    if not 4 <= size <= 1024:
        raise ValueError(f"GridMap.size must be in 4..1024, got {size}")
    masks = []
    for name in ("obstacles", "restricted"):
        mask = np.zeros((size, size), dtype=bool)
        for c in getattr(msg, name):
            if not (0 <= c.x < size and 0 <= c.y < size):
                raise ValueError(f"GridMap.{name} has cell ({c.x}, {c.y}) off the {size}x{size} grid")
            mask[c.x, c.y] = True
        masks.append(mask)
    mode = "penalty" if msg.restricted_mode == GridMapMsg.ZONE_PENALTY else "hard"
    return GridMap(size=size, obstacles=masks[0], restricted=masks[1], restricted_mode=mode,
                   region_center=cell_tuple(msg.region_center),
                   region_radius=float(msg.region_radius), version=int(msg.version))


def task_msg(task):
    """A scenario Task as the SubmitTask request carries it (ids as docs/lockstep.md names them)."""
    from uav_crowd_msgs.msg import Task as TaskMsg

    from sim_world.core.lockstep import submission

    s = submission(task)
    return TaskMsg(task_id=s["task_id"], goal=cell_msg(s["goal"]), region_radius=s["region_radius"],
                   urgency=s["urgency"], payload_required_kg=s["payload_req"],
                   deadline_tick=s["deadline_tick"], value=s["value"])


def tick_msg(stepper, episode: int, stamp):
    """WorldTick of a lockstep.WorldStepper at its current tick."""
    from uav_crowd_msgs.msg import UavObservation, WorldTick

    from uav_crowd_common.names import agent_name

    steps, collisions = stepper.totals()
    uavs = [UavObservation(uav_id=agent_name(i), cell=cell_msg(v.cell), energy=v.energy,
                           in_contact=v.in_contact, alive=v.alive, active=v.active, reached=v.reached,
                           delivery_failed=v.delivery_failed, collided=v.collided, crashed=v.crashed,
                           out_of_energy=v.out_of_energy, dropped=v.dropped)
            for i, v in enumerate(stepper.views())]
    return WorldTick(stamp=stamp, episode=int(episode), tick=int(stepper.tick), t_max=stepper.t_max,
                     map_version=int(stepper.spec.grid.version), uav_steps=steps,
                     collision_events=collisions, uavs=uavs)
