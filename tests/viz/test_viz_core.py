"""The viz core: occupancy values, routes matched to UAVs, markers by owner kind and state,
frames, the live address, and the shipped Foxglove layout (no ROS graph)."""
from __future__ import annotations

import math
import pathlib

import pytest

from sim_world.viz import standard, style
from sim_world.viz.draw import CAPTION_PX, OBSTACLE, FrameDrawer
from sim_world.viz.live import parse_address
from sim_world.viz.scene import GridView, Scene, TaskView
from uav_crowd_msgs.msg import Task, UavStatus

ROOT = pathlib.Path(__file__).resolve().parents[2]


def scene_with_two_uavs(penalty=False) -> Scene:
    s = Scene()
    s.set_map(3, GridView(size=6, obstacles=[(1, 2)], restricted=[(4, 0), (1, 2)], penalty_zones=penalty,
                          region_center=(4, 4), region_radius=1.0, t_max=50))
    s.set_owner_kinds({"uav_0": "individual", "uav_1": "public"})
    s.on_tick(3, 0, [("uav_0", (0, 0), 1.0, True, False), ("uav_1", (5, 0), 0.9, True, False)])
    return s


@pytest.mark.parametrize("penalty,zone", [(False, style.ZONE_HARD), (True, style.ZONE_PENALTY)])
def test_occupancy_is_row_major_obstacles_100_zones_distinct(penalty, zone):
    grid = scene_with_two_uavs(penalty).grid
    data = standard.occupancy(grid)
    assert len(data) == 36
    assert data[2 * 6 + 1] == style.OBSTACLE, "an obstacle over a zone cell stays an obstacle"
    assert data[0 * 6 + 4] == zone
    assert sorted(set(data)) == sorted({style.FREE, style.OBSTACLE, zone})


def test_a_planner_response_is_the_route_of_the_uav_whose_request_it_answers():
    s = scene_with_two_uavs()
    changed = s.on_assignments(3, [("uav_0", (4, 4), []), ("uav_1", (4, 4), [])], [])
    assert changed == ["uav_0", "uav_1"] and s.routes == {}
    assert s.on_route([(9, 9), (4, 4)]) is None, "no pending request starts there"
    assert s.on_route([(5, 0), (5, 1), (4, 4)]) == "uav_1"
    assert s.on_route([(0, 0), (1, 1), (4, 4)]) == "uav_0"
    assert s.routes["uav_1"] == [(5, 0), (5, 1), (4, 4)]
    assert s.on_route([(0, 0), (4, 4)]) is None, "answered already"
    assert s.on_assignments(3, [], ["uav_1"]) == ["uav_1"] and "uav_1" not in s.routes
    assert s.on_assignments(2, [("uav_0", (4, 4), [])], []) == [], "another episode's dispatch"


def test_a_response_that_comes_before_its_assignment_is_claimed_by_it():
    s = scene_with_two_uavs()   # topics are not ordered among themselves: the event came first
    assert s.on_route([(5, 0), (5, 1), (4, 4)]) is None
    assert s.on_assignments(3, [("uav_1", (4, 4), [])], []) == ["uav_1"]
    assert s.routes == {"uav_1": [(5, 0), (5, 1), (4, 4)]}
    assert s.on_assignments(3, [("uav_0", (4, 4), [])], []) == ["uav_0"] and "uav_0" not in s.routes


def test_routes_end_when_the_uav_is_no_longer_in_the_air():
    s = scene_with_two_uavs()
    s.on_assignments(3, [("uav_0", (4, 4), [(0, 0), (4, 4)])], [])
    assert s.routes["uav_0"] == [(0, 0), (4, 4)], "waypoints in the dispatch itself"
    s.on_tick(3, 1, [("uav_0", (1, 1), 0.9, True, True), ("uav_1", (5, 0), 0.9, True, False)])
    assert s.end_routes() == [] and "uav_0" in s.routes
    s.on_tick(3, 2, [("uav_0", (2, 2), 0.8, True, False), ("uav_1", (5, 0), 0.9, True, False)])
    assert s.end_routes() == ["uav_0"] and s.routes == {}
    assert s.uavs["uav_0"].trail == [(0, 0), (1, 1), (2, 2)]


