"""Scenario configuration of Section 5.1 / Tables 1 and 4: every knob of an episode draw.

`ScenarioConfig` is validated on construction; a bad value raises `ConfigError` (a
ValueError) whose message names the field and its allowed range, and whose `.field`
attribute holds the dotted field name (e.g. "profiles.individual.rep_prior").
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields
from typing import Any

from uav_crowd_common import names

from .map_families import FAMILIES

OWNER_KINDS = ("individual", "enterprise", "public")
START_MODES = ("depot", "random")
COLLISION_MODES = ("bounce", "terminal")
RESTRICTED_MODES = ("hard", "penalty")
MIN_GRID, MAX_GRID = 4, names.MAX_GRID


class ConfigError(ValueError):
    """A config value out of range; `.field` names the offending field."""

    def __init__(self, field_name: str, message: str) -> None:
        super().__init__(f"{field_name}: {message}")
        self.field = field_name


def _range(name: str, value: Any, lo: float, hi: float, *, lo_open=False, hi_open=False,
           integer=False) -> None:
    """Check lo <= value <= hi (open ends when asked); raise ConfigError naming the range."""
    if integer and (isinstance(value, bool) or not isinstance(value, int)):
        raise ConfigError(name, f"must be an integer, got {value!r}")
    if not integer and (isinstance(value, bool) or not isinstance(value, (int, float))):
        raise ConfigError(name, f"must be a number, got {value!r}")
    if isinstance(value, float) and math.isnan(value):
        raise ConfigError(name, "must not be NaN")
    bad_lo = value <= lo if lo_open else value < lo
    bad_hi = value >= hi if hi_open else value > hi
    if bad_lo or bad_hi:
        left, right = ("(" if lo_open else "["), (")" if hi_open else "]")
        raise ConfigError(name, f"must be in {left}{lo}, {hi}{right}, got {value!r}")


def _interval(name: str, value: Any, lo: float, hi: float, *, lo_open=False) -> tuple:
    """A (low, high) pair with lo <= low <= high <= hi."""
    try:
        low, high = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ConfigError(name, f"must be a [low, high] pair, got {value!r}") from None
    _range(name + "[0]", low, lo, hi, lo_open=lo_open)
    _range(name + "[1]", high, lo, hi, lo_open=lo_open)
    if low > high:
        raise ConfigError(name, f"low must be <= high, got {value!r}")
    return (low, high)


@dataclass
class OwnerProfile:
    """Distribution of one owner kind's UAVs (heterogeneous crowd of Section 5.1).

    weight: share of the pool drawn from this kind (weights are normalized).
    payload_capacity: uniform range of payload units the UAV can carry.
    energy_capacity: uniform range of the UAV's battery as a multiple of
        ScenarioConfig.energy_budget (so 1.0 = energy_budget move units).
    rep_prior: uniform range of the prior reliability (rep) in [0, 1].
    """

    weight: float = 1.0
    payload_capacity: tuple = (1.0, 3.0)
    energy_capacity: tuple = (0.8, 1.2)
    rep_prior: tuple = (0.6, 0.95)

    def validate(self, prefix: str) -> None:
        _range(prefix + ".weight", self.weight, 0.0, math.inf)
        self.payload_capacity = _interval(prefix + ".payload_capacity", self.payload_capacity, 0, math.inf)
        self.energy_capacity = _interval(prefix + ".energy_capacity", self.energy_capacity, 0, math.inf,
                                         lo_open=True)
        self.rep_prior = _interval(prefix + ".rep_prior", self.rep_prior, 0.0, 1.0)


def _default_profiles() -> dict:
    return {
        "individual": OwnerProfile(0.5, (1.0, 2.0), (0.6, 1.0), (0.5, 0.9)),
        "enterprise": OwnerProfile(0.3, (2.0, 5.0), (0.9, 1.4), (0.7, 0.95)),
        "public": OwnerProfile(0.2, (1.0, 4.0), (1.0, 1.5), (0.8, 1.0)),
    }


@dataclass
class TaskDistribution:
    """Uniform ranges of a task's urgency (0, 1], payload units, deadline (steps), value."""

    urgency: tuple = (0.1, 1.0)
    payload: tuple = (0.5, 3.0)
    deadline: tuple = (40, 200)
    value: tuple = (1.0, 10.0)

    def validate(self, prefix: str) -> None:
        self.urgency = _interval(prefix + ".urgency", self.urgency, 0.0, 1.0, lo_open=True)
        self.payload = _interval(prefix + ".payload", self.payload, 0.0, math.inf)
        lo, hi = _interval(prefix + ".deadline", self.deadline, 1, math.inf)
        self.deadline = (int(lo), int(hi))
        self.value = _interval(prefix + ".value", self.value, 0.0, math.inf)


