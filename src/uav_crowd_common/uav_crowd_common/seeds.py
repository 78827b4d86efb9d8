"""The seed registry: which scenario seeds train, which tune, which evaluate.

Every draw is keyed by its scenario seed (seeding.rng_for), so disjoint seed ranges give
disjoint maps, pools and stressors:
  training    0 .. 999_999           train's --seed (the run's own map draws)
  tuning      1_000_000 .. 1_000_099 early stopping, hyper-parameter and design-constant sweeps
  evaluation  1_000_100 .. 1_999_999 every reported figure (make paper, the benchmarks' results)
A design constant is chosen on tuning seeds and reported on evaluation seeds; code that
takes seeds calls require(), which refuses a seed of another role. Pure Python (no rclpy).
"""
from __future__ import annotations

from typing import Iterable

ROLES = {"training": range(0, 1_000_000),
         "tuning": range(1_000_000, 1_000_100),
         "evaluation": range(1_000_100, 2_000_000)}
MAX_TRAIN_SEED = ROLES["training"][-1]

# Tuning seeds.
VALIDATION_SEED = 1_000_001    # training-speed checks and early stopping (VAL_SEED)
NAV_TUNE_SEED = 1_000_003      # the maps lookahead L, stall m and take-off gap/clearance were first chosen on
TRAINER_TUNE_SEED = 1_000_005  # trainer hyper-parameters (benchmarks/trainer_sweep.py), pool sizes
NAV_SWEEP_SEED = 1_000_010     # the navigation constants' committed sweep (policy_quality --sweep): fresh maps
CAMPAIGN_TUNE_SEEDS = tuple(range(1_000_020, 1_000_036))   # campaign_quality --sweep (the gate, eta, ...)

# Evaluation seeds.
PAPER_SEED = 1_000_100         # make paper: PAPER_SEED .. +4; its campaigns +200, operations +300
EVAL_SEED = 1_000_500          # evaluate, policy_quality, team_critic: per-UAV navigation
CAMPAIGN_EVAL_SEEDS = tuple(range(1_000_200, 1_000_216))   # campaign_quality's comparison
OPS_EVAL_SEEDS = tuple(range(1_000_200, 1_000_204))        # campaign_quality's operations section
PLANNER_EVAL_SEED = 1_000_600  # planner_quality's random maps


def role_of(seed: int) -> str | None:
    """The role whose range holds `seed`; None outside every range."""
    return next((role for role, span in ROLES.items() if int(seed) in span), None)


def describe(role: str) -> str:
    span = ROLES[role]
    return f"{role} seeds ({span[0]}..{span[-1]})"


def require(role, seeds: Iterable[int], where: str) -> list:
    """The seeds as ints, each in `role` (a role name or a tuple of them); otherwise
    ValueError, one line naming the first seed outside, its role and the role asked for."""
    wanted = (role,) if isinstance(role, str) else tuple(role)
    unknown = [r for r in wanted if r not in ROLES]
    if unknown:
        raise ValueError(f"{where}: unknown seed role {unknown[0]!r} (roles: {', '.join(ROLES)})")
    out = [int(s) for s in seeds]
    if not out:
        raise ValueError(f"{where}: need at least one seed, got none")
    for s in out:
        has = role_of(s)
        if has not in wanted:
            got = ("no role (outside every range)" if has is None
                   else f"{'an' if has[0] in 'aeiou' else 'a'} {has} seed")
            raise ValueError(f"{where}: seed {s} is {got}; this run takes "
                             + " or ".join(describe(r) for r in wanted))
    return out


def require_or_exit(prog: str, role, seeds: Iterable[int], where: str) -> list:
    """require() for a command line: a refused seed is its one line on stderr and exit 2."""
    try:
        return require(role, seeds, where)
    except ValueError as err:
        from .cli import report
        raise SystemExit(report(prog, err)) from None


def by_role(**used: Iterable[int]) -> dict:
    """{"evaluation": [...], "tuning": [...]} for a benchmark's JSON, from role=seeds pairs,
    each checked against its role; roles with no seeds left out."""
    out = {}
    for role, seeds in used.items():
        seeds = sorted({int(s) for s in seeds})
        if seeds:
            out[role] = require(role, seeds, f"seeds.{role}")
    return out
