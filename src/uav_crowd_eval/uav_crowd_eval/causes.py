"""What each episode's figures are made of, from its EpisodeResult (events, trajectories, ticks).

Success: every task of the episode ends in exactly one of
    delivered            (of them `redispatched_delivered`: by a UAV sent after a failure)
    lost_unassigned      never assigned to any UAV
    lost_dropout         its last attempt ended in the holder's dropout
    lost_failed_delivery its last attempt ended in a failed delivery (the unreliable UAV's draw)
    lost_timeout         its last holder still held it at the episode's end, or its deadline passed
    lost_collision       its last holder crashed (collision_mode "terminal"; "bounce" never ends
                         a flight, so there it is 0)
    lost_energy          its last holder's battery emptied
so Success = 1 - sum(lost_*) / n_tasks, exactly (success_parts). first_delivered: the tasks
delivered by the first UAV sent to them (FirstAttempt = first_delivered / n_tasks: what rep
buys, since a re-dispatch hides a bad first choice from Success).
Utility (Eq. 1): V_task - U_col - U_pay with U_col = lambda_col C_col and U_pay = lambda_pay P.
ReachSteps: per task, its ticks up to its delivery (T_max if not delivered) are
    reach_route   held by a UAV that moved at that tick's step
    reach_stall   held by a UAV that did not move (waiting to take off, hovering, bouncing)
    reach_unheld  held by no UAV (queued, or waiting for a re-dispatch, or lost) before the end
    reach_tail    T_max - the episode's last tick, for each undelivered task
each averaged over the tasks, so ReachSteps = the sum of the four, exactly.
"""
from __future__ import annotations

import numpy as np

from uav_crowd_common.names import agent_name

OUTCOMES = {"delivered": "delivered", "delivery_failed": "lost_failed_delivery",
            "crashed": "lost_collision", "out_of_energy": "lost_energy"}
LOSSES = ("lost_unassigned", "lost_dropout", "lost_failed_delivery", "lost_timeout", "lost_collision",
          "lost_energy")
REACH_PARTS = ("reach_route", "reach_stall", "reach_unheld", "reach_tail")
CAUSE_FIELDS = ("n_tasks", "delivered", "redispatched_delivered", "first_delivered") + LOSSES + ("U_col", "U_pay") + REACH_PARTS
# how the text names each part
NAMES = {"lost_unassigned": "never assigned", "lost_dropout": "dropout",
         "lost_failed_delivery": "failed deliveries", "lost_timeout": "timeouts",
         "lost_collision": "collisions", "lost_energy": "battery empty",
         "V_task": "V_task", "U_col": "λ_col·C_col", "U_pay": "λ_pay·P",
         "reach_route": "route flown", "reach_stall": "stalled while held",
         "reach_unheld": "held by no UAV", "reach_tail": "undelivered, counted to T_max"}


def attempts(res) -> list:
    """Every (uav, task) flight in the episode: {uav, task, start, end, how}; how is an
    OUTCOMES key, "dropout" or "timeout" (withdrawn at its deadline, or held at the end)."""
    open_, out = {}, []
    t_end = int(res.t_end)
    for e in res.events:
        kind, uav, task = e["kind"], e["uav"], e["task"]
        if kind in ("assign", "redispatch"):
            open_[uav] = {"uav": uav, "task": task, "start": e["t"], "end": None, "how": None}
            out.append(open_[uav])
            continue
        a = open_.get(uav)
        if kind in OUTCOMES and a is not None and a["task"] == task:
            how = kind
        elif kind == "dropout_detected" and a is not None:
            how = "dropout"
        elif kind == "task_withdrawn" and a is not None and a["task"] == task:
            how = "timeout"
        elif kind == "end":
            for a in open_.values():
                a["end"], a["how"] = e["t"], "timeout"
            open_.clear()
            continue
        else:
            continue
        a["end"], a["how"] = e["t"], how
        del open_[uav]
    for a in open_.values():   # a result cut short: held until its last tick
        a["end"], a["how"] = t_end, "timeout"
    return out


def first_delivered(res) -> int:
    """Tasks delivered by the first UAV sent to them (a task never assigned is not)."""
    first, done = {}, set()
    for a in attempts(res):
        first.setdefault(a["task"], a)
    return sum(a["how"] == "delivered" for a in first.values())


def _moved_ticks(res, uav_index: int) -> set:
    """The step ticks at which UAV uav_index changed cell."""
    traj, ticks = res.trajectories[uav_index], res.ticks[uav_index]
    if len(traj) < 2:
        return set()
    moved = np.any(traj[1:] != traj[:-1], axis=1)
    return {int(t) for t, m in zip(ticks, moved) if m}


def episode_causes(res, t_max: int, lambda_col: float, lambda_pay: float) -> dict:
    """{CAUSE_FIELDS: value} of one EpisodeResult (definitions in the module docstring)."""
    tasks = list(res.tasks)
    if not tasks:
        raise ValueError("res.tasks: the episode records no submitted task")
    by_task: dict = {t: [] for t in tasks}
    for a in attempts(res):
        by_task.setdefault(a["task"], []).append(a)
    index = {agent_name(i): i for i in range(len(res.trajectories))}
    moved: dict = {}
    out = dict.fromkeys(CAUSE_FIELDS, 0)
    reach = dict.fromkeys(REACH_PARTS, 0.0)
    t_end = int(res.t_end)
    for task in tasks:
        flights = by_task[task]
        done = bool(flights) and flights[-1]["how"] == "delivered"
        if done:
            out["delivered"] += 1
            out["redispatched_delivered"] += len(flights) > 1
        else:
            how = flights[-1]["how"] if flights else "unassigned"
            out[OUTCOMES.get(how, f"lost_{how}")] += 1
        horizon = flights[-1]["end"] if done else min(t_end, t_max)
        held = route = 0
        for a in flights:
            u = a["uav"]
            if u not in moved:
                moved[u] = _moved_ticks(res, index[u])
            lo, hi = a["start"], min(a["end"], horizon)
            held += max(hi - lo, 0)
            route += sum(lo <= t < hi for t in moved[u])
        reach["reach_route"] += route
        reach["reach_stall"] += held - route
        reach["reach_unheld"] += horizon - held
        reach["reach_tail"] += 0 if done else t_max - horizon
    out["n_tasks"] = len(tasks)
    out["first_delivered"] = first_delivered(res)
    out.update({k: v / len(tasks) for k, v in reach.items()})
    out["U_col"] = lambda_col * float(res.metrics.c_col)
    out["U_pay"] = lambda_pay * float(res.metrics.payment)
    return out


# metric -> its parts: (column, sign, column to divide by or None); the metric is the sum of
# sign * row[column] / row[per] over its parts (Success: plus 1)
PARTS = {"Success": tuple((c, -1.0, "n_tasks") for c in LOSSES),
         "Utility": (("V_task", 1.0, None), ("U_col", -1.0, None), ("U_pay", -1.0, None)),
         "ReachSteps": tuple((p, 1.0, None) for p in REACH_PARTS)}
OFFSET = {"Success": 1.0, "Utility": 0.0, "ReachSteps": 0.0}
# counted in tasks (the text gives the counts as well as the share)
COUNTED = frozenset(LOSSES)


def part_value(row: dict, part: tuple) -> float:
    """One part's share of its metric in one episode row."""
    col, sign, per = part
    return sign * float(row[col]) / (float(row[per]) if per else 1.0)


def recompose(row: dict, metric: str) -> float:
    """The metric from its parts (equals row[metric] up to rounding: tested)."""
    return OFFSET[metric] + sum(part_value(row, p) for p in PARTS[metric])
