"""The in-process episode runner: world, orchestrator facade, planner and policy composed.

Episode protocol (the lockstep protocol the multi-node system follows, one tick t at a time):
  0. sample_episode(scenario, seed, episode_index) draws map, UAV pool, tasks and stressors.
     A fresh Orchestrator (seeded by rng_for(seed, ep, "orchestrator")) registers UAV i as
     "uav_{i}" with a credential and its profile, and takes task j as "task{j}" at time 0.
  1. every UAV still in contact (t < its dropout tick) sends a signed status (cell,
     normalized energy, payload carried, held task); a dropped UAV goes silent for good.
  2. check_deadlines(t): a UAV unheard for longer than the heartbeat deadline is dropped and
     its task re-queued once (the facade's re-dispatch after dropout; methods with
     redispatch_failed also re-queue a failed delivery once, OrchestratorConfig).
  3. dispatch_round(t): new assignments. A guided method asks the planner for a route from
     the UAV's cell to the task goal (seed: rng_for(seed, ep, "planner", i), one draw per plan).
  4. the policy acts on every flying UAV's observation (observation.py, rep entry 1.0) toward
     its local goal (the route cell `lookahead` past the furthest route cell reached, or the
     task goal), world.step.
  5. outcomes at t+1, by each UAV still in contact at t+1, in index order: a status, then
     its outcome: arrival at the task goal -> success, or a failed delivery (unreliable UAV);
     terminal crash or empty battery -> failure. collision = any collision event on the task.
     The UAV is idle again.
  6. the episode ends when every task is completed, failed or expired, or at t_max; every UAV
     in contact sends a last status, then end_episode(t_end, UAV-steps flown, collision events
     of the world) gives the metrics (edge_orchestrator.core.metrics).
Navigation is vectorized: the episodes of one batch share a BatchWorld, one observation
build and one policy act() on the rows of every flying UAV; dispatch and planning run per
episode. A batch gives the same per-episode results as single episodes (tested).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np

from edge_orchestrator.core.credentials import make_throwaway_secret
from edge_orchestrator.core.messages import Participant
from edge_orchestrator.core.metrics import EpisodeMetrics
from edge_orchestrator.core.orchestrator import Orchestrator
from edge_orchestrator.core.registry import OwnerKind, UavProfile
from edge_orchestrator.core.task_pool import TERMINAL_STATES
from sim_world.core.batch import BatchWorld
from sim_world.core.distance import distance_fields
from sim_world.core.observation import OBS_DIM, build_observations
from sim_world.core.scenario import rng_for, sample_episode

from uav_agent.core.mission import StepFlags, UavMission

from .methods import MethodConfig, get_method

_POLICIES: dict = {}


@dataclass
class EpisodeResult:
    """metrics: the metrics module's EpisodeMetrics; trajectories: per UAV a (T_i, 2) array of
    the cells it occupied (start first); events: (t, kind, uav, task, detail) dicts in order;
    payments: uav_id -> total R_i ({} for centralized)."""

    metrics: EpisodeMetrics
    trajectories: list
    events: list
    method: str
    seed: int
    episode_index: int
    payments: dict = field(default_factory=dict)
    t_end: int = 0


def resolve_policy(name_or_policy):
    """A Policy object (anything with act() and action_set) or a shipped name / path, cached."""
    if hasattr(name_or_policy, "act"):
        return name_or_policy
    if name_or_policy not in _POLICIES:
        from uav_agent.core.policy import load_policy
        _POLICIES[name_or_policy] = load_policy(name_or_policy)
    return _POLICIES[name_or_policy]


class _Episode:
    """One episode's orchestrator, participants and per-UAV task/route state."""

    def __init__(self, spec, method: MethodConfig, b: int):
        self.spec, self.method, self.b = spec, method, b
        cfg = spec.config
        self.n = spec.n_uavs
        self.orch = Orchestrator(method.orchestrator_config(cfg), make_throwaway_secret(),
                                 rng_for(spec.seed, spec.episode_index, "orchestrator"))
        self.ids = [f"uav_{i}" for i in range(self.n)]
        self.index = {u: i for i, u in enumerate(self.ids)}
        self.parts = []
        for uid, u in zip(self.ids, spec.uavs):
            cred = self.orch.issue_credential(uid, 0.0)
            prof = UavProfile(OwnerKind(u.owner_kind), u.payload_capacity, u.energy_capacity, u.rep_prior)
            self.orch.register(uid, prof, cred.token, 0.0)
            self.parts.append(Participant(cred))
        self.tasks = {}
        for t in spec.tasks:
            tid = f"task{t.task_id}"
            self.orch.submit_task(tid, t.goal, t.urgency, t.payload, t.deadline, t.value, 0.0)
            self.tasks[tid] = t
        self.missions = [UavMission(method.lookahead) for _ in range(self.n)]
        self.plan_rng = [rng_for(spec.seed, spec.episode_index, "planner", i) for i in range(self.n)]
        self.traj = [[tuple(int(v) for v in c)] for c in spec.starts]
        self.events: list = []
        self.done, self.t_end = False, cfg.t_max

    def log(self, t, kind, uav=None, task=None, **detail):
        self.events.append({"t": int(t), "kind": kind, "uav": uav, "task": task, **detail})

    def in_contact(self, i, t) -> bool:
        return t < int(self.spec.dropout_tick[i])

    def report_statuses(self, world, t):
        pos, energy = world.positions[self.b], world.energy[self.b]
        for i in range(self.n):
            if self.in_contact(i, t):
                self._status(i, (int(pos[i, 0]), int(pos[i, 1])), float(energy[i]), t)

    def _status(self, i, cell, energy, t, task_id=None):
        """UAV i's signed status; task_id: the task it reports on (default: the one it holds)."""
        m = self.missions[i]
        tid = task_id or m.task_id
        load = self.tasks[tid].payload if tid else 0.0
        env = self.parts[i].status(cell, energy, float(load), task_id=tid, available=not m.grounded)
        self.orch.report_status(env, float(t))

    def before_step(self, world, t):
        """Steps 1-3 of the protocol at tick t."""
        self.report_statuses(world, t)
        for uid in self.orch.check_deadlines(float(t)):
            self.log(t, "dropout_detected", uid, None)
        assigns = self.orch.dispatch_round(float(t))
        for i, m in enumerate(self.missions):  # tasks the orchestrator took back (deadline, dropout)
            tid = m.task_id
            if tid is not None and self.orch.registry.uavs[self.ids[i]].task_id != tid:
                self.log(t, "task_withdrawn", self.ids[i], tid, state=self.orch.pool.tasks[tid].state.value)
                m.withdraw()
                world.deactivate([self.b], [i])
        for a in assigns:
            i = self.index[a.uav_id]
            goal = self.tasks[a.task_id].goal
            world.set_targets(np.array([goal]), 0.0, env_ids=[self.b], uav_ids=[i])
            world.activate([self.b], [i])
            self.log(t, "redispatch" if a.reassignment else "assign", a.uav_id, a.task_id)
            self.missions[i].assign(a.task_id, goal)
            if self.method.planner:
                self.missions[i].route = self.plan(world, i, goal, t)

    def plan(self, world, i, goal, t):
        from planner_node.core.plan import plan_route
        start = tuple(int(v) for v in world.positions[self.b, i])
        seed = int(self.plan_rng[i].integers(0, 2**31 - 1))
        res = plan_route(self.spec.grid, start, goal, self.method.planner,
                         action_set=world.action_set, time_budget_s=self.method.planner_budget_s, seed=seed)
        self.log(t, "plan", self.ids[i], self.missions[i].task_id, success=bool(res.success),
                 length=len(res.path), note=res.message)
        return [tuple(int(v) for v in c) for c in res.path] if res.success and res.path else [tuple(goal)]

    def after_step(self, world, info, t1):
        """Step 5-6 of the protocol: outcomes of the step that ended at tick t1."""
        b = self.b
        pos = world.positions[b]
        for i, m in enumerate(self.missions):
            if info.acted[b, i]:
                self.traj[i].append((int(pos[i, 0]), int(pos[i, 1])))
            if info.dropped[b, i]:
                self.log(t1 - 1, "dropout", self.ids[i], m.task_id)
            outcome = m.after_step(StepFlags(
                reached=bool(info.reached[b, i]), delivery_failed=bool(info.delivery_failed[b, i]),
                collided=bool(info.collided[b, i]), crashed=bool(info.crashed[b, i]),
                out_of_energy=bool(info.out_of_energy[b, i])))
            if outcome is not None:
                self.outcome(i, t1, outcome, world)
        if all(t.state in TERMINAL_STATES for t in self.orch.pool.tasks.values()):
            self.finish(world, t1)

    def outcome(self, i, t1, outcome, world):
        cell = tuple(int(v) for v in world.positions[self.b, i])
        # status first, so e_i of Eq. (2) counts the last move's energy
        self._status(i, cell, float(world.energy[self.b, i]), t1, task_id=outcome.task_id)
        s = self.orch.report_outcome(self.parts[i].outcome(outcome.task_id, outcome.success,
                                                           outcome.collision), float(t1))
        self.log(t1, outcome.kind, self.ids[i], outcome.task_id, payment=s.payment, rep=s.rep)
        world.deactivate([self.b], [i])

    def finish(self, world, t_end):
        self.done, self.t_end = True, int(t_end)
        world.deactivate([self.b] * self.n, list(range(self.n)))

    def result(self, world) -> EpisodeResult:
        self.report_statuses(world, self.t_end)
        rep = self.orch.end_episode(float(self.t_end), int(world.steps[self.b].sum()),
                                    int(world.collisions[self.b].sum()))
        self.log(self.t_end, "end")
        return EpisodeResult(rep.metrics, [np.array(tr, dtype=np.int64) for tr in self.traj], self.events,
                             self.method.name, int(self.spec.seed), int(self.spec.episode_index),
                             dict(rep.payments), self.t_end)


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


