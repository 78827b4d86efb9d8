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

SRV_PLAN_ROUTE = "/planner/plan_route"
SRV_REGISTER_UAV = "/orchestrator/register_uav"
SRV_SUBMIT_TASK = "/orchestrator/submit_task"
SRV_START_EPISODE = "/world/start_episode"

# Node names as the launcher and the graph know them.
NODE_WORLD = "world"
NODE_ORCHESTRATOR = "orchestrator"
NODE_PLANNER = "planner"
NODE_AGENT_PREFIX = "uav_"
