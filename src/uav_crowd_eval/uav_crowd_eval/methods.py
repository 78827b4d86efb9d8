"""The compared methods of Sections 5.4 and 5.8: one MethodConfig per method.

A method fixes how the orchestrator dispatches (mode, reliability gating), which policy
flies, and whether the planner guides it:
  centralized_ppo / centralized_dqn  orchestrator mode "centralized": nearest feasible UAV,
        no reliability, no payments; the policy (ppo8 / dqn8) flies straight to the task goal.
  proposed  crowd dispatch (Algorithm 3) with reliability gating, GA_ACO route, the policy
        following its waypoints, one re-dispatch after a dropout or a failed delivery,
        incentives (Eqs. 2-6).
  rl_only, rl_ga, rl_aco, gating_off, full  the ablation of Section 5.8 (full == proposed).
Name a method by its key in METHODS (e.g. run_episode(..., method="proposed")) or pass a
MethodConfig.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Optional

from edge_orchestrator.core.lockstep import lockstep_config
from edge_orchestrator.core.orchestrator import MODES, OrchestratorConfig

PLANNERS = ("GA", "ACO", "GA_ACO", "ASTAR")


@dataclass(frozen=True)
class MethodConfig:
    """name: key in METHODS; label: as printed in the tables.
    mode: orchestrator mode ("crowd" | "centralized"); policy: a shipped policy name
    ("ppo8", "dqn8", ...) or checkpoint path; planner: None (fly to the task goal) or a
    planner algorithm whose route the policy follows; gating: reliability gating of Eq. (11);
    lookahead: the local goal is the route cell this many cells past the furthest route cell
    reached; planner_budget_s: the planner's time budget (generous, so it never binds and
    the route depends on the seed only); redispatch_failed: a failed delivery re-queues the
    task once (OrchestratorConfig.redispatch_failed), as a dropout does."""

    name: str
    label: str
    mode: str
    policy: str
    planner: Optional[str] = None
    gating: bool = True
    lookahead: int = 3
    planner_budget_s: float = 5.0
    redispatch_failed: bool = False

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f"mode: must be one of {MODES}, got {self.mode!r}")
        if self.planner is not None and self.planner not in PLANNERS:
            raise ValueError(f"planner: must be None or one of {PLANNERS}, got {self.planner!r}")
        if self.lookahead < 1:
            raise ValueError(f"lookahead: must be >= 1, got {self.lookahead!r}")
        if not 0 < self.planner_budget_s <= 3600:
            raise ValueError(f"planner_budget_s: must be in (0, 3600], got {self.planner_budget_s!r}")

    @property
    def crowd(self) -> bool:
        return self.mode == "crowd"

    def orchestrator_config(self, scenario_config) -> OrchestratorConfig:
        """The facade's config for this method on a scenario (lockstep_config, as the
        orchestrator node builds it from its parameters and the map)."""
        c = scenario_config
        return lockstep_config(c.grid_size, c.t_max, c.action_set, self.mode, self.gating,
                               self.redispatch_failed)


_PROPOSED = MethodConfig("proposed", "Proposed (Crowdsourced)", "crowd", "ppo8", "GA_ACO", True,
                         redispatch_failed=True)

METHODS: dict[str, MethodConfig] = {m.name: m for m in (
    MethodConfig("centralized_ppo", "Centralized PPO", "centralized", "ppo8"),
    MethodConfig("centralized_dqn", "Centralized DQN", "centralized", "dqn8"),
    _PROPOSED,
    replace(_PROPOSED, name="rl_only", label="RL only", planner=None),
    replace(_PROPOSED, name="rl_ga", label="RL+GA", planner="GA"),
    replace(_PROPOSED, name="rl_aco", label="RL+ACO", planner="ACO"),
    replace(_PROPOSED, name="gating_off", label="Gating off", gating=False),
    replace(_PROPOSED, name="full", label="Full system"),
)}

MAIN_METHODS = ("centralized_ppo", "centralized_dqn", "proposed")
BASELINES = ("centralized_ppo", "centralized_dqn")
ABLATION = ("rl_only", "rl_ga", "rl_aco", "gating_off", "full")
# identical configurations (only the name differs): the evaluator runs one and reuses it
ALIASES = {"full": "proposed"}


def get_method(method) -> MethodConfig:
    """A MethodConfig, or the METHODS entry of a name."""
    if isinstance(method, MethodConfig):
        return method
    if method not in METHODS:
        raise ValueError(f"method: must be one of {sorted(METHODS)} or a MethodConfig, got {method!r}")
    return METHODS[method]
