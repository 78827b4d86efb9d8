"""Episode draws of Section 5.2 step (1)-(2): map, disaster region, UAV pool, tasks, stressors.

Every draw comes from `rng_for(seed, episode_index, component[, uav_id])`, an independent
numpy generator per (episode, component, UAV), so any process (the batch evaluator, the world
node, an agent node) re-derives the same values in any order.
Components: "map", "tasks", "unreliable"; per UAV: "profile", "dropout", "action_noise",
"delivery".
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from uav_crowd_common.seeding import rng_for  # noqa: F401  (the project's seeding rule)

from .config import OWNER_KINDS, ConfigError, ScenarioConfig
from .distance import UNREACHABLE, distance_field, reachable
from .grid_map import GridMap
from .map_families import draw_obstacles

NEVER = np.int64(2**31 - 1)  # dropout tick of a UAV that never drops out


class NoMapError(ConfigError, RuntimeError):
    """No acceptable map within max_resamples: the parameters named by .field cannot make one."""


@dataclass(frozen=True)
class UavProfile:
    """One crowd UAV: owner kind, payload units, battery (move units), prior reliability."""

    uav_id: int
    owner_kind: str
    payload_capacity: float
    energy_capacity: float
    rep_prior: float


@dataclass(frozen=True)
class Task:
    """A delivery to a goal cell in the disaster region: urgency (0,1], payload, deadline, value."""

    task_id: int
    goal: tuple
    urgency: float
    payload: float
    deadline: int
    value: float


@dataclass
class FixedMap:
    """A map given by a file: grid, starts and tasks fixed; profiles fixed or drawn; stress drawn."""

    config: ScenarioConfig
    grid: GridMap
    starts: np.ndarray
    tasks: tuple
    uavs: tuple | None = None
    name: str = ""

    def __post_init__(self) -> None:
        self.starts = np.asarray(self.starts, dtype=np.int64).reshape(-1, 2)
        self.tasks = tuple(self.tasks)
        g = self.grid.size
        if self.config.grid_size != g or self.config.n_uavs != len(self.starts):
            raise ValueError("config: grid_size/n_uavs must match the fixed map")
        blocked = self.grid.blocked()
        for i, (x, y) in enumerate(self.starts):
            if not (0 <= x < g and 0 <= y < g) or blocked[x, y]:
                raise ValueError(f"starts[{i}]: {[int(x), int(y)]} must be a free cell in [0, {g - 1}]^2")
        if len({tuple(s) for s in self.starts.tolist()}) != len(self.starts):
            raise ValueError("starts: cells must be distinct")
        if not self.tasks:
            raise ValueError("tasks: need at least one task")
        for t in self.tasks:
            gx, gy = t.goal
            if not (0 <= gx < g and 0 <= gy < g) or blocked[gx, gy]:
                raise ValueError(f"tasks[{t.task_id}].goal: {list(t.goal)} must be a free cell in [0, {g - 1}]^2")
            d = distance_field(~blocked, t.goal, self.config.action_set)
            if (d[self.starts[:, 0], self.starts[:, 1]] >= UNREACHABLE).any():
                raise ValueError(f"tasks[{t.task_id}].goal: {list(t.goal)} unreachable from some start")
        if self.uavs is not None and len(self.uavs) != len(self.starts):
            raise ValueError(f"uavs: need {len(self.starts)} profiles, got {len(self.uavs)}")


@dataclass
class EpisodeSpec:
    """One episode, fully drawn up front (the world only reads it).

    starts (N, 2); unreliable (N,) bool; dropout_tick (N,) (NEVER if the UAV stays);
    delivery_failure (N,): an unreliable UAV's delivery-failure probability (a campaign's pool
    sets it per UAV; None: config.unreliable_delivery_failure for all);
    noise_u / noise_action / delivery_u (N, t_max): per-tick uniforms and replacement actions
    of the stressors (used only for unreliable UAVs); resamples: rejected maps before this one.
    """

    config: ScenarioConfig
    seed: int
    episode_index: int
    grid: GridMap
    starts: np.ndarray
    uavs: tuple
    tasks: tuple
    unreliable: np.ndarray
    dropout_tick: np.ndarray
    noise_u: np.ndarray
    noise_action: np.ndarray
    delivery_u: np.ndarray
    depot: tuple | None = None
    resamples: int = 0
    extra: dict = field(default_factory=dict)
    delivery_failure: np.ndarray | None = None   # (N,) per-UAV; None: the config's value

    @property
    def n_uavs(self) -> int:
        return len(self.starts)

    @property
    def energy_capacity(self) -> np.ndarray:
        return np.array([u.energy_capacity for u in self.uavs], dtype=np.float64)

    @property
    def rep_prior(self) -> np.ndarray:
        return np.array([u.rep_prior for u in self.uavs], dtype=np.float64)

    def to_fixed_map(self, name: str = "") -> FixedMap:
        """This episode's map, starts, tasks and profiles as a FixedMap (to save to a file)."""
        return FixedMap(self.config, self.grid, self.starts.copy(), self.tasks, self.uavs, name)


