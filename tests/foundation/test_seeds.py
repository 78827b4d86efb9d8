"""The seed registry: disjoint roles, named seeds in their roles, and every entry point that
takes seeds refusing one of another role with one line (exit 2 in a CLI)."""
from __future__ import annotations

import json
import pathlib
import subprocess
import sys

import pytest

from uav_crowd_common import manifest, seeds
from uav_crowd_common.seeds import ROLES, require

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_roles_are_disjoint_and_contiguous():
    spans = sorted(ROLES.values(), key=lambda r: r.start)
    assert spans[0].start == 0 and all(a.stop == b.start for a, b in zip(spans, spans[1:]))
    assert seeds.MAX_TRAIN_SEED == 999_999


@pytest.mark.parametrize("name,role", [
    ("VALIDATION_SEED", "tuning"), ("NAV_TUNE_SEED", "tuning"), ("TRAINER_TUNE_SEED", "tuning"),
    ("NAV_SWEEP_SEED", "tuning"), ("CAMPAIGN_TUNE_SEEDS", "tuning"), ("PAPER_SEED", "evaluation"),
    ("EVAL_SEED", "evaluation"), ("CAMPAIGN_EVAL_SEEDS", "evaluation"), ("OPS_EVAL_SEEDS", "evaluation"),
    ("PLANNER_EVAL_SEED", "evaluation")])
def test_named_seeds_hold_their_role(name, role):
    value = getattr(seeds, name)
    assert {seeds.role_of(s) for s in (value if isinstance(value, tuple) else (value,))} == {role}


def test_the_paper_flies_evaluation_seeds_only():
    from uav_crowd_eval import cli
    for preset in (cli.QUICK, cli.FULL):
        require("evaluation", preset["seeds"], "paper")
    for table in (cli.CAMPAIGNS, cli.CAMPAIGN_TABLES, cli.OPERATIONS):
        for preset in table.values():
            require("evaluation", preset[0], "paper")


def test_require_names_the_seed_its_role_and_the_role_asked():
    assert require("evaluation", [1_000_100, 1_999_999], "x") == [1_000_100, 1_999_999]
    assert require(("tuning", "evaluation"), [1_000_005], "x") == [1_000_005]
    with pytest.raises(ValueError) as err:
        require("evaluation", [1_000_100, 200], "--seeds")
    assert str(err.value) == ("--seeds: seed 200 is a training seed; this run takes evaluation seeds "
                              "(1000100..1999999)")
    with pytest.raises(ValueError, match=r"seed 1000003 is a tuning seed; this run takes evaluation"):
        require("evaluation", [1_000_003], "--seed")
    with pytest.raises(ValueError, match=r"seed -1 is no role \(outside every range\)"):
        require("training", [-1], "--seed")
    with pytest.raises(ValueError, match="need at least one seed"):
        require("training", [], "--seed")


def _run(args, cwd) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=60)


def _refused(result, prog: str, *words) -> None:
    lines = [l for l in result.stderr.splitlines() if l.strip()]
    assert result.returncode == 2 and len(lines) == 1, (result.returncode, result.stderr[-2000:])
    assert lines[0].startswith(f"{prog}: error: ") and all(w in lines[0] for w in words), lines[0]


# Each command is also kept small, so that a broken check fails fast instead of running a benchmark.
CAMPAIGN_SMALL = ["--episodes", "2", "--n-uavs", "2", "--ops-duration", "10", "--ops-rates", "0.5", "--figure", ""]


@pytest.mark.parametrize("args,prog,words", [
    (["-m", "uav_agent.evaluate_cli", "--seed", "7", "--maps", "1"], "evaluate", ("seed 7 is a training seed",)),
    (["-m", "uav_agent.train_cli", "--seed", "1000500", "--steps", "8"], "train",
     ("seed 1000500 is an evaluation seed", "training seeds (0..999999)")),
    (["-m", "uav_crowd_eval.cli", "--quick", "--seeds", "1000101,5", "--episodes", "1", "--family-episodes", "0"],
     "paper", ("seed 5 is a training seed",)),
    ([ROOT / "benchmarks" / "campaign_quality.py", "--seeds", "200", *CAMPAIGN_SMALL], "campaign_quality",
     ("--seeds: seed 200 is a training seed", "evaluation seeds")),
    ([ROOT / "benchmarks" / "campaign_quality.py", "--ops-only", "--ops-seeds", "1000001", *CAMPAIGN_SMALL],
     "campaign_quality", ("--ops-seeds: seed 1000001 is a tuning seed",)),
    ([ROOT / "benchmarks" / "campaign_quality.py", "--sweep", "oracle", "--sweep-seeds", "1000200", *CAMPAIGN_SMALL],
     "campaign_quality", ("--sweep-seeds: seed 1000200 is an evaluation seed", "tuning seeds")),
    ([ROOT / "benchmarks" / "policy_quality.py", "--seed", "1000003", "--maps", "1", "--families", "random",
      "--modes", "local"], "policy_quality", ("--seed: seed 1000003 is a tuning seed",)),
    ([ROOT / "benchmarks" / "policy_quality.py", "--sweep", "--tune-seed", "1000500", "--maps", "1"], "policy_quality",
     ("--tune-seed: seed 1000500 is an evaluation seed",)),
    ([ROOT / "benchmarks" / "planner_quality.py", "--seed", "12345", "--n16", "1", "--n32", "1", "--skip-service"],
     "planner_quality", ("seed 12345 is a training seed",)),
    ([ROOT / "benchmarks" / "paper_speed.py", "--base", "no-such-commit", "--seeds", "0"], "paper_speed",
     ("seed 0 is a training seed",)),
])
def test_entry_points_refuse_a_seed_of_another_role(args, prog, words, tmp_path):
    _refused(_run(args, tmp_path), prog, *words)


def test_operations_cli_refuses_a_training_seed(capsys):
    from uav_crowd_eval.operations import main
    assert main(["--seeds", "901", "--duration", "50", "--rule", "nearest"]) == 2
    assert "--seeds: seed 901 is a training seed" in capsys.readouterr().err


def test_a_benchmark_out_file_records_its_seeds_by_role(tmp_path):
    out = tmp_path / "results" / "ops.txt"
    r = _run([ROOT / "benchmarks" / "campaign_quality.py", "--ops-only", "--no-progress", "--ops-seeds", "1000200",
              "--ops-duration", "40", "--ops-rates", "0.5", "--n-uavs", "3", "--out", out], tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    last = json.loads(out.read_text().splitlines()[-1])
    assert last["seeds"] == {"evaluation": [1000200]} and out.read_text() == r.stdout
    entry = manifest.check(out.parent)["ops.txt"]
    assert entry["seeds"] == last["seeds"] and entry["sha256"] == manifest.sha256(out)
    assert entry["command"].startswith("python benchmarks/campaign_quality.py --ops-only")


def test_a_benchmark_whose_last_json_line_names_no_seeds_is_not_recorded():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from results_out import last_seeds
    assert last_seeds('x\n{"seeds": {"tuning": [1000010]}}\n') == {"tuning": [1000010]}
    with pytest.raises(ValueError, match="records no 'seeds' by role"):
        last_seeds('{"seeds": {"tuning": [1]}}\n{"figure": 0.9}\n')
