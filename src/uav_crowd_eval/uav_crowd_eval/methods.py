"""The compared methods of Sections 5.4 and 5.8: one MethodConfig per method.

Every method flies the same navigation stack: the paper's o_t (the `local` window policy,
ppo8_local or dqn8_local) following the planner's GA_ACO route (lookahead 2), with the same
re-dispatch rule (a failed delivery or a dropout re-queues the task once). They differ in what
the paper compares: dispatch, reliability and incentives.
  centralized_ppo / centralized_dqn  orchestrator mode "centralized": nearest feasible UAV,
        no reliability, no payments; ppo8_local / dqn8_local.
  proposed  crowd dispatch (Algorithm 3) with reliability gating, incentives (Eqs. 2-6).
  proposed_greedy / centralized_greedy  the same dispatch with `greedy_direction`, the
        hand-written myopic rule, flying the same routes: what learning adds.
  rl_only, rl_ga, rl_aco, gating_off, full  the ablation of Section 5.8 (full == proposed);
        no_redispatch: proposed without re-dispatch after a failed delivery (a rule, not a
        crowd mechanism, so its own ablation row).
  proposed_oracle_obs  a labelled reference: proposed flying ppo8_oracle, whose observation
        holds the whole-map BFS progress (an oracle no UAV has).
Name a method by its key in METHODS (e.g. run_episode(..., method="proposed")) or pass a
MethodConfig.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Optional

from edge_orchestrator.core.lockstep import lockstep_config
from edge_orchestrator.core.orchestrator import MODES, OrchestratorConfig
from uav_agent.core.mission import LOOKAHEAD
from sim_world.core.observation import DEFAULT_MODE
from sim_world.core.observation import MODES as OBS_MODES
from uav_agent.core.policy import DEFAULT_POLICY
from uav_agent.core.takeoff import TakeoffRule

PLANNERS = ("GA", "ACO", "GA_ACO", "ASTAR")


@dataclass(frozen=True)
class MethodConfig:
    """name: key in METHODS; label: as printed in the tables.
    mode: orchestrator mode ("crowd" | "centralized"); policy: a shipped policy name
    ("ppo8_local", "greedy_direction", ...) or checkpoint path; planner: None (fly to the task goal) or a
    planner algorithm whose route the policy follows; gating: reliability gating of Eq. (11);
    lookahead: the local goal is the route cell this many cells past the furthest route cell
    reached; planner_budget_s: the planner's time budget (generous, so it never binds and
    the route depends on the seed only); redispatch_failed: a failed delivery re-queues the
    task once (OrchestratorConfig.redispatch_failed), as a dropout does; takeoff_gap,
    takeoff_clearance: the agents' take-off rule (uav_agent.core.takeoff; 0, 0: every UAV
    leaves at tick 0, the paper's runs); dispatch, eta, oracle: see the fields."""

    name: str
    label: str
    mode: str
    policy: str = DEFAULT_POLICY
    planner: Optional[str] = "GA_ACO"
    gating: bool = True
    lookahead: int = LOOKAHEAD["local"]
    planner_budget_s: float = 5.0
    redispatch_failed: bool = True
    dispatch: tuple = ()      # (field, value) pairs of DispatchParams (campaign rules)
    eta: Optional[float] = None   # Eq. (3)'s rate; None: IncentiveParams' default
    eta_n0: float = 0.0       # Eq. (3)'s averaging start (incentives.reliability_rate); 0: none
    oracle: bool = False      # the campaign runner hands the pool's truth to Eq. (11)
    takeoff_gap: int = 0
    takeoff_clearance: int = 0
    obs_mode: str = DEFAULT_MODE   # what the policy must read (policy.require_mode)

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f"mode: must be one of {MODES}, got {self.mode!r}")
        if self.planner is not None and self.planner not in PLANNERS:
            raise ValueError(f"planner: must be None or one of {PLANNERS}, got {self.planner!r}")
        if self.lookahead < 1:
            raise ValueError(f"lookahead: must be >= 1, got {self.lookahead!r}")
        if not 0 < self.planner_budget_s <= 3600:
            raise ValueError(f"planner_budget_s: must be in (0, 3600], got {self.planner_budget_s!r}")
        TakeoffRule(self.takeoff_gap, self.takeoff_clearance)   # refused here, naming the field
        if self.obs_mode not in OBS_MODES:
            raise ValueError(f"obs_mode: must be one of {OBS_MODES}, got {self.obs_mode!r}")

    @property
    def takeoff(self) -> TakeoffRule:
        return TakeoffRule(self.takeoff_gap, self.takeoff_clearance)

    @property
    def crowd(self) -> bool:
        return self.mode == "crowd"

    def orchestrator_config(self, scenario_config) -> OrchestratorConfig:
        """The facade's config for this method on a scenario (lockstep_config, as the
        orchestrator node builds it from its parameters and the map)."""
        c = scenario_config
        return lockstep_config(c.grid_size, c.t_max, c.action_set, self.mode, self.gating,
                               self.redispatch_failed, eta=self.eta, eta_n0=self.eta_n0,
                               **dict(self.dispatch))


