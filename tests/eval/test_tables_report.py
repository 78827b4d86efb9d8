"""Tables pair rows by the unit they share, and the report's reasons come from the runs.

The per-episode rows here are built by hand, so each difference and its causes are known."""
import csv
import random

import pytest

from uav_crowd_eval import report
from uav_crowd_eval.tables import Layout, RowSpec, build_tables, markdown, summary, write_csv

SHOWN = ("Success", "Utility", "ReachSteps")
N_TASKS, T_MAX = 3, 200


def episode(seed, k, method, lost=None):
    """One consistent per-episode row: `lost` {cause: tasks} of N_TASKS, value 5 per task."""
    lost = {c: 0 for c in ("lost_unassigned", "lost_dropout", "lost_failed_delivery", "lost_timeout",
                           "lost_collision", "lost_energy")} | (lost or {})
    delivered = N_TASKS - sum(lost.values())
    v, c_col, pay = 5.0 * delivered, 0.0, 3.0 if method == "proposed" else 0.0
    parts = {"reach_route": 6.0 * delivered / N_TASKS, "reach_stall": 0.0, "reach_unheld": 0.0,
             "reach_tail": float(T_MAX) * (N_TASKS - delivered) / N_TASKS}
    return {"method": method, "unreliable_ratio": 0.0, "p_drop": 0.0, "seed": seed, "episode": k,
            "Success": delivered / N_TASKS, "Utility": v - c_col - 0.1 * pay, "Payment": pay,
            "Gini": 0.1 if method == "proposed" else "–", "Coll(event/step)": 0.0,
            "ReachSteps": sum(parts.values()), "EnergyLeft": 0.9, "V_task": v, "C_col": c_col, "Rejections": 0,
            "n_tasks": N_TASKS, "delivered": delivered, "redispatched_delivered": 0, **lost,
            "first_delivered": delivered, "FirstAttempt": delivered / N_TASKS,
            "U_col": c_col, "U_pay": 0.1 * pay, **parts}


def runs(method, cause=None, every=2, seeds=(1, 2), episodes=10):
    """Episodes of `method`; every `every`-th one loses one task to `cause`."""
    return [episode(s, k, method, {cause: 1} if cause and k % every == 0 else None)
            for s in seeds for k in range(episodes)]


LAYOUT = Layout("Test table", SHOWN, (RowSpec("proposed", "nominal", "ref"),
                                      RowSpec("failing", "nominal", "fail", "proposed"),
                                      RowSpec("dropping", "nominal", "drop", "proposed")))


def tables_of(cells, layout=LAYOUT):
    return build_tables(cells, None, {"test": layout})["test"]


def cells(fail_every=2, drop_every=2):
    return {"ref": runs("proposed"), "fail": runs("centralized_ppo", "lost_failed_delivery", fail_every),
            "drop": runs("centralized_dqn", "lost_dropout", drop_every)}


def test_reasons_name_the_dominant_cause_with_its_numbers():
    rows = {r.key: r for r in tables_of(cells())}
    fail, drop = (report.difference_text(rows[k]) for k in ("failing", "dropping"))
    assert fail != drop
    # 10 of 20 episodes lose 1 of 3 tasks: Success -10/60
    assert fail.startswith("Success −0.167 [") and drop.startswith("Success −0.167 [")
    assert "of it, failed deliveries −0.167 (10 vs 0 tasks lost in 20 episodes)" in fail
    assert "of it, dropout −0.167 (10 vs 0 tasks lost in 20 episodes)" in drop
    assert "dropout" not in fail and "failed deliveries" not in drop
    # Utility's largest part is the task value lost, then the payment the baseline does not make
    assert "Utility −2.200 [" in fail
    assert "of it, V_task −2.500 (12.500 vs 15.000), λ_pay·P +0.300 (0.000 vs 0.300)" in fail
    assert "ReachSteps +32.3 [" in fail
    assert "of it, undelivered, counted to T_max +33.3 (33.3 vs 0.0), route flown −1.0" in fail
    # other numbers, other text: fewer failures
    fewer = report.difference_text({r.key: r for r in tables_of(cells(fail_every=5))}["failing"])
    assert "failed deliveries −0.067 (4 vs 0 tasks lost in 20 episodes)" in fewer and fewer != fail


