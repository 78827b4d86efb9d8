"""The action sets A4 and A8 of Section 5.2: the one source of truth for moves.

Cells are (x, y) integers with 0 <= x, y < G; every grid array is indexed [x, y].
Action indices are stable: A8 extends A4, so index k means the same move in both.
"""
from __future__ import annotations

import math

import numpy as np

# index: name, (dx, dy). North is +y.
MOVE_NAMES = ("N", "E", "S", "W", "NE", "SE", "SW", "NW")
MOVES = np.array(
    [(0, 1), (1, 0), (0, -1), (-1, 0), (1, 1), (1, -1), (-1, -1), (-1, 1)],
    dtype=np.int64,
)
DIAGONAL_ENERGY_COST = math.sqrt(2.0)  # a diagonal move drains sqrt(2) straight moves
STRAIGHT_ENERGY_COST = 1.0


def action_count(action_set: int) -> int:
    """Number of actions in A4 or A8."""
    if action_set not in (4, 8):
        raise ValueError(f"action_set must be 4 or 8, got {action_set!r}")
    return action_set


def moves(action_set: int) -> np.ndarray:
    """(action_set, 2) array of (dx, dy) for A4 or A8."""
    return MOVES[: action_count(action_set)]


def energy_costs(action_set: int) -> np.ndarray:
    """Energy units drained by each action of the set, before normalization."""
    n = action_count(action_set)
    cost = np.full(n, STRAIGHT_ENERGY_COST)
    cost[4:] = DIAGONAL_ENERGY_COST
    return cost
