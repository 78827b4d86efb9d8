"""The metrics table's refusal columns: messages refused during each episode, one column per
reason (uav_crowd_common.security.guard.REASONS), summed over every node.

The world keeps a snapshot of the fleet-wide totals (RefusalBoard: each node's counters as last
published on /security/refusals, and its own) when each episode's metrics arrive; an episode's
column is the rise since the episode before. A node publishes its counters once a second
(secure_node.WATCH_PERIOD_S), so a refusal made in the last second of an episode may land in the
next one, and the last episode's in the per-node table printed below only.
"""
from __future__ import annotations

import collections

from uav_crowd_common.security.guard import REASONS

SEPARATOR = " |"   # between the paper's metric columns and the refusal columns


def fleet_totals(board):
    """Every node's refusals so far, summed by reason (the board's world included); None
    unsecured (nothing is counted)."""
    if not board.secure.enabled:
        return None
    nodes = {**board.latest, board.secure.node.get_name(): board.secure.guard.counts}   # its own: live
    totals = collections.Counter()
    for counts in nodes.values():
        totals.update(counts)
    return totals


def per_episode(snapshots) -> list:
    """Each episode's refusals by reason, from the totals taken at each episode's end ([]
    when not counted)."""
    if any(now is None for now in snapshots):
        return []
    rows, before = [], collections.Counter()
    for now in snapshots:
        rows.append({r: max(0, now.get(r, 0) - before.get(r, 0)) for r in REASONS})
        before = now
    return rows


def with_refusals(table: str, rows) -> str:
    """The metrics table (edge_orchestrator.core.metrics.format_table: header, one line per
    episode, mean) with one column per reason appended; unchanged without rows."""
    lines = table.split("\n")
    if not rows or len(lines) != len(rows) + 2:
        return table
    w = max(map(len, REASONS)) + 1
    out = [lines[0] + SEPARATOR + "".join(f"{r:>{w}s}" for r in REASONS)]
    out += [line + SEPARATOR + "".join(f"{row[r]:{w}d}" for r in REASONS) for line, row in zip(lines[1:], rows)]
    out.append(lines[-1] + SEPARATOR + "".join(f"{sum(row[r] for row in rows) / len(rows):{w}.1f}"
                                               for r in REASONS))
    return "\n".join(out)