def run_specs(specs, method, policy=None) -> list:
    """Play every EpisodeSpec under one method in one BatchWorld; EpisodeResults in order."""
    method = get_method(method)
    policy = resolve_policy(policy if policy is not None else method.policy)
    world = BatchWorld(specs)
    if int(policy.action_set) != world.action_set:
        raise ValueError(f"policy: action set {policy.action_set} != the scenario's {world.action_set}")
    world.set_enabled(np.zeros((world.B, world.N), dtype=bool))
    eps = [_Episode(s, method, b) for b, s in enumerate(specs)]
    cache = _FieldCache(world)
    for t in range(world.T):
        live = [e for e in eps if not e.done]
        if not live:
            break
        for e in live:
            if t >= e.spec.config.t_max:
                e.finish(world, e.spec.config.t_max)
            else:
                e.before_step(world, t)
        pos = world.positions
        goals = world.targets.copy()
        for e in live:
            for i, m in enumerate(e.missions):
                if m.route is not None and m.flying:
                    goals[e.b, i] = m.local_goal(pos[e.b, i])
        view = SimpleNamespace(B=world.B, N=world.N, G=world.G, positions=pos, targets=goals,
                               energy=world.energy, alive=world.alive, enabled=world.enabled,
                               arrived=world.arrived, blocked=~cache.passable)
        obs = build_observations(view, cache.fields(goals))
        active = world.active
        actions = np.zeros((world.B, world.N), dtype=np.int64)
        if active.any():  # the policy sees only UAVs that fly this tick
            actions[active] = np.asarray(policy.act(obs[active].reshape(-1, OBS_DIM)), dtype=np.int64)
        info = world.step(actions)
        for e in live:
            if not e.done:
                e.after_step(world, info, t + 1)
    return [e.result(world) for e in eps]


def run_batch(scenario, seed: int, episode_indices, method, policy=None) -> list:
    """Episodes `episode_indices` of a scenario (ScenarioConfig or FixedMap) under a seed."""
    specs = [sample_episode(scenario, int(seed), int(k)) for k in episode_indices]
    return run_specs(specs, method, policy)


def run_episode(scenario, seed: int, episode_index: int, method, policy=None) -> EpisodeResult:
    """One episode of a method ("proposed", "centralized_ppo", ... or a MethodConfig):
    EpisodeResult(metrics, trajectories, events). policy overrides the method's policy."""
    return run_batch(scenario, seed, [episode_index], method, policy)[0]
