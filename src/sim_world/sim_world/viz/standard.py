"""The contents of the standard messages (nav_msgs/OccupancyGrid, visualization_msgs/Marker,
nav_msgs/Path) from a Scene, as plain values (no rclpy); sim_world.viz.messages wraps them.

Frame `map`: 1 cell = 1 m with the grid's corner at the origin, so cell (x, y) is centred at
(x + 0.5, y + 0.5); z is up (north +y, as in the simulator)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, List, Tuple

from . import style
from .scene import GridView, Scene

SPHERE, CYLINDER, TEXT, LINE_STRIP = "sphere", "cylinder", "text", "line_strip"
UAV_Z, TASK_Z, ROUTE_Z = 1.0, 0.3, 0.6
UAV_NS_PREFIX, LABELS_NS = "uavs/", "uav_labels"   # a UAV's sphere is in uavs/<owner kind>


@dataclass
class Mark:
    """One visualization_msgs/Marker (action ADD)."""
    ns: str
    id: int
    kind: str
    position: Tuple[float, float, float]
    scale: Tuple[float, float, float]
    color: Tuple[float, float, float, float]
    text: str = ""
    points: List[Tuple[float, float, float]] = field(default_factory=list)


def centre(cell, z: float = 0.0) -> Tuple[float, float, float]:
    return (cell[0] + 0.5, cell[1] + 0.5, z)


def occupancy(grid: GridView) -> List[int]:
    """OccupancyGrid.data: row-major from cell (0, 0), index = y * size + x."""
    g = grid.size
    data = [style.FREE] * (g * g)
    zone = style.ZONE_PENALTY if grid.penalty_zones else style.ZONE_HARD
    for x, y in grid.restricted:
        data[y * g + x] = zone
    for x, y in grid.obstacles:
        data[y * g + x] = style.OBSTACLE
    return data


def uav_label(u) -> str:
    rep = "?" if math.isnan(u.rep) else f"{u.rep:.2f}"
    return f"{u.uav_id}\nE {u.energy:.2f} rep {rep}"


def uav_marks(scene: Scene) -> List[Mark]:
    """A sphere per UAV (colour by owner kind and state), its label, and its trail. The
    namespace names the owner kind, so a viewer can show or hide one kind."""
    out: List[Mark] = []
    for i, u in enumerate(sorted(scene.uavs.values(), key=lambda v: _order(v.uav_id))):
        ns = f"{UAV_NS_PREFIX}{u.owner_kind or 'unknown'}"
        color = style.uav_color(u.owner_kind, u.state)
        out.append(Mark(ns, i, SPHERE, centre(u.cell, UAV_Z), (0.8, 0.8, 0.8), color))
        out.append(Mark(LABELS_NS, i, TEXT, centre(u.cell, UAV_Z + 1.0), (0.0, 0.0, 0.6),
                        style.TEXT_COLOR, text=uav_label(u)))
        if len(u.trail) > 1:
            out.append(Mark("uav_trails", i, LINE_STRIP, (0.0, 0.0, 0.0), (0.12, 0.0, 0.0),
                            (*color[:3], 0.5), points=[centre(c, UAV_Z) for c in u.trail]))
    return out


def task_marks(scene: Scene) -> List[Mark]:
    """The disaster region (a flat disc) and a post per task goal, coloured by task state."""
    out: List[Mark] = []
    grid = scene.grid
    if grid is not None:
        d = 2.0 * grid.region_radius + 1.0
        out.append(Mark("region", 0, CYLINDER, centre(grid.region_center, 0.02), (d, d, 0.04),
                        style.REGION_COLOR))
    for i, t in enumerate(scene.tasks):
        color = style.TASK_COLORS.get(t.state, style.TASK_COLORS[style.TASK_QUEUED])
        out.append(Mark("tasks", i, CYLINDER, centre(t.goal, TASK_Z), (0.6, 0.6, 2 * TASK_Z), color))
        out.append(Mark("task_labels", i, TEXT, centre(t.goal, 2 * TASK_Z + 0.4), (0.0, 0.0, 0.45),
                        style.TEXT_COLOR, text=f"{t.task_id} {style.TASK_NAMES.get(t.state, '?')}"))
    return out


def route_points(scene: Scene) -> Dict[str, List[Tuple[float, float, float]]]:
    """uav_id -> its current route's cell centres (empty: none), for every UAV seen."""
    return {uav_id: [centre(c, ROUTE_Z) for c in scene.routes.get(uav_id, [])]
            for uav_id in sorted(set(scene.uavs) | set(scene.routes), key=_order)}


def _order(uav_id: str):
    """uav_10 after uav_9."""
    head = uav_id.rstrip("0123456789")
    tail = uav_id[len(head):]
    return (head, int(tail) if tail else -1)
