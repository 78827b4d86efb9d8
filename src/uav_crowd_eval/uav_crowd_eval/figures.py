"""Figures 8-12 as PNG (matplotlib Agg): utility decomposition, success/utility against the
stress levels with 95% bootstrap CI error bars, and trajectories (sim_world render)."""
from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .methods import MAIN_METHODS, METHODS  # noqa: E402

_COLORS = {"centralized_ppo": "tab:blue", "centralized_dqn": "tab:orange", "proposed": "tab:green"}


def _err(s: dict):
    if s["n"] == 0:
        return 0.0, np.zeros((2, 1))
    return s["mean"], np.array([[s["mean"] - s["ci_low"]], [s["ci_high"] - s["mean"]]])


def _save(fig, path) -> pathlib.Path:
    path = pathlib.Path(path)
    fig.savefig(path, dpi=110, bbox_inches="tight", metadata={"Software": None})
    plt.close(fig)
    return path


def fig8_utility_decomposition(rows: list, lambda_col: float, lambda_pay: float, path):
    """Figure 8: U = V_task - lambda_col C_col - lambda_pay P per method (means, CI on U)."""
    fig, ax = plt.subplots(figsize=(8, 4.2))
    x = np.arange(len(rows))
    w = 0.2
    parts = [("V_task", 1.0, "V_task", "tab:green"), ("C_col", -lambda_col, "-λ_col·C_col", "tab:red"),
             ("Payment", -lambda_pay, "-λ_pay·P", "tab:purple")]
    for k, (metric, sign, label, color) in enumerate(parts):
        vals = [sign * (r.stats[metric]["mean"] or 0.0) for r in rows]
        ax.bar(x + (k - 1.5) * w, vals, w, label=label, color=color)
    u = [_err(r.stats["Utility"]) for r in rows]
    ax.bar(x + 1.5 * w, [m for m, _ in u], w, yerr=np.hstack([e for _, e in u]), capsize=3,
           label="U (95% CI)", color="tab:gray")
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xticks(x, [r.label for r in rows], rotation=15)
    ax.set_ylabel("per-episode mean")
    ax.set_title("Figure 8: utility decomposition (nominal)")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    return _save(fig, path)


def fig9_nominal(rows: list, path):
    """Figure 9: success and utility per method at nominal (mean, 95% CI)."""
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8))
    for ax, metric in zip(axes, ("Success", "Utility")):
        for k, r in enumerate(rows):
            m, e = _err(r.stats[metric])
            ax.bar(k, m, yerr=e, capsize=4, color=_COLORS.get(r.method, "tab:gray"))
        ax.set_xticks(range(len(rows)), [r.label for r in rows], rotation=15, fontsize=8)
        ax.set_title(metric)
    fig.suptitle("Figure 9: nominal comparison (error bars: 95% bootstrap CI)")
    return _save(fig, path)


def fig_sweep(rows: list, param: str, levels, title: str, path):
    """Figures 10/11: success and utility against a stress level, one line per method."""
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8))
    by_key = {r.key: r for r in rows}
    for ax, metric in zip(axes, ("Success", "Utility")):
        for k, m in enumerate(MAIN_METHODS):
            pts = [_err(by_key[f"{m}@{param}={lv}"].stats[metric]) for lv in levels]
            xs = np.asarray(levels) + (k - 1) * 0.004
            ax.errorbar(xs, [p for p, _ in pts], yerr=np.hstack([e for _, e in pts]), marker="o", capsize=3,
                        label=METHODS[m].label, color=_COLORS[m])
        ax.set_xlabel(param)
        ax.set_xticks(levels)
        ax.set_title(metric)
    axes[0].legend(fontsize=8)
    fig.suptitle(title + " (error bars: 95% bootstrap CI)")
    return _save(fig, path)