_PROPOSED = MethodConfig("proposed", "Proposed (Crowdsourced)", "crowd")
_CENTRALIZED = MethodConfig("centralized_ppo", "Centralized PPO", "centralized")

METHODS: dict[str, MethodConfig] = {m.name: m for m in (
    _CENTRALIZED,
    replace(_CENTRALIZED, name="centralized_dqn", label="Centralized DQN", policy="dqn8_local"),
    _PROPOSED,
    replace(_PROPOSED, name="proposed_greedy", label="Proposed, greedy_direction", policy="greedy_direction"),
    replace(_CENTRALIZED, name="centralized_greedy", label="Centralized, greedy_direction",
            policy="greedy_direction"),
    replace(_PROPOSED, name="rl_only", label="RL only", planner=None),
    replace(_PROPOSED, name="rl_ga", label="RL+GA", planner="GA"),
    replace(_PROPOSED, name="rl_aco", label="RL+ACO", planner="ACO"),
    replace(_PROPOSED, name="gating_off", label="Gating off", gating=False),
    replace(_PROPOSED, name="no_redispatch", label="No re-dispatch after failure", redispatch_failed=False),
    replace(_PROPOSED, name="full", label="Full system"),
    replace(_PROPOSED, name="proposed_oracle_obs", label="Reference: proposed, BFS-oracle observation",
            policy="ppo8_oracle", lookahead=LOOKAHEAD["bfs_oracle"], obs_mode="bfs_oracle"),
)}

MAIN_METHODS = ("centralized_ppo", "centralized_dqn", "proposed")
BASELINES = ("centralized_ppo", "centralized_dqn")
# the hand-written rule flying each dispatch's routes, and the learned row it is tested against
RULE_TWINS = {"proposed_greedy": "proposed", "centralized_greedy": "centralized_ppo"}
RULE_METHODS = tuple(RULE_TWINS)
REFERENCE = "proposed_oracle_obs"   # a labelled reference row, never a compared method
ABLATION = ("rl_only", "rl_ga", "rl_aco", "gating_off", "no_redispatch", "full")
# identical configurations (only the name differs): the evaluator runs one and reuses it
ALIASES = {"full": "proposed"}


