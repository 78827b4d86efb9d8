"""Held-out evaluation of a greedy policy: Success, ReachSteps, Coll (event/step), EnergyLeft.

Seeds by role (uav_crowd_common.seeds, disjoint: rng_for keys every draw by the scenario seed):
  training   the run's --seed (0 .. seeds.MAX_TRAIN_SEED), episode indices 0 .. pool_size-1 (drawn lazily)
  tuning     VAL_SEED (early stopping / training-speed checks), episodes 0 .. n-1
  evaluation EVAL_SEED (evaluate CLI, policy_quality benchmark), episodes 0 .. n-1
Per UAV episode (the policy alone, goal = the disaster region, or the planner's waypoint
a few cells ahead when guidance is on):
  success      reached the region before T_max (and before its energy ran out)
  reach_steps  steps to the region (successful episodes)
  reach_ratio  reach_steps / BFS shortest path under the action set (successful episodes)
  coll         collision events / steps flown
  energy_left  normalized energy left at the end
run_episodes also returns per UAV episode: conflicts (steps it shared a cell with another UAV
that acted; conflicts_departure: within its first DEPARTURE moves), replans, and failure
(failure_kinds: dead_end, out_of_energy, timeout, crashed; "" for a success); reach_ticks
(ticks from the episode's start to arrival: reach_steps plus the ticks held on the ground by
the take-off rule, uav_agent.core.takeoff).
"""
from __future__ import annotations

import numpy as np

from sim_world.core.batch import BatchWorld
from sim_world.core.config import ScenarioConfig
from sim_world.core.distance import distance_field
from sim_world.core.observation import observe, observer_for
from sim_world.core.scenario import FixedMap, sample_episode
from uav_agent.core.mission import STALL, UavMission
from uav_agent.core.policy import fit_spec
from uav_agent.core.takeoff import TakeoffRule
from uav_crowd_common.seeding import rng_for
from uav_crowd_common.seeds import EVAL_SEED, VALIDATION_SEED as VAL_SEED, require

METRICS = ("success", "reach_steps", "reach_ratio", "coll", "energy_left")


def held_out_specs(config: ScenarioConfig, n: int, seed: int = EVAL_SEED, start: int = 0) -> list:
    return [sample_episode(config, seed, start + i) for i in range(n)]


STUCK_WINDOW, STUCK_CELLS = 20, 4   # a failure whose last 20 moves stayed within 4 cells
FAILURES = ("dead_end", "out_of_energy", "timeout", "crashed")
DEPARTURE = 10   # conflicts within a UAV's first 10 moves: leaving a shared start cell


class _Guide:
    """Each UAV flies its planner route as a mission does (UavMission.local_goal), planned
    again from where it is when UavMission.replan_reason says so (off route, blocked). Each
    plan draws its seed from the UAV's own "planner" stream, as AgentEpisode does."""

    def __init__(self, specs, world, algorithm, time_budget_s, lookahead, stall):
        from planner_node.core.plan import plan_route  # the planner core, no ROS
        rngs = [[rng_for(s.seed, s.episode_index, "planner", n) for n in range(s.n_uavs)] for s in specs]

        def plan(b, n, start, goal):
            return plan_route(specs[b].grid, start, goal, algorithm=algorithm, action_set=world.action_set,
                              time_budget_s=time_budget_s, seed=int(rngs[b][n].integers(0, 2**31 - 1)))
        self._plan, self.replans = plan, np.zeros((world.B, world.N), np.int64)
        self.missions, self._fields = [], {}
        self.blocked, self.action_set = world.blocked, world.action_set
        for b, s in enumerate(specs):
            row = []
            for n in range(s.n_uavs):
                mission = UavMission(lookahead, stall=stall)
                mission.assign("guided", tuple(int(v) for v in world.targets[b, n]))
                self._route(b, n, mission, tuple(int(v) for v in s.starts[n]))
                row.append(mission)
            self.missions.append(row)

    def _route(self, b, n, mission, start) -> None:
        res = self._plan(b, n, start, mission.goal)
        ok = bool(res.success and res.path)
        mission.set_route([tuple(c) for c in res.path] if ok else [mission.goal], planned=ok)

    def goals_and_fields(self, world, with_fields: bool = True):
        pos, active = world.positions, world.active
        goals = np.zeros((world.B, world.N, 2), np.int32)
        fields = np.zeros((world.B, world.N, world.G, world.G), np.int32) if with_fields else None
        for b, row in enumerate(self.missions):
            for n, mission in enumerate(row):
                cell = (int(pos[b, n, 0]), int(pos[b, n, 1]))
                if active[b, n] and mission.replan_reason(cell, self.blocked[b]) is not None:
                    self.replans[b, n] += 1
                    self._route(b, n, mission, cell)
                g = goals[b, n] = mission.local_goal(cell)
                if with_fields:
                    if (b, g) not in self._fields:
                        self._fields[(b, g)] = distance_field(~self.blocked[b], g, self.action_set)
                    fields[b, n] = self._fields[(b, g)]
        return goals, fields