def test_uav_markers_colour_by_owner_kind_and_state_and_label_energy_and_rep():
    s = scene_with_two_uavs()
    s.on_status(3, "uav_0", UavStatus.STATE_EN_ROUTE, 0.8, "t1")
    s.on_status(3, "uav_1", UavStatus.STATE_STOPPED, 0.5, "")
    marks = {(m.ns, m.id): m for m in standard.uav_marks(s)}
    a, b = marks[("uavs/individual", 0)], marks[("uavs/public", 1)]
    assert a.color == (*style.OWNER_COLORS["individual"], 1.0)
    assert b.color[:3] == style.STATE_OVERRIDE[UavStatus.STATE_STOPPED]
    assert a.position == (0.5, 0.5, standard.UAV_Z), "cell centres, 1 cell = 1 m"
    assert marks[(standard.LABELS_NS, 1)].text == "uav_1\nE 0.90 rep 0.50"
    s.on_status(3, "uav_0", UavStatus.STATE_IDLE, 0.8, "")
    assert standard.uav_marks(s)[0].color[3] == style.STATE_ALPHA[UavStatus.STATE_IDLE]


def test_task_markers_colour_by_state_and_the_region_is_a_disc_of_its_radius():
    s = scene_with_two_uavs()
    s.on_tasks(3, [TaskView("t0", (4, 4), 1.0, 0.5, Task.TASK_COMPLETED), TaskView("t1", (3, 4), 1.0, 0.5, Task.TASK_FAILED)])
    marks = standard.task_marks(s)
    region = [m for m in marks if m.ns == "region"]
    assert len(region) == 1 and region[0].scale[:2] == (3.0, 3.0)
    posts = [m for m in marks if m.ns == "tasks"]
    assert [p.color for p in posts] == [style.TASK_COLORS[Task.TASK_COMPLETED], style.TASK_COLORS[Task.TASK_FAILED]]
    assert s.delivered() == (1, 2)


def test_a_frame_is_the_grid_north_up_with_a_caption_band():
    s = scene_with_two_uavs()
    s.on_payments(3, {"uav_0": 2.0}, 2.0)
    s.on_metrics(3, 1.0, 5.0, 0.0)
    img = FrameDrawer(s, 10).draw(s)
    assert img.size == (60, 60 + CAPTION_PX)
    assert img.getpixel((1 * 10 + 5, (6 - 1 - 2) * 10 + 5)) == OBSTACLE, "cell (1, 2): column 1, row 3 from the top"
    assert s.result().success == 1.0 and not math.isnan(s.result().total_payment)


@pytest.mark.parametrize("text,expected", [("8765", ("127.0.0.1", 8765)), ("0.0.0.0:9000", ("0.0.0.0", 9000)),
                                           ("localhost:0", ("localhost", 0))])
def test_live_address_defaults_to_loopback(text, expected):
    assert parse_address(text) == expected


@pytest.mark.parametrize("text", ["", "x", ":80", "host:99999", "1.2.3.4:"])
def test_live_address_refused_names_the_field(text):
    with pytest.raises(ValueError, match=r"^live: expected \[HOST:\]PORT"):
        parse_address(text)


def test_shipped_layout_is_the_built_one_and_shows_the_views():
    from sim_world.viz.layout import build_layout, layout_json

    assert (ROOT / "docs" / "foxglove" / "layout.json").read_text() == layout_json(), \
        "regenerate: python -m sim_world.viz.layout docs/foxglove/layout.json"
    text = build_layout().to_json()
    for needle in ("/viz/map", "/viz/uavs", "/viz/tasks", "/viz/route/uav_0", "/orchestrator/metrics.success",
                   "/orchestrator/metrics.utility", "/orchestrator/metrics.gini", "/orchestrator/payments.records"):
        assert needle in text


def test_the_scene_keeps_the_task_view_it_draws_and_counts_the_rest():
    """Operations mode (issue 29): the view slides; the scene holds it, not every task seen."""
    s = scene_with_two_uavs()
    view = []
    for k in range(500):
        view = [t for t in view if int(t.task_id[1:]) > k - 50]   # the pool's recent window
        view = [TaskView(t.task_id, t.goal, t.radius, t.urgency, Task.TASK_COMPLETED) for t in view]
        view.append(TaskView(f"t{k}", (4, 4), 1.0, 0.5, Task.TASK_QUEUED))
        s.on_tasks(3, view)
    assert len(s.tasks) == 50 and s.delivered() == (499, 500)
