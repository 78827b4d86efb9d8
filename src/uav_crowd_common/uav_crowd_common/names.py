"""Topic and service names: the one place they are spelled."""

CLOCK = "/clock"
WORLD_MAP = "/world/map"
WORLD_TICK = "/world/tick"
WORLD_METRICS = "/world/metrics"
UAV_STATUS = "/uav/status"
UAV_ACTION = "/uav/action"
UAV_OUTCOME = "/uav/outcome"
ORCH_TASKS = "/orchestrator/tasks"
ORCH_ASSIGNMENTS = "/orchestrator/assignments"
ORCH_PAYMENTS = "/orchestrator/payments"
ORCH_METRICS = "/orchestrator/metrics"
# Standard ROS types for Foxglove and RViz (sim_world.viz), all in frame VIZ_FRAME.
VIZ_MAP = "/viz/map"                 # nav_msgs/OccupancyGrid, transient local
VIZ_UAVS = "/viz/uavs"               # visualization_msgs/MarkerArray
VIZ_TASKS = "/viz/tasks"             # visualization_msgs/MarkerArray: tasks and the disaster region
VIZ_ROUTE_PREFIX = "/viz/route/"     # + uav id: nav_msgs/Path
VIZ_FRAME = "map"

SRV_PLAN_ROUTE = "/planner/plan_route"
SRV_REGISTER_UAV = "/orchestrator/register_uav"
SRV_SUBMIT_TASK = "/orchestrator/submit_task"
SRV_START_EPISODE = "/world/start_episode"
SRV_PLAN_ROUTE_EVENTS = SRV_PLAN_ROUTE + "/_service_event"   # service introspection (REP 2012)

# Node names as the launcher and the graph know them.
NODE_WORLD = "world"
NODE_ORCHESTRATOR = "orchestrator"
NODE_PLANNER = "planner"
NODE_VIZ = "viz"          # an observer: never one of the lockstep peers
NODE_AGENT_PREFIX = "uav_"
MAX_UAVS = 200   # the largest fleet (n_uavs) the nodes accept: uav_0 .. uav_199
MAX_GRID = 64    # the largest grid (G x G cells) a scenario may have
MAX_T_MAX = 1_000_000   # the longest episode horizon (steps) a scenario may have


def agent_name(index: int) -> str:
    """UAV i's node name and participant id: uav_<i>."""
    return f"{NODE_AGENT_PREFIX}{int(index)}"


def agent_index(uav_id: str, n_uavs: int | None = None) -> int | None:
    """i of "uav_<i>" (below n_uavs when given), else None."""
    tail = uav_id[len(NODE_AGENT_PREFIX):] if uav_id.startswith(NODE_AGENT_PREFIX) else ""
    if not tail.isdigit() or (n_uavs is not None and int(tail) >= n_uavs):
        return None
    return int(tail)


def task_name(index: int) -> str:
    """Task j's id: task<j>."""
    return f"task{int(index)}"
