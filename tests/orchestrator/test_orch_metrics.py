"""The single metrics module: definitions of Table 3 on hand-made counts."""
import math

import pytest

from edge_orchestrator.core import metrics as mt


def test_crowd_episode_metrics():
    m = mt.compute_episode_metrics(
        delivery_steps=[10, None, 30, 250], task_values=[1.0, 1.0, 2.0, 1.0],
        collision_events=3, uav_steps=300, energy_left=[0.5, 0.7], payments=[1.0, 3.0],
        t_max=200, lambda_col=1.0, lambda_pay=0.5, eps=0.0)
    assert m.success == pytest.approx(0.75)
    assert m.reach_steps == pytest.approx((10 + 200 + 30 + 200) / 4)
    assert m.coll_per_step == pytest.approx(0.01)
    assert m.c_col == 3.0 and m.v_task == pytest.approx(4.0)
    assert m.payment == 4.0 and m.gini == pytest.approx(0.25)
    assert m.utility == pytest.approx(4.0 - 3.0 - 2.0)
    assert m.energy_left == pytest.approx(0.6)
    row = m.to_csv_row()
    assert list(row)[:7] == list(mt.METRIC_FIELDS)
    assert row["Coll(event/step)"] == m.coll_per_step and row["Gini"] == m.gini


def test_centralized_has_no_payment_or_gini():
    m = mt.compute_episode_metrics(delivery_steps=[5], collision_events=0, uav_steps=0,
                                   energy_left=[], payments=None)
    assert m.payment == 0.0 and m.gini is None and m.utility == 1.0
    assert m.to_csv_row()["Gini"] == "–" and m.coll_per_step == 0.0 and m.energy_left == 1.0
    assert mt.EpisodeMetrics.attr_of("Coll(event/step)") == "coll_per_step"


def test_bad_counts_refused():
    with pytest.raises(ValueError):
        mt.compute_episode_metrics(delivery_steps=[], collision_events=0, uav_steps=1,
                                   energy_left=[], payments=None)
    with pytest.raises(ValueError):
        mt.compute_episode_metrics(delivery_steps=[1], collision_events=0, uav_steps=1,
                                   energy_left=[math.nan], payments=None)
