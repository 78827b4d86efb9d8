"""A campaign's participant pool (issue 13): the crowd that flies K episodes of one scenario.

Drawn once per (scenario, seed), from `rng_for(seed, POOL_EPISODE, component[, uav])`, so the
pool is the same whichever episode a process starts from. What each owner *declares* (the
profile it registers: owner kind, payload, battery, prior reliability rep_prior) and the
hidden *truth* the world applies (who is unreliable, each unreliable UAV's delivery-failure
probability) are drawn independently: a declared prior says nothing about the truth, and
with `over_declare` > 0 a share of the owners declare a prior in `over_declare_range`
whatever their UAV is. Only the world reads the truth; the orchestrator learns it from
outcomes (Eq. 3). Episodes k = 0..K-1 keep the pool while maps, starts, tasks and the
stressors' timings are drawn per episode (`campaign_episode`).
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, replace

import numpy as np

from uav_crowd_common.json_fields import json_fields
from uav_crowd_common.seeding import rng_for

from .config import ScenarioConfig
from .scenario import EpisodeSpec, FixedMap, _draw_profiles, sample_episode

POOL_EPISODE = 2**31 - 1   # the episode index of the campaign-level draws (no episode uses it)


def _range01(name: str, lo_hi) -> tuple:
    lo, hi = (float(v) for v in lo_hi)
    if not 0.0 <= lo <= hi <= 1.0:
        raise ValueError(f"{name}: need 0 <= lo <= hi <= 1, got {list(lo_hi)}")
    return lo, hi


@dataclass(frozen=True)
class PoolOptions:
    """failure: the range an unreliable UAV's delivery-failure probability is drawn from
    (None: every unreliable UAV has the scenario's unreliable_delivery_failure);
    over_declare: share of owners in [0, 1] who declare a prior drawn from over_declare_range
    instead of their owner profile's range."""

    failure: tuple | None = None
    over_declare: float = 0.0
    over_declare_range: tuple = (0.9, 1.0)

    def __post_init__(self):
        if self.failure is not None:
            object.__setattr__(self, "failure", _range01("failure", self.failure))
        object.__setattr__(self, "over_declare_range",
                           _range01("over_declare_range", self.over_declare_range))
        if not 0.0 <= float(self.over_declare) <= 1.0:
            raise ValueError(f"over_declare: must be in [0, 1], got {self.over_declare!r}")


@dataclass(frozen=True)
class ParticipantPool:
    """profiles: the declared scenario UavProfiles (rep_prior = the declared prior);
    unreliable (N,) bool and delivery_failure (N,): the hidden truth; over_declared (N,) bool."""

    seed: int
    profiles: tuple
    unreliable: np.ndarray
    delivery_failure: np.ndarray
    over_declared: np.ndarray

    @property
    def n_uavs(self) -> int:
        return len(self.profiles)

    @property
    def declared_prior(self) -> np.ndarray:
        return np.array([p.rep_prior for p in self.profiles], dtype=np.float64)

    @property
    def success_probability(self) -> np.ndarray:
        """Nominal true success probability per attempt: 1 - delivery_failure if unreliable,
        else 1 (the unreliable UAVs' action noise and dropouts lower both a little more)."""
        return np.where(self.unreliable, 1.0 - self.delivery_failure, 1.0)


def _config(source) -> ScenarioConfig:
    return source.config if isinstance(source, FixedMap) else source


def draw_pool(source, seed: int, options: PoolOptions = PoolOptions()) -> ParticipantPool:
    """The pool of a campaign of `source` (ScenarioConfig or FixedMap) under `seed`."""
    cfg, seed = _config(source), int(seed)
    n = cfg.n_uavs
    fixed = source.uavs if isinstance(source, FixedMap) else None
    profiles = tuple(fixed) if fixed else _draw_profiles(cfg, seed, POOL_EPISODE, n)
    unreliable = np.zeros(n, dtype=bool)
    unreliable[rng_for(seed, POOL_EPISODE, "unreliable").permutation(n)[:cfg.n_unreliable]] = True
    lo, hi = options.failure or (cfg.unreliable_delivery_failure,) * 2
    failure = np.where(unreliable, rng_for(seed, POOL_EPISODE, "failure").uniform(lo, hi, n), 0.0)
    over = rng_for(seed, POOL_EPISODE, "over_declare").random(n) < options.over_declare
    claim = rng_for(seed, POOL_EPISODE, "declared").uniform(*options.over_declare_range, n)
    profiles = tuple(replace(p, rep_prior=float(claim[i])) if over[i] else p
                     for i, p in enumerate(profiles))
    return ParticipantPool(seed, profiles, unreliable, failure.astype(np.float64), over)


def campaign_id(source, seed: int) -> str:
    """A campaign's name: the scenario and seed it is drawn from (binds its ledger to it)."""
    return hashlib.sha256(repr((_config(source), int(seed))).encode()).hexdigest()[:16]


def campaign_episode(source, pool: ParticipantPool, episode_index: int) -> EpisodeSpec:
    """Episode k of the campaign: the episode's own map, starts, tasks and stressor timings,
    flown by the pool (declared profiles, unreliable flags, failure probabilities)."""
    return sample_episode(source, pool.seed, int(episode_index), pool=pool)


def campaign_options(text: str):
    """The nodes' `campaign` parameter: '' (no campaign) -> None, else a JSON object of
    PoolOptions fields ('{}': the defaults), e.g. '{"failure": [0.2, 0.6], "over_declare": 0.25}'."""
    return PoolOptions(**json_fields("campaign", text, PoolOptions)) if text else None


def options_text(options: PoolOptions) -> str:
    """PoolOptions as the nodes' `campaign` parameter (campaign_options reads it back)."""
    return json.dumps(asdict(options))


class EpisodeSource:
    """Where the world, agent and viz nodes draw episode k from, as the runner does: without a
    campaign sample_episode of the run's scenarios (episode k of scenario k mod their count);
    in a campaign (`campaign` parameter, campaign_options) campaign_episode of the one pool
    drawn from the one scenario. The agents and viz read only its declared profiles."""

    def __init__(self, scenarios, seed: int, campaign: str = ""):
        self.scenarios, self.seed = list(scenarios), int(seed)
        options = campaign_options(campaign)
        if options is not None and len(self.scenarios) != 1:
            raise ValueError(f"campaign: a campaign flies one scenario, got {len(self.scenarios)}")
        self.pool = None if options is None else draw_pool(self.scenarios[0], self.seed, options)

    def episode(self, k: int) -> EpisodeSpec:
        if self.pool is not None:
            return campaign_episode(self.scenarios[0], self.pool, k)
        return sample_episode(self.scenarios[k % len(self.scenarios)], self.seed, k)
