"""Tables 6-8 as campaigns: one orchestrator per seed across its K episodes, where rep can act.

The paper's Tables 6-8 start a fresh orchestrator every episode (experiments.py), so rep_i
never gets past the owners' priors. Here each (method, stress level) flies one campaign per
seed (campaign.run_campaigns: one participant pool, one facade keeping rep, the ledger and the
trail), and the rows are the second halves' episodes (k >= K/2, once rep has had outcomes to
learn from). Every method of a level flies the same campaigns: the same pools, maps, tasks and
stress draws per (seed, episode), so the tables pair on that unit.

The proposed method here is its campaign configuration (methods.CAMPAIGN_PROPOSED: Eqs. 11-14
with rep, the gate, probation and the region trail); the centralized baselines are those of
the per-episode tables (nearest feasible UAV, no rep); greedy_direction flies each dispatch's
routes beside them.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

from .campaign import run_campaigns
from .campaign_table import POOL
from .experiments import P_DROP_LEVELS, R_LEVELS, Cell, episode_row, nominal_levels, scenario_config, with_stress
from .methods import CAMPAIGN_METHODS, CAMPAIGN_PROPOSED, METHODS

# row method name -> the MethodConfig its campaigns fly
CAMPAIGN_TABLE_METHODS = {
    "centralized_ppo": METHODS["centralized_ppo"],
    "centralized_dqn": METHODS["centralized_dqn"],
    "centralized_greedy": METHODS["centralized_greedy"],
    "proposed": replace(CAMPAIGN_METHODS[CAMPAIGN_PROPOSED], name="proposed",
                        label="Proposed (campaign: rep gate, probation, region trail)"),
    "proposed_greedy": replace(CAMPAIGN_METHODS[CAMPAIGN_PROPOSED], name="proposed_greedy",
                               label="Proposed (campaign), greedy_direction", policy="greedy_direction"),
}
LABELS = {name: m.label for name, m in CAMPAIGN_TABLE_METHODS.items()}


@dataclass(frozen=True)
class CampaignCell(Cell):
    """A (method, r, p_drop) flown as campaigns: a key of its own beside the per-episode Cell."""


def campaign_cells(scenario) -> list:
    """Every (method, r, p_drop) the campaign tables need: the r sweep (Tables 6 and 8) and
    the p_drop sweep (Table 7), deduplicated in order."""
    r0, p0 = nominal_levels(scenario)
    levels = [(r, p0) for r in R_LEVELS] + [(r0, p) for p in P_DROP_LEVELS]
    out = []
    for r, p in levels:
        for m in CAMPAIGN_TABLE_METHODS:
            cell = CampaignCell(m, r, p)
            if cell not in out:
                out.append(cell)
    return out


def run_campaign_cells(scenario, seeds, episodes: int, policies=None, progress=None) -> dict:
    """{Cell: [per-episode row]} over the second half of each seed's campaign; a row is
    experiments.episode_row's plus `campaign_episode` (k)."""
    if episodes < 2:
        raise ValueError(f"episodes: a campaign table needs K >= 2 (a second half), got {episodes}")
    half = episodes // 2
    rows = {}
    for cell in campaign_cells(scenario):
        method = CAMPAIGN_TABLE_METHODS[cell.method]
        policy = (policies or {}).get(method.policy)
        stressed = with_stress(scenario, cell.r, cell.p_drop)
        out = []
        for c in run_campaigns(stressed, seeds, episodes, method, policy, POOL, progress):
            for k in range(half, episodes):
                res = c.episodes[k]
                out.append({**episode_row(res, cell, scenario_config(stressed), method), "campaign_episode": k})
        rows[cell] = out
    return rows


def campaign_episode_count(scenario, seeds, episodes: int) -> int:
    """Episodes run_campaign_cells plays (for a progress bar)."""
    return len(campaign_cells(scenario)) * len(seeds) * episodes