def _pick(rng: np.random.Generator, mask: np.ndarray, k: int) -> np.ndarray | None:
    """k distinct cells (k, 2) drawn uniformly from mask, or None if too few."""
    cells = np.argwhere(mask)
    if len(cells) < k:
        return None
    return cells[rng.choice(len(cells), size=k, replace=False)]


def _sample_map(cfg: ScenarioConfig, rng: np.random.Generator):
    """One candidate map; returns (grid, starts, depot, goal_cells) or None to resample."""
    g = cfg.grid_size
    if cfg.map_family == "uniform":
        obstacles = np.zeros((g, g), dtype=bool)
        allowed = np.ones((g, g), dtype=bool)
        if cfg.depot is not None:
            allowed[cfg.depot] = False  # the fixed depot is never an obstacle
        obs_cells = _pick(rng, allowed, cfg.n_obstacles)
        if obs_cells is None:
            return None
        obstacles[obs_cells[:, 0], obs_cells[:, 1]] = True
    else:
        obstacles = draw_obstacles(cfg, rng)
    restricted = np.zeros((g, g), dtype=bool)
    s = cfg.restricted_zone_size
    for x0, y0 in rng.integers(0, g - s + 1, size=(cfg.restricted_zones, 2)):
        restricted[x0:x0 + s, y0:y0 + s] = True
    grid = GridMap(g, obstacles, restricted, cfg.restricted_mode)
    free = ~grid.blocked()
    depot = None
    if cfg.start_mode == "depot":
        depot = cfg.depot if cfg.depot is not None else tuple(int(v) for v in _pick(rng, free, 1)[0])
        if not free[depot]:
            return None
        d = distance_field(free, depot, cfg.action_set)
        cells = np.argwhere(d < UNREACHABLE)
        if len(cells) < cfg.n_uavs:
            return None
        tie = rng.random(len(cells))  # random tie-break among equally near cells
        order = np.lexsort((tie, d[cells[:, 0], cells[:, 1]]))
        starts = cells[order[:cfg.n_uavs]]
    else:
        starts = _pick(rng, free, cfg.n_uavs)
        if starts is None:
            return None
    not_start = free.copy()
    not_start[starts[:, 0], starts[:, 1]] = False
    center = _pick(rng, not_start, 1)
    if center is None:
        return None
    grid.region_center = (int(center[0, 0]), int(center[0, 1]))
    grid.region_radius = float(cfg.region_radius)
    # accept only if every start reaches the region center (BFS reachability over the action set)
    reach = reachable(free, grid.region_center, cfg.action_set)
    if not reach[starts[:, 0], starts[:, 1]].all():
        return None
    goal_cells = np.argwhere(grid.region_mask() & not_start & reach)
    return grid, starts.astype(np.int64), depot, goal_cells


def _draw_profiles(cfg: ScenarioConfig, seed: int, ep: int, n: int) -> tuple:
    kinds = [k for k in OWNER_KINDS if k in cfg.profiles]
    w = np.array([cfg.profiles[k].weight for k in kinds], dtype=np.float64)
    w /= w.sum()
    out = []
    for i in range(n):
        rng = rng_for(seed, ep, "profile", i)
        kind = kinds[int(rng.choice(len(kinds), p=w))]
        p = cfg.profiles[kind]
        out.append(UavProfile(i, kind, float(rng.uniform(*p.payload_capacity)),
                              float(cfg.energy_budget * rng.uniform(*p.energy_capacity)),
                              float(rng.uniform(*p.rep_prior))))
    return tuple(out)


def _draw_tasks(cfg: ScenarioConfig, rng: np.random.Generator, goal_cells: np.ndarray,
                max_payload: float, n: int | None = None) -> tuple:
    """n (default cfg.n_tasks) tasks at region cells; payloads capped at the pool's largest
    capacity, so every task has a UAV that can carry it."""
    td = cfg.tasks
    p_hi = min(td.payload[1], max_payload)
    p_lo = min(td.payload[0], p_hi)
    out = []
    for j in range(cfg.n_tasks if n is None else n):
        goal = goal_cells[rng.integers(len(goal_cells))]
        lo, hi = td.urgency
        urgency = hi - (hi - lo) * rng.random()  # in (lo, hi]: urgency is never 0
        out.append(Task(j, (int(goal[0]), int(goal[1])), float(urgency), float(rng.uniform(p_lo, p_hi)),
                        int(rng.integers(td.deadline[0], td.deadline[1] + 1)), float(rng.uniform(*td.value))))
    return tuple(out)


