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
