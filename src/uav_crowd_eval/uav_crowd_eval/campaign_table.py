"""`make paper`'s campaign table and figure (issue 13): every campaign dispatch rule on the
same campaigns (common random numbers) at r in {0, 0.2, 0.4}.

Per (rule, r): first-attempt success, success, utility and payment Gini, means over the
second half of each campaign (episodes K/2..K-1, once rep has had time to learn), the pools
drawn as in benchmarks/campaign_quality.py (failure ~ U(0.2, 0.6), 25% over-declaring
owners). Writes campaign.md, campaign.csv and fig13_campaign.png into the result folder.
"""
from __future__ import annotations

import csv
import pathlib

import numpy as np

from sim_world.core.campaign import PoolOptions

from .campaign import run_campaigns
from .experiments import nominal_levels, with_stress
from .methods import CAMPAIGN_METHODS, CAMPAIGN_RULES

CAMPAIGN_R = (0.0, 0.2, 0.4)
POOL = PoolOptions(failure=(0.2, 0.6), over_declare=0.25)
COLUMNS = ("rule", "r", "first_attempt", "success", "utility", "gini")


def second_half_means(cs) -> dict:
    """The table's four figures over the second halves of campaigns `cs`."""
    half = len(cs[0].episodes) // 2
    eps = [e for c in cs for e in c.episodes[half:]]
    return {"first_attempt": float(np.mean([c.first[half:] for c in cs])),
            "success": float(np.mean([e.metrics.success for e in eps])),
            "utility": float(np.mean([e.metrics.utility for e in eps])),
            "gini": float(np.mean([e.metrics.gini or 0.0 for e in eps]))}


def campaign_rows(scenario, seeds, episodes: int, policies=None, progress=None) -> list:
    """[{rule, r, first_attempt, success, utility, gini}] for every rule and r."""
    rows, (_, p_drop) = [], nominal_levels(scenario)
    for r in CAMPAIGN_R:
        stressed = with_stress(scenario, r, p_drop)
        for rule in CAMPAIGN_RULES:
            policy = (policies or {}).get(CAMPAIGN_METHODS[rule].policy)
            cs = run_campaigns(stressed, seeds, episodes, rule, policy, POOL, progress)
            rows.append({"rule": rule, "r": r, **second_half_means(cs)})
    return rows


def campaign_markdown(rows: list, seeds, episodes: int) -> str:
    head = (f"# Campaigns: dispatch rules on the same campaigns ({len(seeds)} x {episodes} episodes, "
            "second halves)\n\n| rule | r | first-attempt | success | utility | Gini |\n"
            "|---|---|---|---|---|---|\n")
    return head + "".join(f"| {x['rule']} | {x['r']} | {x['first_attempt']:.3f} | {x['success']:.3f} | "
                          f"{x['utility']:.2f} | {x['gini']:.3f} |\n" for x in rows)


def write_campaign(out: pathlib.Path, rows: list, seeds, episodes: int) -> None:
    """campaign.md, campaign.csv and fig13_campaign.png into `out`."""
    from .figures import campaign_rules_figure
    (out / "campaign.md").write_text(campaign_markdown(rows, seeds, episodes))
    with open(out / "campaign.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(COLUMNS), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    campaign_rules_figure(rows, CAMPAIGN_R, out / "fig13_campaign.png")
