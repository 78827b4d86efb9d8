"""The batch evaluator writes every artefact, and its per-episode CSVs repeat exactly."""
import csv
import json

from edge_orchestrator.core.metrics import CSV_FIELDS
from uav_crowd_eval.causes import CAUSE_FIELDS
from uav_crowd_eval.campaign_table import CAMPAIGN_R
from uav_crowd_common import manifest
from uav_crowd_eval.cli import main
from uav_crowd_eval.methods import CAMPAIGN_RULES
from uav_crowd_eval.operations import OPS_RULES

from eval_helpers import DOUBLES

ARGS = ["--quick", "--seeds", "1000101", "--episodes", "2", "--family-episodes", "1", "--no-progress"]
TABLES = ("table5", "table6", "table7", "table8", "table6_campaign", "table7_campaign", "table8_campaign",
          "ablation")
STAT_KEYS = {"mean", "std", "ci_low", "ci_high", "n"}


def test_quick_cli_writes_every_artefact_and_repeats(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(ARGS + ["--out", str(a)], policies=DOUBLES) == 0
    summary = json.loads((a / "summary.json").read_text())
    assert set(summary) == set(TABLES) | {"tests", "differences", "seeds", "default_obs_mode", "p"}
    assert summary["default_obs_mode"] == "local"
    assert set(summary["p"]) == {f"{t}.proposed_vs_{b}" for t in ("table6_campaign", "table8_campaign")
                                 for b in ("centralized_ppo", "centralized_dqn")}
    assert "FirstAttempt" in summary["p"]["table6_campaign.proposed_vs_centralized_ppo"]
    assert summary["seeds"] == {"evaluation": [1000101, 1000300, 1000400]}   # tables, campaigns, operations
    entries = manifest.check(a)   # every file it wrote, recorded with its seeds and hash
    assert set(entries) == set(manifest.results_files(a)) >= {"summary.json", "RESULTS.md", "episodes/nominal.csv"}
    assert {e["seeds"]["evaluation"][0] for e in entries.values()} == {1000101}
    assert entries["RESULTS.md"]["command"].startswith("paper --quick --seeds 1000101")
    for t in TABLES:   # every table says how its rows were compared
        assert summary["tests"][t] == {"kind": "paired", "unit": "(seed, episode)", "correction": "holm",
                                       "test": "paired sign-flip permutation test",
                                       "comparisons": summary["tests"][t]["comparisons"]}
        assert summary["tests"][t]["comparisons"] > 0
    assert set(summary["differences"]["table5"]) == {"centralized_ppo", "centralized_dqn", "proposed_greedy",
                                                     "centralized_greedy", "proposed_oracle_obs"}
    diff5 = summary["differences"]["table5"]
    assert diff5["centralized_ppo"]["Success"]["ref"] == diff5["proposed_oracle_obs"]["Success"]["ref"] == "proposed"
    # the rule is tested against the learned policy flying the same dispatch and routes
    assert diff5["proposed_greedy"]["Success"]["ref"] == "proposed"
    assert diff5["centralized_greedy"]["Success"]["ref"] == "centralized_ppo"
    assert set(summary["table5"]) == {"centralized_ppo", "centralized_dqn", "proposed", "proposed_greedy",
                                      "centralized_greedy", "proposed_oracle_obs"}
    assert "proposed_greedy@r=0.4" in summary["table6_campaign"]
    assert "a reference, not a method" in (a / "table5.md").read_text()
    ablation = ("rl_only", "rl_ga", "rl_aco", "gating_off", "no_redispatch", "full")
    assert set(summary["ablation"]) == {*ablation, *(f"{m}@r=0.4" for m in ablation)}
    assert "proposed@r=0.4" in summary["table6"] and "proposed@p_drop=0.2" in summary["table7"]
    for rows in (summary[t] for t in TABLES):
        for metrics in rows.values():
            for s in metrics.values():
                assert set(s) == STAT_KEYS
    assert summary["table5"]["centralized_ppo"]["Gini"]["n"] == 0
    assert summary["table5"]["proposed"]["Gini"]["n"] == 2
    csvs = sorted(p.name for p in (a / "episodes").iterdir())
    assert csvs == ["campaigns.csv", "dropout_p0.1.csv", "dropout_p0.2.csv", "nominal.csv", "unreliable_r0.2.csv",
                    "unreliable_r0.4.csv"]
    with open(a / "episodes" / "nominal.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == ["method", "unreliable_ratio", "p_drop", "seed", "episode", *CSV_FIELDS,
                             "FirstAttempt", *CAUSE_FIELDS]
    for r in rows:   # every task delivered or lost to one cause
        assert int(r["delivered"]) + sum(int(r[c]) for c in CAUSE_FIELDS if c.startswith("lost_")) == int(r["n_tasks"])
    assert {r["method"] for r in rows} == {"centralized_ppo", "centralized_dqn", "proposed", "proposed_greedy",
                                           "centralized_greedy", "rl_only", "rl_ga", "rl_aco", "gating_off",
                                           "no_redispatch", "full", "proposed_oracle_obs"}
    assert {r["Gini"] for r in rows if r["method"].startswith("centralized")} == {"–"}
    for name in ("fig8_utility_decomposition", "fig9_nominal", "fig10_unreliable", "fig11_dropout",
                 "fig12_trajectories", "fig13_campaign", "fig14_operations"):
        assert (a / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for t in TABLES:
        assert (a / f"{t}.md").read_text().startswith("| Setting")
        md = (a / f"{t}.md").read_text()
        assert "paired sign-flip permutation test over (seed, episode) pairs, Holm across the" in md
        with open(a / f"{t}.csv") as fh:
            lines = list(csv.DictReader(fh))
        assert {"diff", "diff_ci_low", "diff_ci_high", "p_paired", "p_holm", "test", "unit"} <= set(lines[0])
        for x in lines:   # the reference rows carry no test; the compared ones name theirs
            assert (x["test"], x["unit"]) == (("", "") if x["ref"] == "" else
                                              ("paired sign-flip permutation test", "seed episode"))
            assert x["p_welch"] == x["p_perm"] == ""
        assert any(x["p_holm"] != "" for x in lines)
    with open(a / "campaign.csv") as fh:   # every campaign rule at r = 0, 0.2, 0.4
        camp = list(csv.DictReader(fh))
    assert {(x["rule"], float(x["r"])) for x in camp} == {(m, r) for m in CAMPAIGN_RULES for r in CAMPAIGN_R}
    assert all(0.0 <= float(x["first_attempt"]) <= float(x["success"]) <= 1.0 for x in camp)
    assert "| aco_rep_pheromone | 0.4 |" in (a / "campaign.md").read_text()
    with open(a / "operations.csv") as fh:   # every operations rule on the same stream
        ops = list(csv.DictReader(fh))
    assert [x["rule"] for x in ops] == list(OPS_RULES) and {x["arrived"] for x in ops} != {"0"}
    assert len({x["arrived"] for x in ops}) == 1 and all(int(x["delivered"]) > 0 for x in ops)
    assert "| aco_rep_pheromone | 0.5 |" in (a / "operations.md").read_text()
    doc = (a / "RESULTS.md").read_text()
    with open(a / "ablation_families.csv") as fh:
        fam = list(csv.DictReader(fh))
    assert len(fam) == 5 * 3 * 2 and {r["navigator"] for r in fam} == {"ppo8_local", "greedy_direction", "ppo8_oracle"}
    assert all((r["p_learned_vs_rule"] != "") == (r["navigator"] == "ppo8_local") for r in fam)
    assert {r["family"] for r in fam} == {"uniform", "maze", "rooms", "serpentine", "u_trap"}
    assert all((r["p_vs_full"] == "") == (r["method"] == "full") for r in fam)
    assert "## Ablation per map family" in doc and "seeds 1000101 (held out" in doc
    assert "Paper:" in doc and "λ_pay = 0.1" in doc and "Success with several tasks" in doc
    assert "because" not in doc and "differ little" not in doc   # no canned reasons or notes
    assert doc.count("paired sign-flip permutation test over (seed, episode) pairs, Holm across the") == len(TABLES)
    assert "docs/paper_differences.md" in doc and "What each difference is made of" in doc
    assert main(ARGS + ["--out", str(b), "--campaign", "4"], policies=DOUBLES) == 0
    for name in csvs:   # the same episodes again; the campaigns are longer with --campaign 4
        if name != "campaigns.csv":
            assert (a / "episodes" / name).read_bytes() == (b / "episodes" / name).read_bytes()
    with open(b / "episodes" / "campaigns.csv") as fh:
        assert {r["campaign_episode"] for r in csv.DictReader(fh)} == {"2", "3"}   # the second half of 4
    assert "(1 x 2 episodes" in (a / "campaign.md").read_text()   # --campaign K: the campaigns' length
    assert "(1 x 4 episodes" in (b / "campaign.md").read_text()


def test_training_seeds_are_refused(capsys):
    import pytest
    with pytest.raises(SystemExit):
        main(["--quick", "--seeds", "0,1000101"])
    assert "--seeds: seed 0 is a training seed; this run takes evaluation seeds" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["--quick", "--campaign", "1"])
    assert "--campaign: a campaign needs K >= 2" in capsys.readouterr().err
