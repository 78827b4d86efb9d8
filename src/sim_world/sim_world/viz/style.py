"""How a run looks, in one place: occupancy values, colours by owner kind, UAV state and task
state (RGBA, 0..1). The live markers and bag_render both take their colours from here."""
from __future__ import annotations

from uav_crowd_msgs.msg import GridMap, Task, UavStatus

# nav_msgs/OccupancyGrid values (0..100): the two zone modes distinct from each other
FREE, OBSTACLE = 0, 100
ZONE_HARD, ZONE_PENALTY = 70, 40
# The map's frame; 1 cell = 1 m, cell (x, y) spans [x, x+1] x [y, y+1].
RESOLUTION_M = 1.0

TASK_QUEUED, TASK_COMPLETED = Task.TASK_QUEUED, Task.TASK_COMPLETED
TASK_COLORS = {
    Task.TASK_QUEUED: (0.55, 0.55, 0.55, 0.9),
    Task.TASK_ASSIGNED: (1.0, 0.65, 0.0, 0.9),
    Task.TASK_IN_PROGRESS: (0.1, 0.45, 1.0, 0.9),
    Task.TASK_COMPLETED: (0.1, 0.75, 0.2, 0.9),
    Task.TASK_FAILED: (0.85, 0.1, 0.1, 0.9),
    Task.TASK_REASSIGNED: (0.8, 0.2, 0.8, 0.9),
    Task.TASK_EXPIRED: (0.25, 0.25, 0.25, 0.9),
}
TASK_NAMES = {Task.TASK_QUEUED: "queued", Task.TASK_ASSIGNED: "assigned",
              Task.TASK_IN_PROGRESS: "in progress", Task.TASK_COMPLETED: "completed",
              Task.TASK_FAILED: "failed", Task.TASK_REASSIGNED: "reassigned",
              Task.TASK_EXPIRED: "expired"}

OWNER_COLORS = {"individual": (0.15, 0.35, 0.95), "enterprise": (0.1, 0.65, 0.6),
                "public": (0.55, 0.2, 0.85), "": (0.4, 0.4, 0.4)}
# A UAV's state sets how strongly its owner colour shows, or overrides it.
STATE_ALPHA = {UavStatus.STATE_IDLE: 0.55, UavStatus.STATE_EN_ROUTE: 1.0, UavStatus.STATE_DONE: 0.35}
STATE_OVERRIDE = {UavStatus.STATE_STOPPED: (0.9, 0.1, 0.1), UavStatus.STATE_DROPPED: (0.2, 0.2, 0.2)}
STATE_NAMES = {UavStatus.STATE_IDLE: "idle", UavStatus.STATE_EN_ROUTE: "en route",
               UavStatus.STATE_DONE: "done", UavStatus.STATE_STOPPED: "stopped",
               UavStatus.STATE_DROPPED: "dropped"}

REGION_COLOR = (0.95, 0.3, 0.3, 0.25)
ZONE_COLORS = {False: (0.98, 0.75, 0.47), True: (0.99, 0.87, 0.65)}   # penalty_zones -> RGB
TEXT_COLOR = (1.0, 1.0, 1.0, 1.0)
PENALTY_MODE = GridMap.ZONE_PENALTY


def uav_color(owner_kind: str, state: int):
    """RGBA of a UAV: its owner kind's colour, faded by state; red stopped, grey dropped."""
    if state in STATE_OVERRIDE:
        return (*STATE_OVERRIDE[state], 1.0)
    return (*OWNER_COLORS.get(owner_kind, OWNER_COLORS[""]), STATE_ALPHA.get(state, 1.0))


def route_color(owner_kind: str):
    return (*OWNER_COLORS.get(owner_kind, OWNER_COLORS[""]), 0.8)


def rgb255(color, background=(1.0, 1.0, 1.0)):
    """An RGBA colour blended over `background`, as 0..255 RGB (for the renderer)."""
    r, g, b = color[:3]
    a = color[3] if len(color) > 3 else 1.0
    return tuple(int(round(255 * (a * c + (1 - a) * bg))) for c, bg in zip((r, g, b), background))