def test_no_canned_explanation_is_left():
    assert not hasattr(report, "WHY")
    rows = tables_of(cells())
    text = report.differences(rows) + report.paper_beside("test", rows) + markdown("test", rows)
    for phrase in ("because", "mostly time out", "not comparable", "rarely tries", "hence", "differ little"):
        assert phrase not in text


def test_rows_are_matched_by_unit_not_by_order():
    base = {r.key: r.cmp for r in tables_of(cells())}
    shuffled = cells()
    random.Random(4).shuffle(shuffled["fail"])
    assert {r.key: r.cmp for r in tables_of(shuffled)} == base
    short = cells()
    short["fail"] = short["fail"][:-1]
    with pytest.raises(ValueError, match=r"row 'failing' and its reference 'proposed' do not fly the same units: "
                                         r"0 only in the row, 1 only in the reference \(e.g. \(2, 9\)\)"):
        tables_of(short)
    moved = cells()
    moved["fail"][0] = dict(moved["fail"][0], seed=7)
    with pytest.raises(ValueError, match="1 only in the row, 1 only in the reference"):
        tables_of(moved)
    no_unit = cells()
    del no_unit["drop"][3]["episode"]
    with pytest.raises(ValueError, match="row 'dropping'.*no unit field 'episode'"):
        tables_of(no_unit)


def test_table_names_its_test_unit_and_holm_family(tmp_path):
    rows = tables_of(cells())
    md = markdown("test", rows)
    assert ("paired sign-flip permutation test over (seed, episode) pairs, Holm across the 6 comparisons "
            "of this table") in md
    ps = sorted(r.cmp[m]["p"] for r in rows if r.ref for m in SHOWN)
    holm = sorted(r.cmp[m]["p_holm"] for r in rows if r.ref for m in SHOWN)
    assert holm[0] == pytest.approx(min(1.0, 6 * ps[0]))
    write_csv(tmp_path / "t.csv", "test", rows)
    with open(tmp_path / "t.csv") as fh:
        lines = {(x["row"], x["metric"]): x for x in csv.DictReader(fh)}
    x = lines[("failing", "Success")]
    assert (x["test"], x["unit"], x["ref"]) == ("paired sign-flip permutation test", "seed episode", "proposed")
    assert float(x["diff"]) == pytest.approx(-1 / 6) and x["p_paired"] != "" and x["p_holm"] != ""
    assert x["p_welch"] == x["p_perm"] == ""
    assert lines[("failing", "EnergyLeft")]["p_holm"] == ""   # not shown: outside the family
    assert lines[("failing", "Payment")]["diff"] == ""   # not applicable to a centralized row
    s = summary({"test": rows})
    assert s["tests"]["test"] == {"kind": "paired", "unit": "(seed, episode)", "correction": "holm",
                                  "test": "paired sign-flip permutation test", "comparisons": 6}
    assert s["test"]["failing"]["Success"]["n"] == 20


def test_campaign_unit_and_unpaired_layouts():
    camp = Layout("Campaigns", SHOWN, LAYOUT.rows, unit=("seed",))
    rows = {r.key: r for r in tables_of({k: runs(m, c, 2, seeds=(1, 2, 3, 4), episodes=5) for k, m, c in (
        ("ref", "proposed", None), ("fail", "centralized_ppo", "lost_failed_delivery"),
        ("drop", "centralized_dqn", "lost_dropout"))}, camp)}
    assert rows["failing"].cmp["Success"]["n"] == 4   # one value per campaign seed
    assert rows["failing"].cmp["Success"]["diff"] == pytest.approx(-3 / 15)   # 3 of 5 episodes lose 1 of 3
    assert "over (seed) pairs" in markdown("camp", list(rows.values()))
    free = Layout("Unpaired", SHOWN, LAYOUT.rows, paired=False)
    rows = tables_of(cells(), free)
    assert "unpaired permutation test (the rows share no random numbers)" in markdown("free", rows)
    c = rows[1].cmp["Success"]
    assert c["p_welch"] is not None and c["p_wilcoxon"] is None
    assert summary({"free": rows})["tests"]["free"]["kind"] == "unpaired"