# Campaign dispatch rules (issue 13): every rule flies the proposed system (crowd mode, the
# same policy and planner, incentives, Eq. (3) learning) and follows the same re-dispatch
# rules (one re-dispatch after a failed delivery or a dropout); only who is sent differs.
# Gate and exponents: benchmarks/campaign_quality.py --sweep gate / judge (docs/campaigns.md):
# rep_threshold 0.8, gamma 4; --sweep eta: Eq. (3)'s rate 0.25 (the lowest rep_mae@20 at
# first-attempt success within 0.002 of the best); gate_after 4 = the fewest successes that
# lift a reliable UAV from the lowest declared prior (0.5) over 0.8 (1 - 0.5 * 0.75**4 = 0.84).
# Probation (--sweep probation): a task no ungated idle UAV has taken within 20 ticks may go
# to a gated one, so no task waits forever while a UAV idles and a gated UAV's rep can recover.
PROBATION = (("gate_fallback", True), ("probation_wait", 20))
# Sampling for rep (--sweep trial): every participant is tried once (trial_after 1: an untried
# UAV enters Eq. (11) at rep 1), and probation sends the gated UAV with the fewest outcomes:
# the lowest rep_mae@20 at first-attempt success within 0.003 of the best.
CAMPAIGN_SAMPLING = (("trial_after", 1), ("probation_pick", "fewest"))
CAMPAIGN_GATE = (("rep_threshold", 0.8), ("gamma", 4.0), ("gate_after", 4)) + PROBATION + CAMPAIGN_SAMPLING
CAMPAIGN_ETA = 0.25
# --sweep schedule / sampling: averaging the first outcomes (eta_n0 > 0) never lowered
# rep_mae@20 below the constant rate's (docs/campaigns.md), so the paper's constant eta stays
CAMPAIGN_ETA_N0 = 0.0
CAMPAIGN_TRAIL = (("pheromone", "uav_region"),)
ORACLE_DISPATCH = (("rep_threshold", 0.9), ("gamma", 4.0)) + PROBATION
_RULE = replace(_PROPOSED, name="aco_rep", label="Eqs. (11)-(14) with rep", dispatch=CAMPAIGN_GATE,
                eta=CAMPAIGN_ETA, eta_n0=CAMPAIGN_ETA_N0)
CAMPAIGN_METHODS: dict[str, MethodConfig] = {m.name: m for m in (
    replace(_RULE, name="random", label="Random feasible", gating=False, dispatch=(("rule", "random"),)),
    replace(_RULE, name="nearest", label="Nearest feasible", gating=False, dispatch=(("rule", "nearest"),)),
    replace(_RULE, name="aco_norep", label="Eqs. (11)-(14) without rep", gating=False, dispatch=()),
    # the trail alone (no rep): does Eq. (14) on the (UAV, region) edge learn who fails?
    replace(_RULE, name="aco_pheromone", label="Eqs. (11)-(14), pheromone trail, no rep",
            gating=False, dispatch=CAMPAIGN_TRAIL),
    _RULE,
    replace(_RULE, name="aco_rep_pheromone", label="Eqs. (11)-(14), rep + region pheromone",
            dispatch=CAMPAIGN_GATE + CAMPAIGN_TRAIL),
    # sealed-bid auction (edge_orchestrator.core.auction): lowest route cost / rep^gamma wins,
    # the same gate, probation and re-dispatch rules; bids taken for 1 tick
    replace(_RULE, name="auction", label="Sealed-bid auction (cost / rep^gamma)",
            dispatch=CAMPAIGN_GATE + (("rule", "auction"),)),
    # the ceiling: Eqs. (11)-(12) on the true success probabilities, its gate and gamma the
    # best of `campaign_quality.py --sweep oracle` (0.9 admits only the truly reliable UAVs)
    replace(_RULE, name="oracle", label="Oracle (true reliability)", oracle=True,
            dispatch=ORACLE_DISPATCH),
)}
CAMPAIGN_RULES = tuple(CAMPAIGN_METHODS)
CAMPAIGN_PROPOSED = "aco_rep_pheromone"


def get_method(method) -> MethodConfig:
    """A MethodConfig, or the METHODS entry of a name."""
    if isinstance(method, MethodConfig):
        return method
    if method not in METHODS:
        raise ValueError(f"method: must be one of {sorted(METHODS)} or a MethodConfig, got {method!r}")
    return METHODS[method]


def campaign_method(method) -> MethodConfig:
    """A MethodConfig, or the CAMPAIGN_METHODS (or METHODS) entry of a name. The launcher takes
    the campaign rules with --campaign only (uav_crowd_bringup.campaign: their dispatch fields
    and Eq. (3) rate become orchestrator parameters); the oracle stays in-process."""
    if isinstance(method, MethodConfig) or method in METHODS:
        return get_method(method)
    if method not in CAMPAIGN_METHODS:
        raise ValueError(f"method: must be one of {sorted(CAMPAIGN_METHODS)}, {sorted(METHODS)} "
                         f"or a MethodConfig, got {method!r}")
    return CAMPAIGN_METHODS[method]