class _Recent:
    """The cells of each UAV's last STUCK_WINDOW moves (a ring per UAV, written when it acts)."""

    def __init__(self, world):
        self.cells = np.full((STUCK_WINDOW, world.B, world.N), -1, np.int64)
        self.k = np.zeros((world.B, world.N), np.int64)
        self.b, self.n = np.indices((world.B, world.N))

    def add(self, world, acted) -> None:
        pos = world.positions
        self.cells[self.k[acted] % STUCK_WINDOW, self.b[acted], self.n[acted]] = (pos[..., 0] * world.G + pos[..., 1])[acted]
        self.k += acted

    def distinct(self) -> np.ndarray:
        """(B * N,) distinct cells among each UAV's last moves (unwritten slots, -1, count once)."""
        c = np.sort(self.cells, axis=0)
        return (1 + (np.diff(c, axis=0) != 0).sum(axis=0) - (c[0] == -1)).reshape(-1)


def failure_kinds(arrived, alive, energy, recent_cells) -> np.ndarray:
    """Why each UAV episode failed ("" when it succeeded), from what the world recorded:
    crashed; dead_end: its last STUCK_WINDOW moves stayed within STUCK_CELLS cells (it
    oscillated in a trap it cannot see out of, until its energy or time ran out);
    out_of_energy: it kept moving until the battery was empty; else timeout (T_max)."""
    kinds = np.full(arrived.shape, "timeout", dtype=object)
    kinds[energy <= 0] = "out_of_energy"
    kinds[recent_cells <= STUCK_CELLS] = "dead_end"
    kinds[~alive & (energy > 0)] = "crashed"
    kinds[arrived] = ""
    return kinds


def _take_off(world, rule: TakeoffRule, grounded: np.ndarray) -> None:
    """Lets the grounded UAVs that the rule clears take off (each sees the UAVs in the air
    at the start of the tick, as agents deciding at once do)."""
    air = world.active
    for b, n in zip(*np.nonzero(grounded & world.alive)):
        if rule.cleared(n, int(world.tick[b]), world.positions[b, n], world.positions[b][air[b]]):
            world.activate([b], [n])
            grounded[b, n] = False


