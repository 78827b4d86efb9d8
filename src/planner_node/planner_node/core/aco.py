"""Ant colony optimisation over the grid: transitions Eq. (8), pheromone Eq. (9).

Pheromone tau and desirability eta live on edges (u, a): the move a out of cell u.
All ants of an iteration step together (numpy), each with its own tabu set so that
a walk never revisits a cell.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .cost import CostGrid


@dataclass
class ACOParams:
    n_ants: int = 24
    max_iters: int = 40
    patience: int = 8  # stop after this many iterations without improvement
    alpha: float = 1.0  # pheromone exponent alpha_aco
    beta: float = 3.0  # desirability exponent beta_aco
    rho: float = 0.2  # evaporation rate, in (0, 1)
    elite_k: int = 4  # elite paths depositing per iteration (plus the best so far)
    tau0: float = 1.0
    tau_min: float = 0.05  # clamp so no edge is ever ruled out (keeps exploring)
    tau_max: float = 20.0


@dataclass
class ACOResult:
    path: list[int] | None
    cost: float
    iterations: int
    elites: list[tuple[float, list[int]]]  # (J, path), best first
    tau: np.ndarray


def desirability(cg: CostGrid, goal: int) -> np.ndarray:
    """eta_uv of Eq. (8): inverse of the step's excess over the distance-to-goal
    bound, 1 / (c(u,v) + h(v) - h(u) + c_min); 0 on forbidden edges."""
    h = cg.lower_bound(cg.cell(goal))
    hv = h[np.maximum(cg.nbr, 0)]
    c_min = min(cg.min_step_costs())
    excess = cg.step + hv - h[:, None]
    eta = np.where(cg.nbr >= 0, 1.0 / (np.maximum(excess, 0.0) + c_min), 0.0)
    return eta


def edge_weights(tau, eta, alpha: float, beta: float) -> np.ndarray:
    """Numerator of Eq. (8): tau_uv^alpha * eta_uv^beta (same shape as tau, eta)."""
    t = tau if alpha == 1 else np.power(tau, alpha)
    return t * (eta if beta == 1 else np.power(eta, beta))


def transition_probabilities(tau_u, eta_u, allowed, alpha: float, beta: float) -> np.ndarray:
    """Eq. (8): p_uv = tau_uv^alpha * eta_uv^beta / sum_{w in N(u)} tau_uw^alpha * eta_uw^beta.

    Works on rows (..., A); allowed masks N(u). A row with no allowed move is all 0."""
    w = np.where(allowed, edge_weights(tau_u, eta_u, alpha, beta), 0.0)
    s = w.sum(axis=-1, keepdims=True)
    return np.divide(w, s, out=np.zeros_like(w), where=s > 0)


def sample_moves(w: np.ndarray, rng: np.random.Generator):
    """One move per row, drawn with probability w / w.sum() (i.e. Eq. (8) when w holds
    its numerators over N(u)); also returns which rows had any move at all."""
    cum = np.cumsum(w, axis=1)
    total = cum[:, -1]
    r = rng.random(len(w)) * total
    a = np.minimum((cum <= r[:, None]).sum(axis=1), w.shape[1] - 1)
    return a, total > 0


def pheromone_update(tau: np.ndarray, elite_edges, elite_costs, rho: float, Q: float) -> np.ndarray:
    """Eq. (9): tau <- (1 - rho) * tau + sum_k Delta tau^(k), Delta = Q / J(pi_k) on the
    edges (u, a) of elite path k. Returns a new array."""
    new = (1.0 - rho) * tau
    for (us, acts), J in zip(elite_edges, elite_costs):
        np.add.at(new, (np.asarray(us, dtype=np.int64), np.asarray(acts, dtype=np.int64)), Q / J)
    return new


def path_edges(cg: CostGrid, path: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """(u indices, move indices) of a flat path's steps."""
    p = np.asarray(path, dtype=np.int64)
    g = cg.size
    u, v = p[:-1], p[1:]
    d = np.stack([v // g - u // g, v % g - u % g], axis=1)
    acts = np.array([cg.move_index[(int(a), int(b))] for a, b in d], dtype=np.int64)
    return u, acts


def ant_walks(cg, start, goal, w_table, n_ants, rng, max_steps):
    """All ants walk together from start; ant at u picks move a with probability
    w_table[u, a] / sum over unvisited neighbours (Eq. (8) for w_table = edge_weights).
    Returns [(J, path)] of the ants that reached goal within max_steps."""
    n_cells = cg.size * cg.size
    visited = np.zeros((n_ants, n_cells + 1), dtype=bool)
    visited[:, n_cells] = True  # the column nbr == -1 points at: never allowed
    visited[:, start] = True
    hist = np.full((max_steps + 1, n_ants), -1, dtype=np.int64)
    hist[0] = start
    length = np.zeros(n_ants, dtype=np.int64)
    active = np.arange(n_ants)
    pos = np.full(n_ants, start, dtype=np.int64)
    for t in range(max_steps):
        cand = cg.nbr[pos]
        w = w_table[pos] * ~visited[active[:, None], cand]
        a, alive = sample_moves(w, rng)
        nxt = cand[np.arange(len(active)), a]
        if not alive.all():
            active, nxt = active[alive], nxt[alive]
        visited[active, nxt] = True
        hist[t + 1, active] = nxt
        arrived = nxt == goal
        if arrived.any():
            length[active[arrived]] = t + 1
            active, nxt = active[~arrived], nxt[~arrived]
        if len(active) == 0:
            break
        pos = nxt
    out = []
    for i in np.flatnonzero(length):
        p = hist[: length[i] + 1, i].tolist()
        out.append((cg.path_cost_flat(p), p))
    return out


def walk_limit(cg: CostGrid, start: int, goal: int) -> int:
    """Longest walk allowed: ants that wander far beyond the straight distance are dropped."""
    g = cg.size
    d = max(abs(start // g - goal // g), abs(start % g - goal % g))
    return min(2 * d + g // 2, g * g)


def top_distinct(cands, k):
    """The k cheapest distinct paths of [(J, path)], cheapest first."""
    out, seen = [], set()
    for J, p in sorted(cands, key=lambda c: c[0]):
        key = tuple(p)
        if key not in seen:
            seen.add(key)
            out.append((J, p))
            if len(out) == k:
                break
    return out


def aco(cg: CostGrid, start: int, goal: int, rng: np.random.Generator,
        params: ACOParams | None = None, seed_elites=None, deadline: float | None = None) -> ACOResult:
    """Ant colony search (Algorithm 2, steps 6-8). seed_elites [(J, path)] (e.g. the GA's
    elite paths) deposit pheromone via Eq. (9) before the first ants walk."""
    P = params or ACOParams()
    eta = desirability(cg, goal)
    tau = np.full(cg.nbr.shape, P.tau0)
    Q = float(cg.lower_bound(cg.cell(goal))[start])  # Q / J ~ 1 for a near-optimal route
    best: list[tuple[float, list[int]]] = []

    def deposit(tau, elites):
        edges = [path_edges(cg, p) for _, p in elites]
        new = pheromone_update(tau, edges, [J for J, _ in elites], P.rho, Q)
        return np.clip(new, P.tau_min, P.tau_max)

    if seed_elites:
        best = top_distinct(seed_elites, P.elite_k)
        tau = deposit(tau, best)
    max_steps = walk_limit(cg, start, goal)
    iters, stale = 0, 0
    while iters < P.max_iters and stale < P.patience:
        if deadline is not None and time.perf_counter() > deadline:
            break
        ants = ant_walks(cg, start, goal, edge_weights(tau, eta, P.alpha, P.beta), P.n_ants, rng, max_steps)
        iters += 1
        prev = best[0][0] if best else np.inf
        best = top_distinct(best + ants, P.elite_k)
        stale = stale + 1 if not best or best[0][0] >= prev - 1e-12 else 0
        if best:
            tau = deposit(tau, best)
    return ACOResult(best[0][1] if best else None, best[0][0] if best else np.inf, iters, best, tau)
