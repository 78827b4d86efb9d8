"""ROS messages <-> orchestrator core, and THE signing definition of UavStatus / TaskOutcome.

Signing (both sides import this module, so there is one definition):
    payload   = status_payload(msg) / outcome_payload(msg): canonical JSON (sorted keys, no
                spaces) of every field the orchestrator reads or logs: uav_id, episode, tick,
                cell, energy, payload (kg), available (state == STATE_IDLE), state, task_id
                (omitted when empty) for a status; uav_id, episode, tick, task_id, success,
                collision, dropout, steps, energy_used, distance (and handback when set) for an
                outcome.
                Not signed: stamp (transport time), a status's rep (an echo of the
                orchestrator's own value), seq and signature themselves.
    signature = edge_orchestrator.core.credentials.sign_message(key, uav_id, seq, payload)
The bodies themselves are defined once, in edge_orchestrator.core.messages (status_body,
outcome_body): the agent core signs them (the in-process runner hands the envelope over as it
is), `status_msg` / `outcome_msg` carry them over ROS and the receiver recomputes them from the
message fields. `sign_status(msg, participant)` / `sign_outcome(msg, participant)` sign a
message built by hand (tests, tools).
"""
from __future__ import annotations

import math

import numpy as np
from uav_crowd_msgs.msg import (AssignmentArray, Cell, EpisodeMetrics as EpisodeMetricsMsg,
                                GridMap as GridMapMsg, PaymentArray, PaymentRecord, Task as TaskMsg, TaskArray,
                                TaskAssignment, TaskOutcome, UavStatus)

from edge_orchestrator.core import messages
from edge_orchestrator.core.energy import EnergyRule
from edge_orchestrator.core.messages import Participant, SignedEnvelope, encode_payload
from edge_orchestrator.core.metrics import EpisodeMetrics
from edge_orchestrator.core.registry import OwnerKind, UavProfile
from edge_orchestrator.core.task_pool import TaskState

OWNER_KINDS = {0: OwnerKind.INDIVIDUAL, 1: OwnerKind.ENTERPRISE, 2: OwnerKind.PUBLIC}
TASK_STATE_CODES = {
    TaskState.QUEUED: TaskMsg.TASK_QUEUED, TaskState.ASSIGNED: TaskMsg.TASK_ASSIGNED,
    TaskState.IN_PROGRESS: TaskMsg.TASK_IN_PROGRESS, TaskState.COMPLETED: TaskMsg.TASK_COMPLETED,
    TaskState.FAILED: TaskMsg.TASK_FAILED, TaskState.REASSIGNED: TaskMsg.TASK_REASSIGNED,
    TaskState.EXPIRED: TaskMsg.TASK_EXPIRED,
}


# ---- signed reports ------------------------------------------------------------------
def status_body(msg: UavStatus) -> dict:
    body = messages.status_body(uav_id=msg.uav_id, episode=msg.episode, tick=msg.tick,
                                cell=(msg.cell.x, msg.cell.y), energy=msg.energy,
                                payload=msg.payload_kg, available=int(msg.state) == UavStatus.STATE_IDLE,
                                task_id=msg.task_id)
    body["state"] = int(msg.state)   # as sent: any state code, not only the two an agent uses
    return body


def outcome_body(msg: TaskOutcome) -> dict:
    return messages.outcome_body(uav_id=msg.uav_id, episode=msg.episode, tick=msg.tick,
                                 task_id=msg.task_id, success=msg.success, collision=msg.collision,
                                 dropout=msg.dropout, steps=msg.steps, energy_used=msg.energy_used,
                                 distance=msg.distance, handback=msg.handback)


def status_msg(env: SignedEnvelope, body: dict, rep: float, stamp) -> UavStatus:
    """The UavStatus of a signed status body (messages.status_body); rep travels unsigned."""
    return UavStatus(stamp=stamp, uav_id=body["uav_id"], episode=body["episode"], tick=body["tick"],
                     cell=Cell(x=body["cell"][0], y=body["cell"][1]), energy=body["energy"],
                     payload_kg=body["payload"], state=body["state"], rep=float(rep),
                     task_id=body.get("task_id", ""), seq=env.seq, signature=env.signature)


def outcome_msg(env: SignedEnvelope, body: dict, stamp) -> TaskOutcome:
    """The TaskOutcome of a signed outcome body (messages.outcome_body)."""
    return TaskOutcome(stamp=stamp, seq=env.seq, signature=env.signature,
                       **{k: body[k] for k in ("uav_id", "episode", "tick", "task_id", "success",
                                               "collision", "dropout", "steps", "energy_used",
                                               "distance")}, handback=bool(body.get("handback", False)))


def status_payload(msg: UavStatus) -> bytes:
    """The canonical bytes a UavStatus is signed over."""
    return encode_payload(status_body(msg))


def outcome_payload(msg: TaskOutcome) -> bytes:
    """The canonical bytes a TaskOutcome is signed over."""
    return encode_payload(outcome_body(msg))


def _sign(msg, body: dict, participant: Participant):
    if msg.uav_id != participant.uav_id:
        raise ValueError(f"uav_id: message names {msg.uav_id[:64]!r}, "
                         f"credential is for {participant.uav_id!r}")
    env = participant.sign(body)
    msg.seq, msg.signature = env.seq, env.signature
    return msg


def sign_status(msg: UavStatus, participant: Participant) -> UavStatus:
    """Fill msg.seq (next of the participant's counter) and msg.signature, in place; returns msg."""
    return _sign(msg, status_body(msg), participant)


def sign_outcome(msg: TaskOutcome, participant: Participant) -> TaskOutcome:
    """Fill msg.seq and msg.signature of an outcome, in place; returns msg."""
    return _sign(msg, outcome_body(msg), participant)


