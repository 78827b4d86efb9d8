"""The README's results table, generated from a `make paper` folder (summary.json and
ablation_families.csv), so it cannot say what the files do not:

  python -m uav_crowd_eval.readme_block docs/results/paper README.md   # rewrite the block
  python -m uav_crowd_eval.readme_block docs/results/paper             # print it

The block sits between BEGIN and END in the README; tests/eval/test_readme_block.py checks that
the committed README holds the block the committed results give. Every row is one question of
the paper's claims, answered by a paired difference (Holm-adjusted p of its table).
"""
from __future__ import annotations

import csv
import json
import pathlib
import sys

from .tables import fmt_diff, fmt_p

BEGIN, END = "<!-- results:begin -->", "<!-- results:end -->"


def _diff(summary: dict, table: str, row: str, metric: str, flip: bool) -> tuple:
    """(mean of ours, mean of the other, 'Δ [lo, hi]', Holm p) for `row` against its reference,
    as ours − the other: flip when ours is the reference (the stored difference is row − ref)."""
    d = summary["differences"][table][row][metric]
    ref = d["ref"]
    ours, other = (ref, row) if flip else (row, ref)
    sign = -1.0 if flip else 1.0
    lo, hi = sorted((sign * d["ci_low"], sign * d["ci_high"]))
    text = f"{fmt_diff(sign * d['diff'], metric)} [{fmt_diff(lo, metric)}, {fmt_diff(hi, metric)}]"
    mean = lambda key: summary[table][key][metric]["mean"]   # noqa: E731
    return mean(ours), mean(other), text, d["p_holm"]


def _family(rows: list, family: str, navigator: str, method: str) -> dict:
    return next(r for r in rows if (r["family"], r["navigator"], r["method"]) == (family, navigator, method))


def block(folder) -> str:
    """The README's results table from a make paper folder."""
    folder = pathlib.Path(folder)
    s = json.loads((folder / "summary.json").read_text())
    with open(folder / "ablation_families.csv") as fh:
        fam = list(csv.DictReader(fh))
    link = "docs/results/paper/RESULTS.md"
    lines = ["| question (held-out seeds, paired tests) | ours | against | ours − against [95% CI] | p (Holm) |",
             "|---|---|---|---|---|"]

    def add(question, ours_name, other_name, numbers, digits=3):
        ours, other, text, p = numbers
        lines.append(f"| {question} | {ours_name} {ours:.{digits}f} | {other_name} {other:.{digits}f} | "
                     f"{text} | {fmt_p(p)} |")

    add("Learning, nominal (Table 5): ReachSteps", "ppo8_local", "greedy_direction, same routes",
        _diff(s, "table5", "proposed_greedy", "ReachSteps", flip=True), digits=1)
    add("Learning, nominal (Table 5): Success", "ppo8_local", "greedy_direction, same routes",
        _diff(s, "table5", "proposed_greedy", "Success", flip=True))
    maze_full, maze_rl = (_family(fam, "maze", "ppo8_local", m) for m in ("full", "rl_only"))
    lines.append(f"| Planning, mazes (per-family ablation): Success | ppo8_local + GA_ACO route "
                 f"{float(maze_full['Success mean']):.3f} | no route {float(maze_rl['Success mean']):.3f} | "
                 f"{fmt_diff(float(maze_full['Success mean']) - float(maze_rl['Success mean']), 'Success')} | "
                 f"{fmt_p(float(maze_rl['p_vs_full']))} (unadjusted) |")
    lines.append(f"| Learning, mazes with the route: Success | ppo8_local {float(maze_full['Success mean']):.3f} | "
                 f"greedy_direction {float(_family(fam, 'maze', 'greedy_direction', 'full')['Success mean']):.3f} | "
                 f"{fmt_diff(float(maze_full['learned_minus_rule']), 'Success')} | "
                 f"{fmt_p(float(maze_full['p_learned_vs_rule']))} (unadjusted) |")
    add("Reliability, campaigns at r = 0.4 (Table 6 as campaigns): first-attempt success", "proposed",
        "centralized PPO", _diff(s, "table6_campaign", "centralized_ppo@r=0.4", "FirstAttempt", flip=True))
    add("Reliability, campaigns at r = 0.4: Success", "proposed", "centralized PPO",
        _diff(s, "table6_campaign", "centralized_ppo@r=0.4", "Success", flip=True))
    add("Incentives, campaigns at r = 0.4: Utility (Eq. 1, payments included)", "proposed", "centralized PPO",
        _diff(s, "table6_campaign", "centralized_ppo@r=0.4", "Utility", flip=True))
    add("Reference, nominal: the BFS oracle's ReachSteps (not a method)", "ppo8_oracle", "ppo8_local",
        _diff(s, "table5", "proposed_oracle_obs", "ReachSteps", flip=False), digits=1)
    lines += ["", f"Every row, its table, its test and what each difference is made of: [{link}]({link})."]
    return "\n".join(lines) + "\n"


def rewrite(readme, folder) -> bool:
    """Put the block into `readme` between BEGIN and END; True if it changed."""
    path = pathlib.Path(readme)
    text = path.read_text()
    if text.count(BEGIN) != 1 or text.count(END) != 1:
        raise ValueError(f"{path}: needs one {BEGIN} and one {END}")
    head, rest = text.split(BEGIN)
    _, tail = rest.split(END)
    new = f"{head}{BEGIN}\n{block(folder)}{END}{tail}"
    path.write_text(new)
    return new != text


def readme_block_of(readme) -> str:
    """What the README holds between BEGIN and END."""
    text = pathlib.Path(readme).read_text()
    return text.split(BEGIN)[1].split(END)[0].lstrip("\n")


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) not in (1, 2):
        print("usage: python -m uav_crowd_eval.readme_block RESULTS_FOLDER [README]", file=sys.stderr)
        return 2
    if len(argv) == 1:
        print(block(argv[0]), end="")
    else:
        print(f"{argv[1]}: {'rewritten' if rewrite(argv[1], argv[0]) else 'already up to date'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
