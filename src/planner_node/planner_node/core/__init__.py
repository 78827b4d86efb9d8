"""Planner core (no ROS): route cost J (Eq. 7), A*, GA, ACO (Eqs. 8-9), plan_route."""
from .cost import CostWeights, RouteCost, route_cost, step_cost, validate_path
from .plan import ALGORITHMS, PlanResult, plan_route

__all__ = ["ALGORITHMS", "CostWeights", "PlanResult", "RouteCost", "plan_route",
           "route_cost", "step_cost", "validate_path"]