def _draw_stress(cfg: ScenarioConfig, seed: int, ep: int, n: int, pool=None) -> dict:
    # permutation drawn always, first round(r*N) unreliable: sets nest as r grows
    perm = rng_for(seed, ep, "unreliable").permutation(n)
    unreliable = np.zeros(n, dtype=bool)
    unreliable[perm[:cfg.n_unreliable]] = True
    failure = None
    if pool is not None:   # a campaign: who is unreliable is the pool's, for every episode
        if len(pool.unreliable) != n:
            raise ValueError(f"pool: has {len(pool.unreliable)} UAVs, the episode needs {n}")
        unreliable, failure = pool.unreliable.copy(), pool.delivery_failure.copy()
    t = cfg.t_max
    window = min(cfg.dropout_window or t, t)
    dropout = np.full(n, NEVER, dtype=np.int64)
    noise_u = np.empty((n, t), dtype=np.float32)
    noise_a = np.empty((n, t), dtype=np.int8)
    deliv = np.empty((n, t), dtype=np.float32)
    for i in range(n):
        r = rng_for(seed, ep, "dropout", i)
        u, tick = r.random(), int(r.integers(1, window)) if window > 1 else int(NEVER)
        if u < cfg.p_drop:
            dropout[i] = tick
        r = rng_for(seed, ep, "action_noise", i)
        noise_u[i] = r.random(t, dtype=np.float32)
        noise_a[i] = r.integers(0, cfg.action_set, t, dtype=np.int8)
        deliv[i] = rng_for(seed, ep, "delivery", i).random(t, dtype=np.float32)
    return dict(unreliable=unreliable, dropout_tick=dropout, noise_u=noise_u,
                noise_action=noise_a, delivery_u=deliv, delivery_failure=failure)


def _resolve_seed(source, seed_or_rng) -> int:
    if seed_or_rng is None:
        return int(source.seed if isinstance(source, ScenarioConfig) else source.config.seed)
    if isinstance(seed_or_rng, np.random.Generator):
        return int(seed_or_rng.integers(0, 2**63 - 1))
    return int(seed_or_rng)


def sample_episode(source: ScenarioConfig | FixedMap, seed_or_rng=None, episode_index: int = 0,
                   pool=None) -> EpisodeSpec:
    """Draw episode `episode_index` of a config (or a fixed map) under a seed.

    seed_or_rng: int seed, a Generator (one int seed is drawn from it), or None (config.seed).
    pool: a campaign's participant pool (sim_world.core.campaign.ParticipantPool): its declared
    profiles, unreliable flags and failure probabilities replace the episode's own draws (map,
    starts, tasks and stressor timings are still drawn per episode).
    Raises NoMapError (a ValueError and a RuntimeError, naming the field) if no acceptable map
    is found within config.max_resamples resamples.
    """
    seed = _resolve_seed(source, seed_or_rng)
    ep = int(episode_index)
    if isinstance(source, FixedMap):
        cfg = source.config
        if cfg.operations is not None:
            raise ConfigError("operations", "operations mode draws its maps: give a scenario, "
                                            "not a fixed map")
        stress = _draw_stress(cfg, seed, ep, len(source.starts), pool)
        uavs = pool.profiles if pool is not None else (
            source.uavs or _draw_profiles(cfg, seed, ep, len(source.starts)))
        return EpisodeSpec(cfg, seed, ep, source.grid, source.starts.copy(), tuple(uavs),
                           source.tasks, **stress)
    cfg = source
    rng = rng_for(seed, ep, "map")
    for attempt in range(cfg.max_resamples + 1):
        drawn = _sample_map(cfg, rng)
        if drawn is not None:
            break
    else:
        if cfg.map_family == "uniform":
            field, what = "obstacle_density", f"obstacles={cfg.n_obstacles}"
        else:
            field, what = "map_family", f"map_family={cfg.map_family}"
        raise NoMapError(field, f"no map with every start reaching the region after {cfg.max_resamples} "
                                f"resamples (grid_size={cfg.grid_size}, {what}, n_uavs={cfg.n_uavs})")
    grid, starts, depot, goal_cells = drawn
    uavs = pool.profiles if pool is not None else _draw_profiles(cfg, seed, ep, cfg.n_uavs)
    tasks = _draw_tasks(cfg, rng_for(seed, ep, "tasks"), goal_cells,
                        max(u.payload_capacity for u in uavs))
    spec = EpisodeSpec(cfg, seed, ep, grid, starts, uavs, tasks,
                       depot=depot, resamples=attempt, **_draw_stress(cfg, seed, ep, cfg.n_uavs, pool))
    if cfg.operations is not None:   # the task stream replaces the episode's tasks
        from .operations import with_stream   # it imports this module
        spec = with_stream(spec, goal_cells)
    return spec


def sample_episodes(source, seed=None, count: int = 1, start: int = 0) -> list:
    """Episodes start .. start+count-1 of a source (a batch of specs for BatchWorld)."""
    return [sample_episode(source, seed, start + i) for i in range(count)]
