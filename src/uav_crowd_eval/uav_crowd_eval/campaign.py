"""Campaigns (issue 13): one participant pool flies K episodes; the orchestrator remembers it.

A campaign of (scenario, seed) draws its pool once (sim_world.core.campaign.draw_pool) and
plays episodes k = 0..K-1 (campaign_episode: new map, starts and tasks each episode) on ONE
orchestrator facade (lockstep.open_campaign; next_episode between episodes), so rep_i (Eq. 3),
the pheromone trail (Eq. 14 variant) and the registry carry over; each UAV registers again per
episode and keeps its learned rep. The orchestrator never reads the pool's truth, except the
`oracle` reference rule, which is handed it on purpose (MethodConfig.oracle).
Several campaigns (seeds) are played episode by episode in one BatchWorld: episode k of every
seed is one batch, since a campaign's episodes are sequential.
"""
from __future__ import annotations

import dataclasses
import pathlib
from dataclasses import dataclass, field

import numpy as np

from edge_orchestrator.core.credentials import CredentialAuthority, make_throwaway_secret
from edge_orchestrator.core.lockstep import open_campaign
from sim_world.core.campaign import (ParticipantPool, PoolOptions, campaign_episode, campaign_id,
                                    draw_pool)
from sim_world.core.config import ScenarioConfig
from uav_crowd_common.names import agent_name

from .causes import first_delivered
from .methods import campaign_method
from .runner import resolve_policy, run_specs


@dataclass
class CampaignResult:
    """episodes: EpisodeResult per episode; rep (K + 1, N): rep_i before episode 0 (the
    declared priors) and after each episode; payments (K, N): R_i per episode (0: unpaid);
    first (K,): first-attempt success per episode (first_attempt)."""

    seed: int
    method: str
    pool: ParticipantPool
    episodes: list = field(default_factory=list)
    rep: np.ndarray = None
    payments: np.ndarray = None
    first: np.ndarray = None    # (K,) first_attempt per episode

    def success(self) -> np.ndarray:
        return np.array([e.metrics.success for e in self.episodes])

    def rep_error(self, k: int) -> float:
        """mean_i |rep_i after episode k - 1 (k episodes played) - true success probability|."""
        return float(np.mean(np.abs(self.rep[k] - self.pool.success_probability)))


def first_attempt(res, n_tasks: int) -> float:
    """Share of an episode's n_tasks tasks delivered by the first UAV sent to them (a task
    never assigned counts as not delivered at the first attempt; causes.first_delivered)."""
    return first_delivered(res) / n_tasks


def _check(scenario, seeds, episodes, first_episode) -> list:
    cfg = scenario if isinstance(scenario, ScenarioConfig) else getattr(scenario, "config", None)
    if cfg is None:
        raise ValueError(f"scenario: must be a ScenarioConfig or FixedMap, got {type(scenario).__name__}")
    if isinstance(episodes, bool) or not isinstance(episodes, (int, np.integer)) or episodes < 1:
        raise ValueError(f"episodes: a campaign needs K >= 1 episodes, got {episodes!r}")
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("seeds: need at least one campaign seed")
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"seeds: must be distinct, got {seeds}")
    if not isinstance(first_episode, (int, np.integer)) or not 0 <= first_episode < 2**31 - 1 - episodes:
        raise ValueError(f"first_episode: must be an int >= 0, got {first_episode!r}")
    return seeds


def facade_config(method, scenario, seed: int, ledger_dir=None):
    """The campaign facade's config: the method's, named by the campaign, its ledger (if
    ledger_dir) at <ledger_dir>/campaign_<seed>.jsonl."""
    cfg = scenario if isinstance(scenario, ScenarioConfig) else scenario.config
    path = None if ledger_dir is None else str(pathlib.Path(ledger_dir) / f"campaign_{int(seed)}.jsonl")
    return dataclasses.replace(campaign_method(method).orchestrator_config(cfg), ledger_path=path,
                               campaign_id=campaign_id(scenario, seed))


def run_campaigns(scenario, seeds, episodes: int, method, policy=None,
                  options: PoolOptions = PoolOptions(), progress=None, ledger_dir=None,
                  first_episode: int = 0) -> list:
    """One campaign of `episodes` episodes per seed under one method: [CampaignResult].
    The scenario's own n_uavs and n_tasks >= 1 are checked by ScenarioConfig itself.
    ledger_dir: each campaign's hash-chained ledger there (facade_config); an existing one
    is verified and resumed (rep from its last entries), a tampered one refused;
    first_episode: the campaign's episodes are first_episode .. first_episode + episodes - 1
    (a resumed campaign goes on where it stopped)."""
    seeds = _check(scenario, seeds, episodes, first_episode)
    m = campaign_method(method)
    policy = resolve_policy(policy if policy is not None else m.policy)
    cfg = scenario if isinstance(scenario, ScenarioConfig) else scenario.config
    pools = [draw_pool(scenario, s, options) for s in seeds]
    ids = [agent_name(i) for i in range(cfg.n_uavs)]
    facades = [open_campaign(facade_config(m, scenario, s, ledger_dir),
                             CredentialAuthority(make_throwaway_secret()),
                             dict(zip(ids, p.success_probability.tolist())) if m.oracle else None)
               for s, p in zip(seeds, pools)]
    out = [CampaignResult(s, m.name, p, [], np.empty((episodes + 1, len(ids))),
                          np.zeros((episodes, len(ids))), np.zeros(episodes))
           for s, p in zip(seeds, pools)]
    for c, f in zip(out, facades):   # declared priors, or where a resumed ledger left off
        c.rep[0] = [f.resumed_rep.get(u, prior) for u, prior in zip(ids, c.pool.declared_prior)]
    for k in range(episodes):
        specs = [campaign_episode(scenario, p, first_episode + k) for p in pools]
        for c, f, res in zip(out, facades, run_specs(specs, m, policy, facades)):
            c.episodes.append(res)
            c.rep[k + 1] = [f.registry.uavs[u].status.rep for u in ids]
            c.payments[k] = [res.payments.get(u, 0.0) for u in ids]
            c.first[k] = first_attempt(res, len(specs[0].tasks))
        if progress is not None:
            progress.update(len(seeds))
    return out


def run_campaign(scenario, seed: int, episodes: int, method, policy=None,
                 options: PoolOptions = PoolOptions(), **kwargs) -> CampaignResult:
    """One campaign (see run_campaigns; kwargs: ledger_dir, first_episode)."""
    return run_campaigns(scenario, [seed], episodes, method, policy, options, **kwargs)[0]