def fig12_trajectories(results: list, path):
    """Figure 12: the same episode flown by each method (sim_world render.draw_episode)."""
    from sim_world.core.render import draw_episode

    fig, axes = plt.subplots(1, len(results), figsize=(5.5 * len(results), 5.5))
    for ax, (spec, res) in zip(np.atleast_1d(axes), results):
        draw_episode(spec, res.trajectories, title=f"{METHODS[res.method].label}: seed {res.seed}, episode "
                                        f"{res.episode_index}, Success {res.metrics.success:.2f}", ax=ax)
    return _save(fig, path)


def campaign_rep_figure(result, path, title: str = "") -> pathlib.Path:
    """rep_i over a campaign's episodes (solid) against each UAV's true success probability
    (dashed, same colour); unreliable UAVs in warm colours. result: a CampaignResult."""
    truth, rep = result.pool.success_probability, result.rep
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    warm, cool = plt.get_cmap("autumn"), plt.get_cmap("winter")
    n_bad = max(int(result.pool.unreliable.sum()), 1)
    n_good = max(len(truth) - n_bad, 1)
    bad = good = 0
    for i, p in enumerate(truth):
        if result.pool.unreliable[i]:
            color, bad = warm(bad / n_bad), bad + 1
        else:
            color, good = cool(good / n_good), good + 1
        ax.plot(np.arange(rep.shape[0]), rep[:, i], color=color, lw=1.4)
        ax.axhline(p, color=color, ls="--", lw=0.8)
    ax.set_xlabel("episodes played")
    ax.set_ylabel("rep_i (solid) / true success prob. (dashed)")
    ax.set_ylim(0.0, 1.05)
    ax.set_title(title or f"rep vs true reliability, {result.method}, seed {result.seed}")
    return _save(fig, path)


def campaign_rules_figure(rows, r_levels, path) -> pathlib.Path:
    """First-attempt success and payment Gini per campaign dispatch rule against r
    (rows: campaign_table.campaign_rows)."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for rule in dict.fromkeys(x["rule"] for x in rows):
        mine = {x["r"]: x for x in rows if x["rule"] == rule}
        for ax, key in zip(axes, ("first_attempt", "gini")):
            ax.plot(r_levels, [mine[r][key] for r in r_levels], marker="o", label=rule)
    for ax, label in zip(axes, ("first-attempt success", "payment Gini")):
        ax.set_xlabel("unreliable ratio r")
        ax.set_ylabel(label)
    axes[0].legend(fontsize=7)
    fig.suptitle("Figure 13: campaign dispatch rules (second halves)")
    return _save(fig, path)


def operations_figure(rows, path) -> pathlib.Path:
    """Operations mode per dispatch rule (rows: operations.operations_rows): deliveries and
    deadline misses against lambda, and the payment Gini over the run at the highest lambda."""
    fig, axes = plt.subplots(1, 3, figsize=(15, 3.8))
    top = max(x["rate"] for x in rows)
    for rule in dict.fromkeys(x["rule"] for x in rows):
        mine = sorted((x for x in rows if x["rule"] == rule), key=lambda x: x["rate"])
        rates = [x["rate"] for x in mine]
        axes[0].plot(rates, [x["delivered_per_1000_ticks"] for x in mine], marker="o", label=rule)
        axes[1].plot(rates, [x["deadline_miss_rate"] or 0.0 for x in mine], marker="o", label=rule)
        last = next(x for x in mine if x["rate"] == top)["gini_over_time"]
        axes[2].plot(np.arange(1, len(last) + 1) / len(last), last, marker=".", label=rule)
    for ax, (xl, yl) in zip(axes, (("lambda (tasks per tick)", "delivered per 1000 ticks"),
                                   ("lambda (tasks per tick)", "deadline-miss rate"),
                                   (f"share of the run (lambda {top:g})", "payment Gini so far"))):
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
    axes[0].legend(fontsize=7)
    fig.suptitle("Figure 14: operations mode, a Poisson task stream")
    return _save(fig, path)
