"""Task allocation, Algorithm 3: feasibility (13), attractiveness (11), sampling (12),
task pheromone (14); plus the centralized nearest-feasible baseline.

All functions work on (N, m) numpy arrays: row i is UAV U_i, column j is task T_j.

Heuristic eta_ij (the paper says "inverse distance and energy feasibility"):
    d_ij      = travel distance from the UAV's cell to the task goal in moves (octile
                for A8: max + (sqrt2-1) min, matching the sqrt 2 diagonal energy; Manhattan for A4)
    e_need_ij = d_ij / energy_capacity_i          (normalized energy the trip drains)
    eta_ij    = 1 / (1 + d_ij)  *  clip(1 - e_need_ij / (b_i - b_min), 0, 1)
The second factor is the share of the UAV's usable energy (above the reserve b_min)
left on arrival: 0 when it cannot reach the goal without dipping below b_min, so such
pairs get probability zero like the infeasible ones of Eq. (13). In operations mode
(energy.py, issue 29) e_need_ij is the whole trip's bound instead, to the goal and on to the
nearest recharge point, and Eq. (13)'s energy term is b_i - e_need_ij >= b_min.

Conflict-free rounds: at most one task per UAV and one UAV per task per round.
Eq. (12) is the conditional of the joint draw: the round repeatedly draws one (UAV, task)
pair among the remaining ones with probability A_ij / sum over remaining (k, l) of A_kl,
then drops UAV i's row and task j's column. So P(i, j) = P(i) * Pr(T_j | U_i) with P(i)
proportional to UAV i's row sum: the task a sent UAV draws follows Eq. (12) exactly, and
rep_i^gamma, which cancels inside Eq. (12), decides how likely UAV i is to be sent (a
uniform UAV order would make reliability irrelevant except through the threshold).
Done as an exponential (Gumbel) race over pairs (see `sample_pairs`). Pairs with
A_ij = 0 are never drawn.

Reliability gating: on -> UAVs with rep_i < rep_threshold are excluded and A uses
rep_i^gamma; off -> gamma = 0 and no threshold (the ablation). A gate that judges a UAV
by its declared prior alone shuts a reliable UAV whose owner under-declared out for good
(it never flies, so its rep never moves): with gate_after = n the gate applies only to UAVs
with at least n settled outcomes (`judged`); untried ones compete through rep_i^gamma.
Who is tried (trial_after) and probation for gated UAVs (gate_fallback, probation_wait,
probation_pick): gate.py.

Pheromone (14): as written, tau_j lives on task T_j. A task is dispatched once (once more
after a failure or dropout) and each episode brings new tasks at tau0, so tau_j is read at
most twice and cannot steer dispatch. `pheromone="region"` is the faithful variant for
campaigns: the same update on a trail per map region, kept across episodes; "uav_region"
keeps it per (UAV, region) edge, tau_ij, ACO's usual form (trail.py).

Rule "auction" (auction.py): the UAVs Eq. (13) and the gate let through bid their travel
distance for the tasks whose bidding window (bid_window ticks since they opened) has closed;
the lowest d_ij / rep_i^gamma wins, tasks in decreasing urgency.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .auction import NO_TASK, auction_assign
from .gate import gate, trial_rep

RULES = ("aco", "random", "nearest", "auction")
PICKS = ("best", "fewest")
PHEROMONES = ("task", "region", "uav_region")
_SQRT2_M1 = math.sqrt(2.0) - 1.0


@dataclass(frozen=True)
class DispatchParams:
    alpha: float = 1.0        # pheromone exponent in (11)
    beta: float = 1.0         # heuristic exponent in (11)
    gamma: float = 2.0        # reliability exponent in (11) (gating on)
    delta: float = 1.0        # urgency exponent in (11)
    b_min: float = 0.15       # battery reserve of (13), normalized
    gating: bool = True       # reliability gating on/off
    rep_threshold: float = 0.3  # gating: rep below this is excluded
    gate_after: int = 0       # the gate judges a UAV once it has this many settled outcomes
    #                           (0: from registration, as the paper); see the module doc
    gate_fallback: bool = False   # a task no ungated UAV can take this round may go to a
    #                               gated one (probation; probation_pick says which)
    probation_wait: int = 0   # ticks such a task waits for an ungated UAV first (the fallback)
    probation_pick: str = "best"  # who probation sends: "best" (rep^gamma of Eq. 11 among the
    #                               gated) or "fewest" (the gated UAVs with the fewest outcomes)
    trial_after: int = 0      # a UAV with fewer settled outcomes enters Eq. (11) as if
    #                           rep_i = 1, so each participant is tried (0: off); module doc
    rho_t: float = 0.1        # task pheromone decay in (14)
    kappa_s: float = 1.0      # (14) deposit on success
    kappa_f: float = 0.1      # (14) deposit on failure/collision/dropout (< kappa_s)
    tau0: float = 1.0         # initial task pheromone
    tau_min: float = 1e-3     # floor: keep tau_j > 0 so a task never becomes unreachable
    tau_max: float = 10.0     # cap: keep one task from dominating
    action_set: int = 8       # 4 or 8: distance metric of eta
    rule: str = "aco"         # "aco": Eqs. (11)-(12); "random": uniform over feasible pairs;
    #                           "nearest": the nearest-feasible baseline (campaign comparisons);
    #                           "auction": sealed bids, lowest cost / rep^gamma wins (auction.py)
    bid_window: int = 1       # "auction": ticks a task's bids are taken before it is awarded
    pheromone: str = "task"   # "task": tau_j of Eq. (14) as written; "region" / "uav_region":
    #                           a trail per map region / per (UAV, region) edge (trail.py)
    region_cells: int = 4     # side of a pheromone region in cells (the trails only)

    def __post_init__(self):
        for name in ("alpha", "beta", "gamma", "delta", "kappa_s", "kappa_f"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {v!r}")
        if not 0.0 <= self.b_min < 1.0:
            raise ValueError(f"b_min must be in [0, 1), got {self.b_min!r}")
        if not 0.0 <= self.rep_threshold <= 1.0:
            raise ValueError(f"rep_threshold must be in [0, 1], got {self.rep_threshold!r}")
        if not (isinstance(self.gate_after, int) and self.gate_after >= 0):
            raise ValueError(f"gate_after must be an int >= 0, got {self.gate_after!r}")
        if not (isinstance(self.bid_window, int) and self.bid_window >= 0):
            raise ValueError(f"bid_window must be an int >= 0, got {self.bid_window!r}")
        if not (isinstance(self.probation_wait, int) and self.probation_wait >= 0):
            raise ValueError(f"probation_wait must be an int >= 0, got {self.probation_wait!r}")
        if self.probation_pick not in PICKS:
            raise ValueError(f"probation_pick must be one of {PICKS}, got {self.probation_pick!r}")
        if not (isinstance(self.trial_after, int) and self.trial_after >= 0):
            raise ValueError(f"trial_after must be an int >= 0, got {self.trial_after!r}")
        if not 0.0 < self.rho_t <= 1.0:
            raise ValueError(f"rho_t must be in (0, 1], got {self.rho_t!r}")
        if not 0.0 < self.tau_min <= self.tau0 <= self.tau_max:
            raise ValueError("need 0 < tau_min <= tau0 <= tau_max")
        if self.action_set not in (4, 8):
            raise ValueError(f"action_set must be 4 or 8, got {self.action_set!r}")
        if self.rule not in RULES:
            raise ValueError(f"rule must be one of {RULES}, got {self.rule!r}")
        if self.pheromone not in PHEROMONES:
            raise ValueError(f"pheromone must be one of {PHEROMONES}, got {self.pheromone!r}")
        if not (isinstance(self.region_cells, int) and self.region_cells >= 1):
            raise ValueError(f"region_cells must be an int >= 1, got {self.region_cells!r}")


def travel_distance(uav_cells: np.ndarray, task_cells: np.ndarray, action_set: int = 8) -> np.ndarray:
    """(N, m) move-distance d_ij from UAV cells (N, 2) to task goals (m, 2)."""
    u, t = np.asarray(uav_cells), np.asarray(task_cells)
    dx = np.abs(u[:, 0, None] - t[None, :, 0])
    dy = np.abs(u[:, 1, None] - t[None, :, 1])
    if action_set == 4:
        return (dx + dy).astype(np.float64)
    return np.maximum(dx, dy) + _SQRT2_M1 * np.minimum(dx, dy)


def feasibility_mask(battery: np.ndarray, payload_capacity: np.ndarray, payload_req: np.ndarray,
                     zone_safe: np.ndarray, b_min: float, need: np.ndarray | None = None) -> np.ndarray:
    """Eq. (13): 1[b_i - need_ij >= b_min] * 1[payload_i >= req_j] * 1[zone-safe], shape (N, m).

    zone_safe may be (m,) (per task goal) or (N, m) (per pair). need: (N, m) normalised energy
    of the whole trip (energy.EnergyRule.dispatch_need: to the goal, then to recharge; issue
    29), None: 0 (the energy term as the paper writes it, b_i >= b_min)."""
    ok_b = (battery >= b_min)[:, None] if need is None else battery[:, None] - need >= b_min
    ok_p = payload_capacity[:, None] >= payload_req[None, :]
    zs = np.asarray(zone_safe, dtype=bool)
    return ok_b & ok_p & (zs[None, :] if zs.ndim == 1 else zs)


def heuristic_eta(dist: np.ndarray, battery: np.ndarray, energy_capacity: np.ndarray,
                  b_min: float, need: np.ndarray | None = None) -> np.ndarray:
    """Heuristic eta_ij of Eq. (11): inverse distance times energy feasibility (see module doc;
    need: as feasibility_mask's, in place of e_need = d_ij / E_i)."""
    usable = (battery - b_min)[:, None]
    e_need = dist / energy_capacity[:, None] if need is None else need
    with np.errstate(divide="ignore", invalid="ignore"):
        energy_ok = np.where(usable > 0, 1.0 - e_need / usable, 0.0)
    return np.clip(energy_ok, 0.0, 1.0) / (1.0 + dist)


def attractiveness(tau: np.ndarray, eta: np.ndarray, rep: np.ndarray, urgency: np.ndarray,
                   feasible: np.ndarray, params: DispatchParams,
                   judged: np.ndarray | None = None, waited: np.ndarray | None = None,
                   outcomes: np.ndarray | None = None) -> np.ndarray:
    """Eq. (11): A_ij = tau_j^alpha * eta_ij^beta * rep_i^gamma * u_j^delta (0 where infeasible).

    tau is (m,) (tau_j) or (N, m) (a trail per (UAV, region) edge, tau_ij).
    Gating off uses gamma = 0 and no rep threshold. waited: (m,) ticks each task has been
    open (the probation fallback; None: as if every task had waited long enough);
    outcomes: (N,) settled outcomes per UAV (trial_after, probation_pick "fewest"; None: both off)."""
    gamma = params.gamma if params.gating else 0.0
    rep = trial_rep(rep, params, outcomes)
    col = np.asarray(tau) ** params.alpha * urgency ** params.delta
    a = np.where(feasible, (eta ** params.beta) * (rep ** gamma)[:, None]
                 * (col if col.ndim == 2 else col[None, :]), 0.0)
    return gate(a, rep, params, judged, waited, outcomes) if params.gating else a


def selection_probabilities(a: np.ndarray) -> np.ndarray:
    """Eq. (12): Pr(T_j | U_i) = A_ij / sum_k A_ik; rows with no feasible task are all 0."""
    s = a.sum(axis=1, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(s > 0, a / s, 0.0)


def sample_pairs(a: np.ndarray, rng: np.random.Generator) -> list[tuple[int, int]]:
    """Eq. (12) as the conditional of a joint draw: (UAV, task) pairs in draw order.

    Each step draws a remaining pair (i, j) with probability A_ij / sum_{(k,l) remaining} A_kl,
    then removes row i and column j; it stops when no remaining pair has A > 0 (at most
    min(N, m) steps). Implementation: an exponential race (equivalently Gumbel-top-k with
    keys log A_ij + G_ij, G = -log E): keys E_ij / A_ij, E_ij ~ Exp(1) drawn once from `rng`
    as one (N, m) array, so a seed fixes the round; pairs are taken greedily by smallest key,
    skipping used rows and columns. That equals the sequential draw: key_ij ~ Exp(rate A_ij),
    and given the history up to the last pick's key t, every pair still available has only
    been seen to exceed t, so by memorylessness its residual is a fresh Exp(A_kl), independent
    of the rest, and the next pick is (k, l) with probability A_kl / sum over available pairs.
    A is scaled by its max first (the draw is scale-free), so E / A overflows only for pairs
    some 1e-308 times less attractive than the best one.
    Vectorised by tracking each row's best available column and recomputing only the rows
    whose best column was just taken."""
    n, m = a.shape
    if n == 0 or m == 0:
        return []
    e = rng.exponential(size=(n, m))
    pos = a > 0
    amax = np.where(pos, a, 0.0).max()
    if not amax > 0:
        return []
    keys = np.where(pos, e / np.where(pos, a / amax, 1.0), np.inf)
    best = keys.argmin(axis=1)
    top = keys[np.arange(n), best]
    best[top == np.inf] = -1      # -1: row used or nothing left for it
    pairs = []
    for _ in range(min(n, m)):
        i = int(top.argmin())
        j = int(best[i])
        if j < 0:
            break
        pairs.append((i, j))
        top[i], best[i] = np.inf, -1   # UAV i is used
        keys[:, j] = np.inf            # task j is taken
        stale = np.flatnonzero(best == j)
        if stale.size:
            sub = keys[stale]
            b = sub.argmin(axis=1)
            t = sub[np.arange(stale.size), b]
            best[stale] = np.where(t < np.inf, b, -1)
            top[stale] = t
    return pairs


def sample_conflict_free(a: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Eq. (12) as the conditional of a joint pair draw, one task per UAV and one UAV per
    task: (N,) task index or NO_TASK.

    P(UAV i is sent to task j first) = A_ij / sum A, so the task a sent UAV gets follows
    Eq. (12) while UAVs with larger row sums (rep_i^gamma) are more likely to be sent
    (see `sample_pairs` and the module doc)."""
    out = np.full(a.shape[0], NO_TASK, dtype=np.int64)
    for i, j in sample_pairs(a, rng):
        out[i] = j
    return out


def centralized_assign(dist: np.ndarray, feasible: np.ndarray, urgency: np.ndarray) -> np.ndarray:
    """Baseline: tasks in decreasing urgency (ties: lower index) each take the nearest free
    feasible UAV (ties: lower index). No reliability, no sampling. (N,) task index or NO_TASK.
    (An auction close in which every UAV bids its distance and rep does not count.)"""
    return auction_assign(dist, feasible, urgency, np.ones(dist.shape[0]), 0.0)


def pair_distance(cell, goal, action_set: int = 8) -> float:
    """Scalar d_ij for one pair, same metric as `travel_distance`."""
    dx, dy = abs(cell[0] - goal[0]), abs(cell[1] - goal[1])
    return float(dx + dy) if action_set == 4 else max(dx, dy) + _SQRT2_M1 * min(dx, dy)


def pheromone_update(tau: float, success: bool, params: DispatchParams) -> float:
    """Eq. (14): tau_j <- (1 - rho_t) tau_j + (kappa_s if success else kappa_f), clipped."""
    new = (1.0 - params.rho_t) * tau + (params.kappa_s if success else params.kappa_f)
    return float(min(max(new, params.tau_min), params.tau_max))


def dispatch_decision(uav_cells: np.ndarray, battery: np.ndarray, payload_capacity: np.ndarray,
                      energy_capacity: np.ndarray, rep: np.ndarray, task_cells: np.ndarray,
                      payload_req: np.ndarray, urgency: np.ndarray, tau: np.ndarray,
                      zone_safe: np.ndarray, params: DispatchParams, rng: np.random.Generator,
                      mode: str = "crowd", allowed: np.ndarray | None = None,
                      judged: np.ndarray | None = None, waited: np.ndarray | None = None,
                      outcomes: np.ndarray | None = None, need: np.ndarray | None = None) -> np.ndarray:
    """One round of Algorithm 3 (mode "crowd") or the baseline (mode "centralized").

    `allowed` is an optional (N, m) mask of pairs permitted (e.g. a UAV that dropped a task);
    `judged` an optional (N,) mask of the UAVs the gate applies to (gate_after); `waited`
    (m,) the ticks each task has been open (probation_wait); `outcomes` (N,) each UAV's
    settled outcomes (trial_after, probation_pick "fewest"; None: both off); `need` (N, m)
    the whole trip's energy (feasibility_mask; None: the goal's distance alone).
    Returns (N,) task column per UAV, NO_TASK for none."""
    dist = travel_distance(uav_cells, task_cells, params.action_set)
    feasible = feasibility_mask(battery, payload_capacity, payload_req, zone_safe, params.b_min, need)
    if allowed is not None:
        feasible &= allowed
    eta = heuristic_eta(dist, battery, energy_capacity, params.b_min, need)
    if mode not in ("crowd", "centralized"):
        raise ValueError(f"mode must be 'crowd' or 'centralized', got {mode!r}")
    if mode == "centralized" or params.rule == "nearest":
        return centralized_assign(dist, feasible & (eta > 0), urgency)
    if params.rule == "random":   # every reachable feasible pair alike: the no-skill reference
        return sample_conflict_free((feasible & (eta > 0)).astype(np.float64), rng)
    a = attractiveness(tau, eta, rep, urgency, feasible, params, judged, waited, outcomes)
    if params.rule == "auction":   # who may bid: Eq. (13) and the gate (with its probation)
        closed = None if waited is None else np.asarray(waited) >= params.bid_window
        bidders = (a > 0) if closed is None else (a > 0) & closed[None, :]
        return auction_assign(dist, bidders, urgency, rep, params.gamma if params.gating else 0.0)
    return sample_conflict_free(a, rng)