def run_episodes(policy, specs, guidance: str | None = None, lookahead: int = 3,
                 time_budget_s: float = 0.2, takeoff: TakeoffRule = TakeoffRule(),
                 stall: int | None = STALL) -> dict:
    """Fly every spec to the end (one BatchWorld); per-UAV-episode metric arrays. takeoff:
    when each UAV leaves the depot (takeoff.ALL_AT_ONCE: all at tick 0); stall: UavMission's."""
    world = BatchWorld(specs)
    grounded = np.ones((world.B, world.N), bool)
    world.set_enabled(~grounded)
    spec = fit_spec(policy, world.action_set)  # what the policy reads, or refused
    full = world.distance_fields().copy()
    b_idx, n_idx = np.arange(world.B)[:, None], np.arange(world.N)[None, :]
    pos0 = world.positions
    shortest = full[b_idx, n_idx, pos0[..., 0], pos0[..., 1]].astype(np.float64)
    guide = _Guide(specs, world, guidance, time_budget_s, lookahead, stall) if guidance else None
    observer = observer_for(spec)
    conflicts = np.zeros((world.B, world.N), np.int64)
    early = np.zeros_like(conflicts)
    recent = _Recent(world)
    for _ in range(world.T):
        if grounded.any():
            _take_off(world, takeoff, grounded)
        if not world.active.any() and not (grounded & world.alive).any():
            break
        if guide is None:
            obs = observe(world, spec, full, observer=observer)
        else:
            goals, fields = guide.goals_and_fields(world, spec.mode == "bfs_oracle")
            obs = observe(world.observed(goals, world.alive & world.enabled & ~world.arrived), spec,
                          fields, observer=observer)
        a = policy.act(obs.reshape(-1, obs.shape[-1])).reshape(world.B, world.N)
        acted = world.active
        info = world.step(a)
        conflicts += info.conflict
        early += info.conflict & (world.steps <= DEPARTURE)
        recent.add(world, acted)
    success = world.arrived.reshape(-1).astype(np.float64)
    steps = world.steps.reshape(-1).astype(np.float64)
    reach = np.where(success > 0, steps, np.nan)
    return {"success": success, "reach_steps": reach,
            "reach_ticks": np.where(success > 0, world.reach_tick.reshape(-1), np.nan),
            "reach_ratio": reach / np.maximum(shortest.reshape(-1), 1.0),
            "coll": world.collisions.reshape(-1) / np.maximum(steps, 1.0),
            "energy_left": world.energy.reshape(-1).astype(np.float64),
            "shortest": shortest.reshape(-1), "steps": steps,
            "collisions": world.collisions.reshape(-1).astype(np.float64),
            "conflicts": conflicts.reshape(-1).astype(np.float64),
            "conflicts_departure": early.reshape(-1).astype(np.float64),
            "replans": (guide.replans if guide else np.zeros_like(conflicts)).reshape(-1).astype(np.float64),
            "failure": failure_kinds(world.arrived.reshape(-1), world.alive.reshape(-1),
                                     world.energy.reshape(-1), recent.distinct())}


def per_map(values: np.ndarray, n_uavs: int, reduce=np.nanmean) -> np.ndarray:
    """(maps,) per-map statistic of (maps * N,) per-UAV values (NaN-aware): the unit of the
    paired tests, since the methods compared fly the same maps."""
    v = values.reshape(-1, n_uavs)
    with np.errstate(all="ignore"):
        return np.array([reduce(row) if np.isfinite(row).any() else np.nan for row in v])


def summarize(per_episode: dict) -> dict:
    """{metric: (mean, std)} ignoring NaNs (reach_* are over successful episodes)."""
    out = {}
    for k in METRICS:
        v = per_episode[k]
        v = v[~np.isnan(v)]
        out[k] = (float(v.mean()), float(v.std())) if len(v) else (float("nan"), float("nan"))
    out["episodes"] = int(len(per_episode["success"]))
    return out


def evaluate_policy(policy, config: ScenarioConfig | None = None, n_maps: int = 500,
                    seed: int = EVAL_SEED, specs=None, guidance: str | None = None,
                    lookahead: int = 3, chunk: int = 500) -> dict:
    """Mean/std metrics of `policy` on n_maps held-out maps of `config` (action set forced to
    the policy's; n_uavs kept) or on the given specs. guidance: a planner algorithm name
    ("GA_ACO", "ASTAR", ...) to steer by the planner's waypoints, None for the policy alone.
    """
    if specs is None:
        cfg = (config or ScenarioConfig(n_uavs=1)).replace(action_set=policy.action_set)
        require(("tuning", "evaluation"), [seed], "seed")
        specs = held_out_specs(cfg, n_maps, seed)
    groups = {}
    for s in specs:  # one BatchWorld per (G, N, action set, t_max)
        c = s.config
        groups.setdefault((c.grid_size, s.n_uavs, c.action_set, c.t_max), []).append(s)
    parts = []
    for group in groups.values():
        for i in range(0, len(group), chunk):
            parts.append(run_episodes(policy, group[i:i + chunk], guidance, lookahead))
    per = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    return {**summarize(per), "per_episode": per}


def specs_from_source(source, n_maps: int, seed: int = EVAL_SEED) -> list:
    """Held-out specs of a config, or n_maps draws (stressors) of a fixed map."""
    if isinstance(source, FixedMap):
        return [sample_episode(source, seed, i) for i in range(n_maps)]
    return held_out_specs(source, n_maps, seed)
