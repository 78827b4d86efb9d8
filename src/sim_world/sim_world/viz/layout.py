"""The shipped Foxglove layout (docs/foxglove/layout.json), built with foxglove-sdk's layout types:
a 3D panel on the `map` frame with the occupancy grid, the UAV and task markers and every
route; plots of success, utility and Gini per episode; a table of the last payments.
`python -m sim_world.viz.layout [PATH]` writes it (tests/viz checks the shipped file is this)."""
from __future__ import annotations

import json
import sys

import foxglove.layouts as fl

from uav_crowd_common import names

MAX_ROUTES = 50   # route topics the 3D panel shows (uav_0 .. uav_49)


def build_layout(max_routes: int = MAX_ROUTES) -> fl.Layout:
    topics = {
        names.VIZ_MAP: fl.BaseRendererRosOccupancyGridTopicSettings(visible=True, alpha=0.9),
        names.VIZ_TASKS: fl.BaseRendererRosMarkerTopicSettings(visible=True),
        names.VIZ_UAVS: fl.BaseRendererRosMarkerTopicSettings(visible=True),
        **{f"{names.VIZ_ROUTE_PREFIX}{names.NODE_AGENT_PREFIX}{i}":
           fl.BaseRendererPosesTopicSettings(visible=True, type="line", line_width=0.15)
           for i in range(max_routes)},
    }
    scene = fl.ThreeDeePanel(title="uav-crowd: map, UAVs, tasks, routes", config=fl.ThreeDeeConfig(
        follow_tf=names.VIZ_FRAME, fixed_frame=names.VIZ_FRAME, follow_mode="follow-none", topics=topics,
        camera_state=fl.ThreeDeeCameraState(perspective=False, distance=40.0, phi=0.0, target=(10.0, 10.0, 0.0))))

    def plot(field: str, label: str) -> fl.SplitItem:
        return fl.SplitItem(content=fl.PlotPanel(title=f"{label} per episode", config=fl.PlotConfig(
            paths=[fl.PlotSeries(value=f"{names.ORCH_METRICS}.{field}", label=label, enabled=True)],
            x_axis_val="index", show_legend=True)))

    plots = fl.SplitContainer(direction="column", items=[
        plot("success", "success"), plot("utility", "utility U"), plot("gini", "Gini G"),
        fl.SplitItem(content=fl.TablePanel(title="payments (last episode)",
                                           config=fl.TableConfig(topic_path=f"{names.ORCH_PAYMENTS}.records")))])
    return fl.Layout(content=fl.SplitContainer(direction="row", items=[
        fl.SplitItem(proportion=2, content=scene), fl.SplitItem(proportion=1, content=plots)]))


def layout_json() -> str:
    """The layout as the shipped file holds it (indented, sorted keys, a final newline)."""
    return json.dumps(json.loads(build_layout().to_json()), indent=2, sort_keys=True) + "\n"


def main(argv=None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    text = layout_json()
    if argv:
        with open(argv[0], "w", encoding="utf-8") as f:
            f.write(text)
    else:
        sys.stdout.write(text)


if __name__ == "__main__":
    main()