@dataclass
class ScenarioConfig:
    """Everything needed to draw episodes; defaults are the paper's (Tables 1, 4).

    grid_size G in [4, 64] (paper: 16, sweeps 12 and 20).
    obstacle_density in [0, 1) or obstacle_count (overrides density when set); the count
        is round(density * G * G): 38 on 16x16 at 0.15.
    region_radius R >= 0: disaster region = cells within Euclidean R of its center (0: a cell).
    n_uavs >= 1, n_tasks >= 1; start_mode "depot" (UAVs on the free cells nearest the depot
        cell; depot None = a uniform free cell per episode) or "random" (distinct free cells).
    t_max > 0 steps; action_set 4 or 8; collision_mode "bounce" (default) or "terminal".
    energy_budget > 0 move units (straight move 1, diagonal sqrt 2); each UAV's capacity is
        energy_budget times a factor drawn from its owner profile.
    map_family: "uniform" (obstacle_density / obstacle_count cells at random, the paper's), or a
        structured family of map_families.py that ignores density and count: "maze"
        (corridor_width), "rooms" (room_size, door_width), "serpentine" (corridor_width),
        "u_trap" (n_traps U walls of side trap_size).
    restricted_zones >= 0 square zones of side restricted_zone_size, restricted_mode
        "hard" (moves into them rejected) or "penalty" (allowed, flagged).
    unreliable_ratio r in [0, 1]: exactly round(r * n_uavs) UAVs are unreliable; such a UAV's
        action is replaced by a uniform random one with prob. unreliable_action_noise per
        step, and its delivery fails on arrival with prob. unreliable_delivery_failure.
    p_drop in [0, 1]: with this prob. a UAV drops out at a tick uniform in [1, min(dropout_window, t_max))
        (dropout_window None: t_max). The paper does not say when a participant leaves; a
        window as long as the missions (tens of ticks) makes the dropout sweep bite.
    Task payloads are drawn uniform in [lo, min(hi, the pool's largest payload capacity)], so
    some UAV of the pool can carry every task (Eq. 13 then decides which).
    operations: None (an episode of n_tasks tasks), or operations mode's OperationsConfig
        (ops_config.py: a Poisson task stream; its duration becomes t_max).
    """

    grid_size: int = 16
    obstacle_density: float = 0.15
    obstacle_count: int | None = None
    region_radius: float = 0.0
    n_uavs: int = 5
    n_tasks: int = 3
    start_mode: str = "depot"
    depot: tuple | None = None
    t_max: int = 200
    action_set: int = 8
    collision_mode: str = "bounce"
    energy_budget: float = 100.0
    map_family: str = "uniform"
    corridor_width: int = 1
    room_size: int = 4
    door_width: int = 1
    n_traps: int = 3
    trap_size: int = 5
    restricted_zones: int = 0
    restricted_zone_size: int = 2
    restricted_mode: str = "hard"
    unreliable_ratio: float = 0.0
    unreliable_action_noise: float = 0.3
    unreliable_delivery_failure: float = 0.3
    p_drop: float = 0.0
    dropout_window: int | None = 30
    profiles: dict = field(default_factory=_default_profiles)
    tasks: TaskDistribution = field(default_factory=TaskDistribution)
    max_resamples: int = 1000
    seed: int = 0
    operations: Any = None

    def __post_init__(self) -> None:
        _range("grid_size", self.grid_size, MIN_GRID, MAX_GRID, integer=True)
        cells = self.grid_size**2
        _range("obstacle_density", self.obstacle_density, 0.0, 1.0, hi_open=True)
        if self.obstacle_count is not None:
            _range("obstacle_count", self.obstacle_count, 0, cells - 1, integer=True)
        _range("region_radius", self.region_radius, 0.0, float(self.grid_size))
        _range("n_uavs", self.n_uavs, 1, cells, integer=True)
        _range("n_tasks", self.n_tasks, 1, 10_000, integer=True)
        if self.start_mode not in START_MODES:
            raise ConfigError("start_mode", f"must be one of {START_MODES}, got {self.start_mode!r}")
        if self.depot is not None:
            if len(self.depot) != 2:
                raise ConfigError("depot", f"must be [x, y] or null, got {self.depot!r}")
            for i, v in enumerate(self.depot):
                _range(f"depot[{i}]", v, 0, self.grid_size - 1, integer=True)
            self.depot = (int(self.depot[0]), int(self.depot[1]))
        _range("t_max", self.t_max, 1, names.MAX_T_MAX, integer=True)
        if self.action_set not in (4, 8):
            raise ConfigError("action_set", f"must be 4 or 8, got {self.action_set!r}")
        if self.collision_mode not in COLLISION_MODES:
            raise ConfigError("collision_mode", f"must be one of {COLLISION_MODES}, got {self.collision_mode!r}")
        _range("energy_budget", self.energy_budget, 0.0, math.inf, lo_open=True)
        self._check_family()
        _range("restricted_zones", self.restricted_zones, 0, cells, integer=True)
        _range("restricted_zone_size", self.restricted_zone_size, 1, self.grid_size, integer=True)
        if self.restricted_mode not in RESTRICTED_MODES:
            raise ConfigError("restricted_mode", f"must be one of {RESTRICTED_MODES}, got {self.restricted_mode!r}")
        for name in ("unreliable_ratio", "unreliable_action_noise", "unreliable_delivery_failure", "p_drop"):
            _range(name, getattr(self, name), 0.0, 1.0)
        if self.dropout_window is not None:
            _range("dropout_window", self.dropout_window, 2, 10**9, integer=True)
        _range("max_resamples", self.max_resamples, 0, 10**7, integer=True)
        _range("seed", self.seed, 0, 2**63 - 1, integer=True)
        # more UAVs than free cells can never be placed
        free = cells - self.n_obstacles
        if self.map_family == "uniform" and self.n_uavs > free - 1:
            raise ConfigError("n_uavs", f"must be in [1, {free - 1}] (free cells minus the region "
                                        f"center) for this grid and obstacle count, got {self.n_uavs}")
        self._coerce_nested()
        if self.operations is not None:
            from .ops_config import coerce   # it imports this module
            coerce(self)

    def _check_family(self) -> None:
        """Family parameters that cannot make a map on this grid are refused by name."""
        if self.map_family not in FAMILIES:
            raise ConfigError("map_family", f"must be one of {FAMILIES}, got {self.map_family!r}")
        g = self.grid_size
        for name in ("corridor_width", "room_size", "door_width", "trap_size"):
            _range(name, getattr(self, name), 1, 10**6, integer=True)  # upper bounds: per family
        _range("n_traps", self.n_traps, 0, 1000, integer=True)
        fit = {"maze": ("corridor_width", (g + 1) // 2 - 1, "2 maze cells per side"),
               "serpentine": ("corridor_width", (g - 1) // 2, "2 corridors"),
               "rooms": ("room_size", (g + 1) // 2 - 1, "2 rooms per side")}.get(self.map_family)
        if fit and getattr(self, fit[0]) > fit[1]:
            raise ConfigError(fit[0], f"{getattr(self, fit[0])} leaves fewer than {fit[2]} of a "
                                      f"{g}x{g} grid ({self.map_family}: at most {fit[1]})")
        if self.map_family == "rooms" and self.door_width > self.room_size:
            raise ConfigError("door_width", f"must be <= room_size ({self.room_size}), got {self.door_width}")
        if self.map_family == "u_trap" and not 3 <= self.trap_size <= g:
            raise ConfigError("trap_size", f"must be in [3, {g}] (a U needs 3 cells a side), got {self.trap_size}")

    def _coerce_nested(self) -> None:
        if not isinstance(self.profiles, dict) or not self.profiles:
            raise ConfigError("profiles", f"must map owner kinds {OWNER_KINDS} to profiles")
        out = {}
        for kind, prof in self.profiles.items():
            if kind not in OWNER_KINDS:
                raise ConfigError("profiles", f"owner kind must be one of {OWNER_KINDS}, got {kind!r}")
            if isinstance(prof, dict):
                prof = _build(OwnerProfile, prof, "profiles." + kind)
            prof.validate("profiles." + kind)
            out[kind] = prof
        if sum(p.weight for p in out.values()) <= 0:
            raise ConfigError("profiles", "weights must sum to > 0")
        self.profiles = out
        if isinstance(self.tasks, dict):
            self.tasks = _build(TaskDistribution, self.tasks, "tasks")
        self.tasks.validate("tasks")

    @property
    def n_obstacles(self) -> int:
        """Obstacle cells per map: obstacle_count, else round-half-up(density * G^2)."""
        if self.obstacle_count is not None:
            return self.obstacle_count
        return int(math.floor(self.obstacle_density * self.grid_size**2 + 0.5))

    @property
    def n_unreliable(self) -> int:
        """Exactly round-half-up(r * N) unreliable UAVs per episode."""
        return int(math.floor(self.unreliable_ratio * self.n_uavs + 0.5))

    def to_dict(self) -> dict:
        """Plain dict (lists, not tuples) that from_dict and the scenario files accept."""
        d = asdict(self)
        if d["operations"] is None:   # an episode config's dict as it was before operations mode
            del d["operations"]
        return _listify(d)

    @classmethod
    def from_dict(cls, data: dict) -> "ScenarioConfig":
        return _build(cls, data, "")

    def replace(self, **changes) -> "ScenarioConfig":
        d = self.to_dict()
        d.update(changes)
        return ScenarioConfig.from_dict(d)


def _listify(obj):
    if isinstance(obj, dict):
        return {k: _listify(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_listify(v) for v in obj]
    return obj


def _build(cls, data: Any, prefix: str):
    """Construct dataclass cls from a dict, rejecting unknown keys by name."""
    if not isinstance(data, dict):
        raise ConfigError(prefix or cls.__name__, f"must be a mapping, got {type(data).__name__}")
    known = {f.name for f in fields(cls)}
    for key in data:
        if key not in known:
            name = f"{prefix}.{key}" if prefix else str(key)
            raise ConfigError(name, f"unknown field (allowed: {sorted(known)})")
    return cls(**data)
