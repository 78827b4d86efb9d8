"""`--campaign K` of the launcher (issue 13): one participant pool flies K episodes.

What the in-process runner's uav_crowd_eval.campaign does, set as node parameters: the world,
the viz and the agents draw every episode from the one pool (their `campaign` parameter, the
pool options; sim_world.core.campaign.EpisodeSource), so the agents register their owners'
declared profiles and only the world applies the hidden truth; the orchestrator gets the
campaign's name (`campaign_id`: one facade over the K episodes, its ledger verified and
resumed) and the campaign rule's dispatch fields and Eq. (3) rate, never the truth.
"""
from __future__ import annotations

import argparse
import json

# the campaign comparison's proposed rule: what `--method proposed` flies in a campaign
from uav_crowd_eval.methods import CAMPAIGN_PROPOSED


def add_campaign_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--campaign", type=int, default=0, metavar="K",
                        help="fly a campaign of K episodes: one pool of participants, the "
                             "orchestrator keeps rep, payments' record and pheromone across them "
                             "(docs/campaigns.md); --method proposed flies " + CAMPAIGN_PROPOSED)
    parser.add_argument("--campaign-failure", type=float, nargs=2, default=None, metavar=("LO", "HI"),
                        help="campaign: an unreliable UAV's delivery-failure probability ~ U(LO, HI) "
                             "(default: the scenario's unreliable_delivery_failure)")
    parser.add_argument("--campaign-over-declare", type=float, default=0.0, metavar="Q",
                        help="campaign: share of owners declaring a prior in [0.9, 1] whatever their UAV")


def campaign_method(args: argparse.Namespace) -> str:
    """The method a launch flies: in a campaign, `proposed` is the campaign's proposed rule."""
    return CAMPAIGN_PROPOSED if args.campaign and args.method == "proposed" else args.method


def pool_options(args: argparse.Namespace):
    """The campaign's PoolOptions (ValueError naming the option)."""
    from sim_world.core.campaign import PoolOptions

    try:
        return PoolOptions(failure=None if args.campaign_failure is None else tuple(args.campaign_failure),
                           over_declare=args.campaign_over_declare)
    except ValueError as err:
        field, _, why = str(err).partition(": ")
        raise ValueError(f"--campaign-{field.replace('_', '-')}: {why}") from None


def campaign_parameters(args: argparse.Namespace, method) -> dict:
    """Per node group ("episode": world, viz, agents; "orchestrator") the parameters of a
    campaign launch ({} each without --campaign); SystemExit (one line) on a bad option."""
    if args is None or not args.campaign:
        return {"episode": {}, "orchestrator": {}}
    if args.campaign < 0:
        raise SystemExit(f"--campaign {args.campaign}: must be >= 1 episodes")
    if args.episodes not in (1, args.campaign):   # 1: the default
        raise SystemExit(f"--episodes {args.episodes}: a campaign flies its --campaign {args.campaign} "
                         "episodes (drop --episodes)")
    if args.uavs < 1:
        raise SystemExit(f"--uavs {args.uavs}: a campaign needs at least one UAV")
    if method.oracle:
        raise SystemExit(f"--method {method.name}: the oracle reads the hidden truth; the "
                         "orchestrator node never does (in-process only)")
    from sim_world.core.campaign import campaign_id, options_text
    from sim_world.core.scenario_io import resolve_scenarios

    try:
        options = pool_options(args)
        sources = resolve_scenarios(args.scenario or None, n_uavs=args.uavs)
    except (OSError, ValueError, KeyError) as err:
        raise SystemExit(" ".join(str(err).split())) from None
    if len(sources) != 1:
        raise SystemExit(f"--scenario {args.scenario}: a campaign flies one scenario, got {len(sources)}")
    return {"episode": {"campaign": options_text(options)},
            "orchestrator": {"campaign_id": campaign_id(sources[0], args.seed),
                             "dispatch": json.dumps(dict(method.dispatch)) if method.dispatch else "",
                             "eta": float(method.eta or 0.0), "eta_n0": float(method.eta_n0)}}
