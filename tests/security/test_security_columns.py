"""The metrics table's refusal columns (uav_crowd_common.refusal_columns): each episode's rise in
the fleet-wide counters, one column per reason, the paper's columns untouched."""
from __future__ import annotations

import collections

from edge_orchestrator.core.metrics import EpisodeMetrics, format_table
from uav_crowd_common.refusal_columns import SEPARATOR, fleet_totals, per_episode, with_refusals
from uav_crowd_common.security.guard import REASONS


def _metrics(success: float) -> EpisodeMetrics:
    return EpisodeMetrics(success=success, utility=1.0, payment=0.5, gini=0.1, coll_per_step=0.0,
                          reach_steps=40.0, energy_left=0.9, v_task=2.0, c_col=0.0)


class _Board:
    def __init__(self, latest, own, enabled=True):
        guard = type("G", (), {"counts": collections.Counter(own)})
        node = type("N", (), {"get_name": staticmethod(lambda: "world")})
        self.latest = latest
        self.secure = type("S", (), {"enabled": enabled, "guard": guard, "node": node})


def test_the_totals_sum_every_node_and_the_world_once():
    board = _Board({"world": {"unsigned": 99}, "uav_0": {"unsigned": 2, "replayed": 1}}, {"unsigned": 3})
    assert fleet_totals(board) == {"unsigned": 5, "replayed": 1}   # the world's own live counts, not its last message
    assert fleet_totals(_Board({}, {}, enabled=False)) is None


def test_each_episode_gets_its_rise_in_one_column_per_reason():
    snaps = [collections.Counter(unsigned=4), collections.Counter(unsigned=4, out_of_range=2),
             collections.Counter(unsigned=10, out_of_range=2)]
    rows = per_episode(snaps)
    assert [r["unsigned"] for r in rows] == [4, 0, 6] and [r["out_of_range"] for r in rows] == [0, 2, 0]
    table = format_table([_metrics(s) for s in (1.0, 0.5, 0.0)])
    out = with_refusals(table, rows).split("\n")
    assert [line.split(SEPARATOR)[0] for line in out] == table.split("\n")   # the paper's columns as they were
    assert out[0].split(SEPARATOR)[1].split() == list(REASONS)
    assert out[3].split(SEPARATOR)[1].split()[REASONS.index("unsigned")] == "6"
    assert out[-1].startswith("mean") and out[-1].split(SEPARATOR)[1].split()[0] == "3.3"


def test_without_counters_the_table_is_unchanged():
    table = format_table([_metrics(1.0)])
    assert per_episode([None]) == [] and with_refusals(table, []) == table