def status_envelope(msg: UavStatus) -> SignedEnvelope:
    return SignedEnvelope(msg.uav_id, int(msg.seq), status_payload(msg), msg.signature)


def outcome_envelope(msg: TaskOutcome) -> SignedEnvelope:
    return SignedEnvelope(msg.uav_id, int(msg.seq), outcome_payload(msg), msg.signature)


# ---- registration and tasks ------------------------------------------------------------
def profile_from_msg(msg) -> tuple[str, UavProfile]:
    """(uav_id, UavProfile); an unknown owner_kind stays an int so the core refuses it."""
    kind = OWNER_KINDS.get(int(msg.owner_kind), int(msg.owner_kind))
    return msg.uav_id, UavProfile(kind, msg.payload_capacity_kg, msg.energy_capacity,
                                  msg.rep_prior)


def task_arguments(msg: TaskMsg, ticks_into_episode: float) -> dict:
    """Keyword arguments of Orchestrator.submit_task. deadline_tick is counted from the
    episode start; the core wants the steps left from now (<= 0 is refused there)."""
    return dict(task_id=msg.task_id, goal=(int(msg.goal.x), int(msg.goal.y)),
                urgency=float(msg.urgency), payload_req=float(msg.payload_required_kg),
                deadline_steps=int(msg.deadline_tick) - int(math.floor(ticks_into_episode)),
                value=float(msg.value), region_radius=float(msg.region_radius))


def task_to_msg(task) -> TaskMsg:
    return TaskMsg(task_id=task.task_id, goal=Cell(x=task.goal[0], y=task.goal[1]),
                   region_radius=float(task.region_radius), urgency=float(task.urgency),
                   payload_required_kg=float(task.payload_req),
                   deadline_tick=int(task.deadline_steps), value=float(task.value),
                   state=TASK_STATE_CODES[task.state], assigned_uav=task.uav or "")


def tasks_to_msg(tasks, episode: int, tick: int, stamp) -> TaskArray:
    return TaskArray(stamp=stamp, episode=episode, tick=tick,
                     tasks=[task_to_msg(t) for t in sorted(tasks, key=lambda t: t.task_id)])


def assignments_to_msg(assignments, pool, episode: int, tick: int, stamp) -> AssignmentArray:
    out = []
    for a in assignments:
        task = pool.tasks[a.task_id]
        out.append(TaskAssignment(stamp=stamp, episode=episode, tick=tick, uav_id=a.uav_id,
                                  task_id=a.task_id, goal=Cell(x=task.goal[0], y=task.goal[1]),
                                  region_radius=float(task.region_radius),
                                  urgency=float(task.urgency), reassignment=a.reassignment))
    return AssignmentArray(stamp=stamp, episode=episode, tick=tick, assignments=out)


# ---- episode results -------------------------------------------------------------------------
def _f(x) -> float:
    return math.nan if x is None else float(x)


def payments_to_msg(report, episode: int, stamp) -> PaymentArray:
    """One record per settled allocation (crowd mode); empty for the centralized baseline."""
    records = [PaymentRecord(uav_id=s.uav_id, task_id=s.task_id, contribution=_f(s.contribution),
                             payment=float(s.payment), rep=float(s.rep))
               for s in report.settlements if s.payment is not None]
    m = report.metrics
    return PaymentArray(stamp=stamp, episode=episode, records=records,
                        total_payment=float(m.payment), gini=_f(m.gini))


def metrics_to_msg(report, episode: int, seed: int, method: str, stamp) -> EpisodeMetricsMsg:
    m = report.metrics
    return EpisodeMetricsMsg(stamp=stamp, episode=episode, seed=seed, method=method,
                             success=float(m.success), utility=float(m.utility),
                             payment=float(m.payment), gini=_f(m.gini),
                             coll_per_step=float(m.coll_per_step), reach_steps=float(m.reach_steps),
                             energy_left=float(m.energy_left), v_task=float(m.v_task),
                             c_col=float(m.c_col), rejected_inputs=int(m.rejections))


def metrics_from_msg(msg: EpisodeMetricsMsg) -> EpisodeMetrics:
    """The metrics module's EpisodeMetrics of a message (NaN Gini: not applicable)."""
    gini = None if math.isnan(msg.gini) else float(msg.gini)
    return EpisodeMetrics(success=msg.success, utility=msg.utility, payment=msg.payment, gini=gini,
                          coll_per_step=msg.coll_per_step, reach_steps=msg.reach_steps,
                          energy_left=msg.energy_left, v_task=msg.v_task, c_col=msg.c_col,
                          rejections=int(msg.rejected_inputs))


def energy_rule_from_map(msg: GridMapMsg):
    """The Eq. (13) energy rule a /world/map carries in operations mode (its blocked cells,
    recharge points and reserve; edge_orchestrator.core.energy), else None. ValueError names
    a field off the grid or out of range."""
    if not msg.recharge_points:
        return None
    g = int(msg.size)
    blocked = np.zeros((g, g), dtype=bool)
    hard = msg.restricted_mode == GridMapMsg.ZONE_HARD
    for name in ("obstacles", "restricted", "recharge_points"):
        for c in getattr(msg, name):
            if not (0 <= c.x < g and 0 <= c.y < g):
                raise ValueError(f"GridMap.{name}: cell ({c.x}, {c.y}) is off the {g}x{g} grid")
            if name == "obstacles" or (name == "restricted" and hard):
                blocked[c.x, c.y] = True
    try:
        return EnergyRule(blocked, [(c.x, c.y) for c in msg.recharge_points], float(msg.energy_reserve),
                          int(msg.action_set))
    except ValueError as err:
        raise ValueError(f"GridMap.energy_{err}") from None
