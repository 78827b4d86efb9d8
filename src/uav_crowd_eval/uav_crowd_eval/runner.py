"""The in-process episode runner: the lockstep cores of every role, driven by function calls.

It plays the protocol of docs/lockstep.md tick by tick with the same cores the nodes wrap, so
each rule of a tick exists once and the two drivers agree by construction:
  world         sim_world.core.lockstep.WorldStepper, one row of a shared BatchWorld
  orchestrator  edge_orchestrator.core.lockstep.LockstepEpisode (open_episode: a fresh facade
                per episode, its config from MethodConfig.orchestrator_config)
  agents        uav_agent.core.agent_core.AgentEpisode, one per UAV
  planner       planner_node.core.plan.plan_route, answered at once (the node's service)
Per tick t: WorldStepper.views() -> each agent's on_tick (its signed reports) -> the episode's
offer/offer_tick/apply (the orchestrator's canonical order) -> each agent's on_assignments (and
its route) -> steer/act -> WorldStepper.apply; then one BatchWorld.step for the whole batch.
Only what pays is batched: one observation build and one policy act() over every flying UAV
of every episode. A batch gives the same per-episode results as single episodes (tested).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from edge_orchestrator.core.credentials import CredentialAuthority, make_throwaway_secret
from edge_orchestrator.core.lockstep import next_episode, open_episode, tick_uav
from edge_orchestrator.core.messages import Participant
from edge_orchestrator.core.metrics import EpisodeMetrics
from edge_orchestrator.core.registry import OwnerKind, UavProfile
from sim_world.core.batch import BatchWorld
from sim_world.core.distance import distance_fields
from sim_world.core.lockstep import WorldStepper, submission
from sim_world.core.observation import observe, observer_for
from sim_world.core.operations import arriving, energy_rule
from sim_world.core.scenario import sample_episode

from uav_agent.core.agent_core import AgentEpisode, dispatch_indices, in_air
from uav_agent.core.policy import fit_spec, require_mode
from uav_crowd_common.names import agent_name

from .methods import MethodConfig, get_method

_POLICIES: dict = {}


@dataclass
class EpisodeResult:
    """metrics: the metrics module's EpisodeMetrics; trajectories: per UAV a (T_i, 2) array of
    the cells it occupied (start first); ticks: per UAV the tick of the world step that
    brought each later cell (len T_i - 1); events: (t, kind, uav, task, detail) dicts in order;
    payments: uav_id -> total R_i ({} for centralized); tasks: the ids of the tasks submitted,
    in order (uav_crowd_eval.causes reads these three)."""

    metrics: EpisodeMetrics
    trajectories: list
    events: list
    method: str
    seed: int
    episode_index: int
    payments: dict = field(default_factory=dict)
    t_end: int = 0
    ops: object = None   # operations mode: edge_orchestrator.core.ops_metrics.OpsMetrics
    ticks: list = field(default_factory=list)
    tasks: tuple = ()


def resolve_policy(name_or_policy):
    """A Policy object (anything with act() and action_set) or a shipped name / path, cached."""
    if hasattr(name_or_policy, "act"):
        return name_or_policy
    if name_or_policy not in _POLICIES:
        from uav_agent.core.policy import load_policy
        _POLICIES[name_or_policy] = load_policy(name_or_policy)
    return _POLICIES[name_or_policy]


class _Episode:
    """Episode b of a batch: its world row, its orchestrator episode and its agents."""

    def __init__(self, spec, method: MethodConfig, world: BatchWorld, b: int, campaign=None):
        """campaign: a campaign's facade (lockstep.open_campaign) to play this episode on, its
        UAVs registering again (keeping rep); None: a fresh facade for the episode."""
        self.spec, self.method, self.b = spec, method, b
        self.n = spec.n_uavs
        self.stepper = WorldStepper(spec, world, b)
        if campaign is None:
            authority = CredentialAuthority(make_throwaway_secret())
            self.lockstep = open_episode(method.orchestrator_config(spec.config), authority,
                                         spec.seed, spec.episode_index)
        else:
            authority = campaign.authority
            self.lockstep = next_episode(campaign, spec.seed, spec.episode_index)
        orch = self.orch = self.lockstep.orch
        self.lockstep.operations = spec.config.operations is not None
        self.submitted: list = []
        orch.use_energy(energy_rule(spec))   # operations: Eq. (13) counts whole trips (issue 29)
        self.agents = [AgentEpisode(spec, i, Participant(authority.issue(agent_name(i), 0.0)),
                                    method.lookahead, method.planner, takeoff=method.takeoff)
                       for i in range(self.n)]
        for a in self.agents:   # the agents' registration before tick 0
            u = a.profile
            orch.register(a.uav_id, UavProfile(OwnerKind(u.owner_kind), u.payload_capacity,
                                               u.energy_capacity, u.rep_prior),
                          a.participant.credential.token, 0.0)
            a.registered_with(orch.registry.uavs[a.uav_id].status.rep)
        self.submit(0)
        self.ids = [a.uav_id for a in self.agents]
        self.traj = [[tuple(int(v) for v in c)] for c in spec.starts]
        self.ticks: list = [[] for _ in range(self.n)]
        self.events: list = []
        self.views: list = []
        self.air: list = []
        self.done, self.t_end, self.report, self.ops = False, spec.config.t_max, None, None

    def log(self, t, kind, uav=None, task=None, **detail):
        self.events.append({"t": int(t), "kind": kind, "uav": uav, "task": task, **detail})

    def submit(self, t: int) -> None:
        """The world's submissions of the tasks arriving at tick t, in order (all at tick 0 but
        in operations mode); deadline_tick counts from the episode start, as on the wire."""
        for task in arriving(self.spec, t):
            sub = submission(task)
            self.submitted.append(sub["task_id"])
            self.orch.submit_task(sub["task_id"], sub["goal"], sub["urgency"], sub["payload_req"],
                                  sub["deadline_tick"] - t, sub["value"], float(t),
                                  region_radius=sub["region_radius"])

    def dispatch(self, t: int) -> None:
        """Tick t up to the agents' actions: reports, the orchestrator's tick, assignments, routes."""
        ep = self.lockstep
        if t > 0:
            self.submit(t)
        self.views = views = self.stepper.views()
        for i, a in enumerate(self.agents):
            if a.silent:
                continue
            for r in a.on_tick(t, views[i]):
                ep.offer(t, a.uav_id, r.kind, r.envelope.seq, r.envelope)
                if r.outcome is not None:
                    self.log(t, r.outcome.kind, a.uav_id, r.outcome.task_id)
        ep.offer_tick(t, [tick_uav(u, v) for u, v in zip(self.ids, views)], *self.stepper.totals())
        res = ep.apply()
        for uid in res.dropped:
            self.log(t, "dropout_detected", uid, None)
        if res.done:   # the world node stops stepping this episode; here its row stands still
            self.done, self.t_end, self.report, self.ops = True, t, res.report, res.ops
            self.stepper.world.deactivate([self.b] * self.n, list(range(self.n)))
            self.log(t, "end")
            return
        pool = self.orch.pool.tasks
        for uid, tid in res.withdrawals:
            self.log(t, "task_withdrawn", uid, tid, state=pool[tid].state.value)
        assigns = [(x.uav_id, x.task_id, pool[x.task_id].goal) for x in res.assignments]
        for x in res.assignments:
            self.log(t, "redispatch" if x.reassignment else "assign", x.uav_id, x.task_id)
        indices = dispatch_indices(assigns, res.withdrawals)
        self.air = in_air([v.active for v in views], [v.alive for v in views], *indices)
        for a in self.agents:
            if a.silent:
                continue
            req = a.on_assignments(assigns, res.withdrawals, False, indices=indices)
            if req is not None:
                route, why = self.plan(a, req, t)
                a.on_route(req.token, route, why)

    def plan(self, agent, req, t):
        """The planner service's answer to an agent's RouteRequest: (route or None, message)."""
        from planner_node.core.plan import plan_route
        res = plan_route(self.spec.grid, req.start, req.goal, self.method.planner,
                         action_set=self.stepper.world.action_set,
                         time_budget_s=self.method.planner_budget_s, seed=req.seed)
        self.log(t, "plan", agent.uav_id, req.task_id, success=bool(res.success),
                 length=len(res.path), note=res.message)
        ok = res.success and res.path
        return ([tuple(int(v) for v in c) for c in res.path] if ok else None), res.message

    def steer(self, goals: np.ndarray, present: np.ndarray, flying: np.ndarray) -> None:
        """Each flying agent's local goal, and who is in the air, into the batch's arrays."""
        b = self.b
        present[b, :self.n] = self.air
        for i, a in enumerate(self.agents):
            # on the ground, an agent sees the UAVs in the air around it (the take-off rule)
            goal = None if a.silent else a.steer() if a.airborne else a.steer(
                [c for j, c in enumerate(self.stepper.world.cells_of(b)[:self.n]) if self.air[j] and j != i])
            if goal is not None:
                goals[b, i], flying[b, i] = goal, True

    def answer(self, actions: np.ndarray) -> np.ndarray:
        """The agents' intents from the policy's actions -> this row's world actions."""
        intents = {i: a.act(int(actions[i])) for i, a in enumerate(self.agents) if not a.silent}
        return self.stepper.apply(intents)

    def advanced(self, info) -> None:
        self.stepper.advanced(info)
        b, t1 = self.b, self.stepper.tick
        cells = self.stepper.world.cells_of(b)
        for i in range(self.n):
            if info.acted[b, i]:
                self.traj[i].append(cells[i])
                self.ticks[i].append(t1 - 1)
            if info.dropped[b, i]:
                self.log(t1 - 1, "dropout", agent_name(i), self.agents[i].mission.task_id)

    def result(self) -> EpisodeResult:
        rep = self.report
        return EpisodeResult(rep.metrics, [np.array(tr, dtype=np.int64) for tr in self.traj], self.events,
                             self.method.name, int(self.spec.seed), int(self.spec.episode_index),
                             dict(rep.payments), self.t_end, self.ops, self.ticks, tuple(self.submitted))


