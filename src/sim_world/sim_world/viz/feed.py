"""The system's messages -> a Scene: one dispatch for the viz node and for bag_render.

`INPUTS` names every topic a viewer reads with its type; `feed(scene, topic, msg)` applies one
message and says which views it changed: MAP, UAVS, TASKS, RESULTS, or a UAV id (its route)."""
from __future__ import annotations

from collections import defaultdict
from typing import Set

from service_msgs.msg import ServiceEventInfo

from uav_crowd_common import names

from .scene import GridView, Scene, TaskView
from .standard import LABELS_NS, UAV_NS_PREFIX
from .style import PENALTY_MODE

MAP, UAVS, TASKS, RESULTS = "map", "uavs", "tasks", "results"
INPUTS = {
    names.WORLD_MAP: "uav_crowd_msgs/msg/GridMap",
    names.WORLD_TICK: "uav_crowd_msgs/msg/WorldTick",
    names.UAV_STATUS: "uav_crowd_msgs/msg/UavStatus",
    names.ORCH_TASKS: "uav_crowd_msgs/msg/TaskArray",
    names.ORCH_ASSIGNMENTS: "uav_crowd_msgs/msg/AssignmentArray",
    names.ORCH_PAYMENTS: "uav_crowd_msgs/msg/PaymentArray",
    names.ORCH_METRICS: "uav_crowd_msgs/msg/EpisodeMetrics",
    names.SRV_PLAN_ROUTE_EVENTS: "uav_crowd_msgs/srv/PlanRoute_Event",
}
# Without these a recording cannot be drawn at all (bag_render's check).
REQUIRED = (names.WORLD_MAP, names.WORLD_TICK)


def _cell(c):
    return (int(c.x), int(c.y))


def grid_view(msg) -> GridView:
    return GridView(size=int(msg.size), obstacles=[_cell(c) for c in msg.obstacles],
                    restricted=[_cell(c) for c in msg.restricted],
                    penalty_zones=int(msg.restricted_mode) == PENALTY_MODE,
                    region_center=_cell(msg.region_center), region_radius=float(msg.region_radius),
                    t_max=int(msg.t_max))


def feed(scene: Scene, topic: str, msg) -> Set[str]:
    """Apply `msg` (received on `topic`) to `scene`; returns the views that changed."""
    if topic == names.WORLD_MAP:
        scene.set_map(int(msg.episode), grid_view(msg))
        return {MAP, UAVS, TASKS}
    if topic == names.WORLD_TICK:
        ok = scene.on_tick(int(msg.episode), int(msg.tick),
                           [(u.uav_id, _cell(u.cell), u.energy, u.alive, u.active) for u in msg.uavs])
        return {UAVS, *scene.end_routes()} if ok else set()
    if topic == names.UAV_STATUS:   # shown with the next tick: one UAV view per tick
        scene.on_status(int(msg.episode), msg.uav_id, int(msg.state), msg.rep, msg.task_id)
        return set()
    if topic == names.ORCH_TASKS:
        ok = scene.on_tasks(int(msg.episode), [
            TaskView(t.task_id, _cell(t.goal), float(t.region_radius), float(t.urgency), int(t.state),
                     t.assigned_uav) for t in msg.tasks])
        return {TASKS} if ok else set()
    if topic == names.ORCH_ASSIGNMENTS:
        return set(scene.on_assignments(
            int(msg.episode), [(a.uav_id, _cell(a.goal), [_cell(c) for c in a.waypoints]) for a in msg.assignments],
            [w.uav_id for w in msg.withdrawals]))
    if topic == names.SRV_PLAN_ROUTE_EVENTS:
        if int(msg.info.event_type) != ServiceEventInfo.RESPONSE_SENT or not msg.response or not msg.response[0].success:
            return set()
        uav_id = scene.on_route([_cell(c) for c in msg.response[0].waypoints])
        return {uav_id} if uav_id else set()
    if topic == names.ORCH_PAYMENTS:
        paid = defaultdict(float)
        for r in msg.records:
            paid[r.uav_id] += float(r.payment)
        scene.on_payments(int(msg.episode), dict(paid), msg.total_payment)
        return {RESULTS}
    if topic == names.ORCH_METRICS:
        scene.on_metrics(int(msg.episode), msg.success, msg.utility, msg.gini)
        return {RESULTS}
    if topic == names.VIZ_UAVS:   # replayed from a recording: the owner kinds the viz node knew
        scene.set_owner_kinds({**scene.owner_kinds, **owner_kinds_of(msg)})
        return set()
    return set()


def owner_kinds_of(markers) -> dict:
    """uav_id -> owner kind from a /viz/uavs MarkerArray (sphere ns `uavs/<kind>`, label text
    `<uav_id>\n...`, both with the UAV's id)."""
    ids = {m.id: m.text.split("\n")[0] for m in markers.markers if m.ns == LABELS_NS}
    return {ids[m.id]: m.ns.split("/", 1)[1] for m in markers.markers
            if m.ns.startswith(UAV_NS_PREFIX) and m.id in ids and not m.ns.endswith("/unknown")}
