"""PlanRoute request/response <-> planner core arguments and results."""
from __future__ import annotations

from uav_crowd_msgs.srv import PlanRoute

from planner_node.core.cost import CostWeights
from planner_node.core.plan import PlanResult
from sim_world.conversions import cell_msg, cell_tuple

ALGORITHM_NAMES = {
    PlanRoute.Request.ALGO_GA: "GA",
    PlanRoute.Request.ALGO_ACO: "ACO",
    PlanRoute.Request.ALGO_GA_ACO: "GA_ACO",
    PlanRoute.Request.ALGO_ASTAR: "ASTAR",
}
ALGORITHM_CODES = {v: k for k, v in ALGORITHM_NAMES.items()}


def weights_from_request(req: PlanRoute.Request) -> CostWeights:
    """All-zero weights mean: the planner's defaults. Raises ValueError on bad weights."""
    values = (req.lambda_l, req.lambda_o, req.lambda_z, req.lambda_e)
    if all(v == 0.0 for v in values):
        return CostWeights()
    return CostWeights(*values)


def request_arguments(req: PlanRoute.Request) -> dict:
    return dict(start=cell_tuple(req.start), goal=cell_tuple(req.goal),
                algorithm=ALGORITHM_NAMES.get(req.algorithm, f"unknown({req.algorithm})"),
                time_budget_s=float(req.time_budget_s), seed=int(req.seed))


def fill_response(res: PlanRoute.Response, result: PlanResult) -> PlanRoute.Response:
    res.success = bool(result.success)
    res.message = result.message
    res.waypoints = [cell_msg(c) for c in result.path]
    if result.cost is not None:
        res.cost_j = float(result.cost.J)
        res.length = float(result.cost.L)
        res.near_obstacle = float(result.cost.N_near)
        res.zone_violations = float(result.cost.N_Z)
        res.energy = float(result.cost.E)
    res.iterations = int(result.iterations)
    res.time_s = float(result.time_s)
    res.proven_optimal = bool(result.proven_optimal)
    return res
