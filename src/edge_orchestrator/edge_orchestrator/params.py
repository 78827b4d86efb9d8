"""The orchestrator node's ROS parameters (the node declares from this table; --help and
docs/parameters.md print it)."""
from __future__ import annotations

from uav_crowd_common.params import NodeParams, Param

CORE_MODE = {"proposed": "crowd", "crowd": "crowd", "centralized": "centralized"}

ORCHESTRATOR = NodeParams("edge_orchestrator", "orchestrator", "The edge orchestrator: task "
                          "pool, registry and reliability, dispatch (eqs. 11-14), payments "
                          "(eqs. 2-5), the reliability ledger.", (
    Param("mode", "proposed", "crowd (alias proposed: Algorithms 1+3) or the centralized nearest-feasible baseline", choices=tuple(CORE_MODE), read_only=True),
    Param("method", "proposed", "method name in the episode metrics", read_only=True),
    Param("redispatch_failed", False, "re-dispatch a task once after a failed delivery (the proposed method)", read_only=True),
    Param("tick_timeout_s", 2.0, "wall-clock wait for a tick's messages before applying it without them (s)", low=0.001, high=60.0, read_only=True),
    Param("first_tick_timeout_s", 10.0, "the same wait for an episode's tick 0, while the agents register (s)", low=0.001, high=600.0, read_only=True),
    Param("gating", True, "reliability gating of dispatch (ablation: off)", read_only=True),
    Param("heartbeat_deadline_s", 1.0, "status QoS deadline/lease (qos.status; an agent's must be <= it); a silent UAV is dropped after the facade's deadline in ticks", low=0.01, high=600.0, read_only=True),
    Param("seed", 0, "run seed: dispatch sampling (Eq. 12) draws from rng_for(seed, episode, 'orchestrator')", low=0, high=2**31 - 1, read_only=True),
    Param("ledger_path", "", "reliability record L file ('': none)", read_only=True),
    Param("operations", False, "operations mode (a task stream): the episode lasts to t_max", read_only=True),
    Param("operations_report", "", "operations mode: JSON-lines file each run's ops metrics are appended to ('': none)", read_only=True),
    Param("campaign_id", "", "a campaign (issue 13): its name (sim_world.core.campaign.campaign_id); one facade keeps rep, payments' record and pheromone over every episode, and resumes from ledger_path after verifying it; empty: a fresh facade per episode", read_only=True),
    Param("dispatch", "", "JSON object of DispatchParams fields (a campaign rule's gate, gamma, trail, ...); empty: the defaults", read_only=True),
    Param("eta", 0.0, "Eq. (3)'s rate; 0: the default", low=0.0, high=1.0, read_only=True),
    Param("eta_n0", 0.0, "Eq. (3) averages a UAV's first outcomes, its prior weighing as eta_n0 outcomes, until 1 / (eta_n0 + n) reaches eta (core.incentives.reliability_rate); 0: the paper's constant rate", low=0.0, high=1e6, read_only=True),
    Param("secret_file", "", "operator secret file ('': the UAV_CROWD_SECRET_FILE / UAV_CROWD_SECRET env vars)", read_only=True),
    Param("allow_throwaway_secret", True, "with no secret given, make a throwaway one (demo)", read_only=True),
), retired=(
    ("lockstep", "the orchestrator always follows the world's ticks; its timer mode is gone"),
    *((name, "timer mode only: the world's ticks drive dispatch and the episode's end")
      for name in ("dispatch_period_s", "episode_length_s", "tick_period_s")),
    *((name, "timer mode only: each episode's map gives it") for name in ("grid_size", "t_max")),
))