class _FieldCache:
    """BFS distance fields of the static maps by (env, target cell), computed once each."""

    def __init__(self, world):
        self.passable = ~world.blocked
        self.G, self.action_set = world.G, world.action_set
        self.store: dict = {}

    def fields(self, goals: np.ndarray) -> np.ndarray:
        B, N, G = goals.shape[0], goals.shape[1], self.G
        keys = (np.arange(B)[:, None] * G * G + goals[..., 0] * G + goals[..., 1]).reshape(-1).tolist()
        missing = sorted({k for k in keys if k not in self.store})
        if missing:
            b, cell = np.divmod(np.array(missing), G * G)
            new = distance_fields(self.passable[b], np.stack(np.divmod(cell, G), axis=1), self.action_set)
            self.store.update(zip(missing, new))
        return np.stack([self.store[k] for k in keys]).reshape(B, N, G, G)


def run_specs(specs, method, policy=None, campaigns=None) -> list:
    """Play every EpisodeSpec under one method in one BatchWorld; EpisodeResults in order.
    campaigns: per spec the campaign facade it is played on (uav_crowd_eval.campaign)."""
    method = get_method(method)
    policy = resolve_policy(policy if policy is not None else method.policy)
    world = BatchWorld(specs)
    require_mode(policy, method.obs_mode)            # the oracle only where a method names it
    obs_spec = fit_spec(policy, world.action_set)   # the checkpoint's mode and R, or refused
    observer = observer_for(obs_spec)
    campaigns = campaigns or [None] * len(specs)
    eps = [_Episode(s, method, world, b, c) for b, (s, c) in enumerate(zip(specs, campaigns))]
    cache = _FieldCache(world) if obs_spec.mode == "bfs_oracle" else None
    for t in range(world.T + 1):   # an episode ends at the latest at its tick t_max
        for e in eps:
            if not e.done:
                e.dispatch(t)
        live = [e for e in eps if not e.done]
        if not live:
            break
        goals = world.targets.copy()
        present = np.zeros((world.B, world.N), dtype=bool)
        flying = np.zeros((world.B, world.N), dtype=bool)
        for e in live:
            e.steer(goals, present, flying)
        actions = np.zeros((world.B, world.N), dtype=np.int64)
        if flying.any():   # the policy sees only the UAVs that fly this tick
            obs = observe(world.observed(goals, present), obs_spec, cache and cache.fields(goals), observer=observer)
            actions[flying] = np.asarray(policy.act(obs[flying]), dtype=np.int64)
        for e in live:
            actions[e.b] = e.answer(actions[e.b])
        info = world.step(actions)
        for e in live:
            e.advanced(info)
    return [e.result() for e in eps]


def run_batch(scenario, seed: int, episode_indices, method, policy=None) -> list:
    """Episodes `episode_indices` of a scenario (ScenarioConfig or FixedMap) under a seed."""
    specs = [sample_episode(scenario, int(seed), int(k)) for k in episode_indices]
    return run_specs(specs, method, policy)


def run_episode(scenario, seed: int, episode_index: int, method, policy=None) -> EpisodeResult:
    """One episode of a method ("proposed", "centralized_ppo", ... or a MethodConfig):
    EpisodeResult(metrics, trajectories, events). policy overrides the method's policy."""
    return run_batch(scenario, seed, [episode_index], method, policy)[0]
