"""The Orchestrator facade: registry + task pool + dispatch + incentives + ledger + dropout.

Every public method that takes outside input validates all of it before changing any
state; a refused input raises `Rejected` (a ValueError with .reason and .field) after
being counted in `rejections[reason]` and logged in `rejection_log`. Callers (the node)
catch it and keep running.

Episode flow: register -> submit_task -> (report_status | heartbeat)* -> dispatch_round(now)
-> report_outcome ... check_deadlines(now) ... -> end_episode(now, uav_steps) -> new_episode(now).
Times are clock units (simulation steps); ReachSteps is measured from the episode start.
"""
from __future__ import annotations

import collections
import copy
import dataclasses
import functools
from dataclasses import dataclass, field
from typing import Optional, Union

import numpy as np

from .credentials import Credential, CredentialAuthority
from .dispatch import NO_TASK, DispatchParams, dispatch_decision, pair_distance
from .dropout import DropoutMonitor, DropoutParams
from .incentives import IncentiveParams, reliability_update
from .ledger import GENESIS, Ledger, campaign_genesis
from .messages import SignedEnvelope
from .metrics import EpisodeMetrics, compute_episode_metrics
from .registry import Availability, Registry, UavProfile
from .settlement import Settlement, settle
from .task_pool import ACTIVE_STATES, TaskPool, TaskState
from .trail import RegionTrail
from .validation import (BAD_TYPE, NOT_ASSIGNED, Rejected, check_bool, check_cell, check_id,
                         check_int, check_keys, check_real, check_time)

MODES = ("crowd", "centralized")
# Informational fields a signed report may carry besides the ones the orchestrator acts on
# (the ROS messages sign every field they carry, see edge_orchestrator.conversions).
STATUS_INFO_KEYS = ("episode", "tick", "state")
OUTCOME_INFO_KEYS = ("dropout", "steps", "energy_used", "distance", "episode", "tick", "handback")


def _check_info(body: dict) -> None:
    check_int("episode", body.get("episode", 0), 0, 2**32 - 1)
    check_int("tick", body.get("tick", 0), 0, 2**32 - 1)
    check_int("state", body.get("state", 0), 0, 4)


@dataclass(frozen=True)
class OrchestratorConfig:
    grid_size: int = 16
    mode: str = "crowd"            # "crowd" (Algorithms 1+3) or "centralized" (baseline)
    t_max: int = 200
    dispatch: DispatchParams = field(default_factory=DispatchParams)
    incentives: IncentiveParams = field(default_factory=IncentiveParams)
    dropout: DropoutParams = field(default_factory=DropoutParams)
    ledger_path: Optional[str] = None   # None: no record L
    # a campaign's ledger starts from campaign_genesis(campaign_id); a restart resumes rep
    # from it (ledger.Ledger.reps), and another campaign's ledger is refused
    campaign_id: Optional[str] = None
    # a failed outcome re-queues the task within the dropout re-dispatch budget (Section 5.7)
    redispatch_failed: bool = False
    max_uavs: int = 1000
    max_tasks: int = 10000
    rejection_log_size: int = 1000

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")
        if not 1 <= self.grid_size <= 4096:
            raise ValueError(f"grid_size must be in [1, 4096], got {self.grid_size}")
        if self.t_max < 1:
            raise ValueError(f"t_max must be >= 1, got {self.t_max}")
        if self.campaign_id is not None and not (isinstance(self.campaign_id, str) and self.campaign_id):
            raise ValueError(f"campaign_id must be a non-empty string or None, got {self.campaign_id!r}")


@dataclass(frozen=True)
class Assignment:
    uav_id: str
    task_id: str
    time: float
    reassignment: bool   # the task's one re-dispatch after a dropout


@dataclass(frozen=True)
class EpisodeReport:
    metrics: EpisodeMetrics
    payments: dict         # uav_id -> total R_i this episode ({} for centralized)
    rejections: dict       # reason -> count this episode
    settlements: list


def _counted(method):
    """Count and log a Rejected before re-raising it."""
    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        try:
            return method(self, *args, **kwargs)
        except Rejected as rej:
            self.rejections[rej.reason] += 1
            self._episode_rejections[rej.reason] += 1
            self.rejection_log.append((method.__name__, rej.reason, rej.field, rej.message))
            raise
    return wrapper


class Orchestrator:
    def __init__(self, config: OrchestratorConfig, secret: Union[bytes, CredentialAuthority],
                 seed: Union[int, np.random.Generator] = 0, oracle: Optional[dict] = None):
        """oracle: uav_id -> true success probability, used by Eq. (11) instead of rep_i. Only
        the evaluation's oracle reference sets it (uav_crowd_eval); no node ever does."""
        self.config = config
        self.oracle = dict(oracle) if oracle else None
        # the region variant of Eq. (14) (trail.py); it persists across episodes, like rep
        self.trail = RegionTrail(config.dispatch) if config.dispatch.pheromone != "task" else None
        self._rejoin: set[str] = set()
        self.authority = secret if isinstance(secret, CredentialAuthority) else CredentialAuthority(secret)
        self.rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.registry = Registry(self.authority, config.max_uavs)
        self.monitor = DropoutMonitor(config.dropout.deadline)
        genesis = GENESIS if config.campaign_id is None else campaign_genesis(config.campaign_id)
        self.ledger = (Ledger(config.ledger_path, genesis) if config.ledger_path and config.mode == "crowd"
                       else None)
        # a campaign resumed from its ledger: the first registration of a UAV takes its last rep
        resumed = self.ledger.reps() if self.ledger is not None and config.campaign_id else {}
        self.resumed_rep = {u: rep for u, (rep, _) in resumed.items()}
        self._resumed_outcomes = {u: n for u, (_, n) in resumed.items()}
        if resumed and self.trail is not None:   # the trail again, settlement by settlement
            for e in self.ledger.entries():
                if e["goal"] is not None:
                    self.trail.update(e["goal"], e["uav"], e["delivered"])
        self.rejections: collections.Counter = collections.Counter()
        self.rejection_log: collections.deque = collections.deque(maxlen=config.rejection_log_size)
        self.energy = None   # operations mode's energy rule (use_energy)
        self.new_episode(0.0)

    def use_energy(self, rule) -> None:
        """Operations mode (issue 29): Eq. (13) counts the whole trip by `rule`
        (energy.EnergyRule: to the goal, then to the nearest recharge point) and keeps its
        reserve as b_min; None: the energy term as the paper writes it."""
        self.energy = rule
        if rule is not None:
            self.config = dataclasses.replace(
                self.config, dispatch=dataclasses.replace(self.config.dispatch, b_min=rule.reserve))

    # ---- episode -------------------------------------------------------------
    def new_episode(self, now: float) -> None:
        """Fresh task pool, payments and counters; registry, rep, the region trail and the
        ledger persist. Every registered UAV may register again once (it keeps its rep)."""
        self.pool = TaskPool(self.config.grid_size, self.config.dispatch.tau0, self.config.max_tasks)
        self.episode_start = float(now)
        self.payments: dict[str, float] = {}
        self.participants: set[str] = set()
        self.settlements: list[Settlement] = []
        self.collisions = 0
        self.handbacks = 0   # tasks handed back unfinished (report_outcome's handback)
        self.uav_steps_reported = 0
        self._assign_info: dict[str, tuple[str, float, float]] = {}  # task -> (uav, d_i, b_i at start)
        self._episode_rejections: collections.Counter = collections.Counter()
        self._rejoin = set(self.registry.uavs)
        for rec in self.registry.uavs.values():
            rec.task_id = None
            if rec.status.availability is Availability.BUSY:
                rec.status.availability = Availability.IDLE

    # ---- participants ----------------------------------------------------------
    def issue_credential(self, uav_id: str, now: float, nonce: Optional[str] = None) -> Credential:
        """Operator side: a token and message key for uav_id."""
        return self.authority.issue(uav_id, now, nonce)

    @_counted
    def register(self, uav_id: str, profile: UavProfile, token: str, now: float) -> None:
        self.registry.register(uav_id, profile, token, now, rejoin=uav_id in self._rejoin,
                               rep=self.resumed_rep.get(uav_id),
                               outcomes=self._resumed_outcomes.get(uav_id, 0))
        self._rejoin.discard(uav_id)
        self.monitor.watch(uav_id, float(now))

    @_counted
    def submit_task(self, task_id: str, goal, urgency: float, payload_req: float,
                    deadline_steps: int, value: float, now: float, zone_safe: bool = True,
                    region_radius: float = 0.0) -> None:
        self.pool.submit(task_id, goal, urgency, payload_req, deadline_steps, value, now, zone_safe,
                         region_radius)

    @_counted
    def report_status(self, env: SignedEnvelope, now: float) -> None:
        """A signed status: cell, normalized energy, payload, availability, current task."""
        now = check_time("now", now)
        rec, seq, body = self._authenticated(env, "status")
        check_keys("payload", body, ("kind", "uav_id", "cell", "energy", "payload", "available"),
                   ("task_id",) + STATUS_INFO_KEYS)
        cell = check_cell("cell", body["cell"], self.config.grid_size)
        energy = check_real("energy", body["energy"], 0.0, 1.0)
        carried = check_real("payload", body["payload"], 0.0, 1e4)
        available = check_bool("available", body["available"])
        _check_info(body)
        task_id = body.get("task_id")
        if task_id is not None and check_id("task_id", task_id) != rec.task_id:
            stale = self.pool.tasks.get(task_id)
            # a UAV back from a dropout may still name the task taken from it: heard, task ignored
            if stale is None or rec.uav_id not in stale.excluded:
                raise Rejected(NOT_ASSIGNED, "task_id", f"{task_id!r} is not assigned to {rec.uav_id}")
            task_id = None
        self._heard(rec, seq, now)
        st = rec.status
        st.cell, st.energy, st.payload = cell, energy, carried
        if rec.task_id is None:
            st.availability = Availability.IDLE if available else Availability.UNAVAILABLE
        elif task_id is not None and self.pool.tasks[task_id].state is TaskState.ASSIGNED:
            self.pool.transition(self.pool.tasks[task_id], TaskState.IN_PROGRESS, now,
                                 rec.uav_id, "status: under way")

    @_counted
    def heartbeat(self, env: SignedEnvelope, now: float) -> None:
        now = check_time("now", now)
        rec, seq, body = self._authenticated(env, "heartbeat")
        check_keys("payload", body, ("kind", "uav_id"))
        self._heard(rec, seq, now)

    @_counted
    def report_outcome(self, env: SignedEnvelope, now: float) -> Optional[Settlement]:
        """A signed outcome for the task this UAV holds: settle it (Eqs. (2)-(4), (14)). A
        handback (the UAV could not finish the trip and keep its reserve, issue 29) is no
        outcome of the task: it is open again for every other UAV, not settled, counted in
        `handbacks` (returns None)."""
        now = check_time("now", now)
        rec, seq, body = self._authenticated(env, "outcome")
        check_keys("payload", body, ("kind", "uav_id", "task_id", "success", "collision"),
                   OUTCOME_INFO_KEYS)
        task = self.pool.get(check_id("task_id", body["task_id"]))
        success = check_bool("success", body["success"])
        collision = check_bool("collision", body["collision"])
        dropout = check_bool("dropout", body.get("dropout", False))
        handback = check_bool("handback", body.get("handback", False))
        steps = check_int("steps", body.get("steps", 0), 0, 10**7)
        check_real("energy_used", body.get("energy_used", 0.0), 0.0, 1.0)
        check_real("distance", body.get("distance", 0.0), 0.0, 1e7)
        _check_info(body)
        if success and dropout:
            raise Rejected(BAD_TYPE, "dropout", "an outcome cannot be both a success and a dropout")
        if handback and (success or dropout or collision):
            raise Rejected(BAD_TYPE, "handback", "a task handed back is not delivered, dropped or crashed")
        if task.uav != rec.uav_id or task.state not in ACTIVE_STATES:
            raise Rejected(NOT_ASSIGNED, "task_id",
                           f"{task.task_id} is not held by {rec.uav_id} (state {task.state.value})")
        self._heard(rec, seq, now)
        self.collisions += int(collision)
        self.uav_steps_reported += steps
        if handback:
            return self._hand_back(rec, task, now)
        if dropout:   # the UAV gives the task up: same as a detected dropout, but it stays registered
            return self._release(rec, task, now)
        if success:
            self.pool.transition(task, TaskState.COMPLETED, now, rec.uav_id,
                                 "collision" if collision else "outcome")
        elif (self.config.redispatch_failed
              and task.reassign_count < self.config.dropout.max_reassignments):
            # the failing UAV is settled as a failure and excluded (REASSIGNED excludes it)
            self.pool.transition(task, TaskState.REASSIGNED, now, rec.uav_id, "failed delivery")
        else:
            self.pool.transition(task, TaskState.FAILED, now, rec.uav_id,
                                 "collision" if collision else "outcome")
        return self._settle(rec, task, now, success, collision, dropout=False)

    def expected_outcomes(self, ended) -> list[str]:
        """Of the UAV ids in `ended` (the world says their last step reached the target,
        crashed or emptied the battery), those that hold a task here and so owe an outcome."""
        return sorted(u for u in ended
                      if u in self.registry.uavs and self.registry.uavs[u].task_id is not None)

    def owes_handback(self, uav_id: str, cell, energy: float) -> bool:
        """The UAV holds a task that the energy rule says it cannot finish from `cell` with
        `energy` and keep its reserve: its agent hands it back this tick (the same rule,
        uav_agent.core.agent_core), so the tick waits for that outcome."""
        rec = self.registry.uavs.get(uav_id)
        if self.energy is None or rec is None or rec.task_id is None:
            return False
        return self.energy.must_turn_back(cell, self.pool.tasks[rec.task_id].goal, energy,
                                          rec.profile.energy_capacity)

    @_counted
    def check_deadlines(self, now: float) -> list[str]:
        """Drop every UAV whose heartbeat deadline passed; returns their ids."""
        now = check_time("now", now)
        dropped = self.monitor.check_deadlines(now)
        for uav_id in dropped:
            self._drop(self.registry.uavs[uav_id], now)
        return dropped

    # ---- dispatch ----------------------------------------------------------------
    @_counted
    def dispatch_round(self, now: float) -> list[Assignment]:
        """Expire overdue tasks, then one conflict-free round of Algorithm 3 (or the baseline)."""
        now = check_time("now", now)
        for task in self.pool.expire_overdue(now):
            if task.task_id in self._assign_info:
                self._settle(self.registry.uavs[task.uav], task, now, False, False, False)
        uavs = [r for _, r in sorted(self.registry.uavs.items())
                if r.status.availability is Availability.IDLE and r.task_id is None
                and r.status.cell is not None and not self.monitor.is_dropped(r.uav_id)]
        tasks = self.pool.open_tasks()
        if not uavs or not tasks:
            return []
        st = [r.status for r in uavs]
        allowed = None
        if any(t.excluded for t in tasks):
            allowed = np.array([[r.uav_id not in t.excluded for t in tasks] for r in uavs])
        rep = [s.rep for s in st] if self.oracle is None else [self.oracle[r.uav_id] for r in uavs]
        after = self.config.dispatch.gate_after
        judged = None if self.oracle is not None or after == 0 else np.array([r.outcomes >= after for r in uavs])
        tau = (np.array([t.pheromone for t in tasks]) if self.trail is None
               else self.trail.matrix([r.uav_id for r in uavs], [t.goal for t in tasks]))
        need = None if self.energy is None else self.energy.dispatch_need(
            [s.cell for s in st], [t.goal for t in tasks], [r.profile.energy_capacity for r in uavs])
        choice = dispatch_decision(
            np.array([s.cell for s in st]), np.array([s.energy for s in st]),
            np.array([r.profile.payload_capacity for r in uavs]),
            np.array([r.profile.energy_capacity for r in uavs]), np.array(rep, dtype=np.float64),
            np.array([t.goal for t in tasks]), np.array([t.payload_req for t in tasks]),
            np.array([t.urgency for t in tasks]), tau,
            np.array([t.zone_safe for t in tasks]), self.config.dispatch, self.rng,
            self.config.mode, allowed, judged, np.array([now - t.history[-1].time for t in tasks]),
            None if self.oracle is not None else np.array([r.outcomes for r in uavs]), need)
        out = []
        for i in np.flatnonzero(choice != NO_TASK):
            rec, task = uavs[i], tasks[choice[i]]
            again = task.state is TaskState.REASSIGNED
            self.pool.transition(task, TaskState.ASSIGNED, now, rec.uav_id,
                                 "re-dispatch after dropout" if again else "dispatch")
            d = pair_distance(rec.status.cell, task.goal, self.config.dispatch.action_set)
            self._assign_info[task.task_id] = (rec.uav_id, d, rec.status.energy)
            rec.task_id = task.task_id
            rec.status.availability = Availability.BUSY
            self.participants.add(rec.uav_id)
            out.append(Assignment(rec.uav_id, task.task_id, now, again))
        return out

    @_counted
    def end_episode(self, now: float, uav_steps: Optional[int] = None,
                    collision_events: Optional[int] = None) -> EpisodeReport:
        """Close the episode: undelivered tasks expire (held ones settle as not delivered);
        metrics from metrics.py. uav_steps and collision_events default to what the
        outcomes reported."""
        now = check_time("now", now)
        uav_steps = self.uav_steps_reported if uav_steps is None else uav_steps
        if isinstance(uav_steps, bool) or not isinstance(uav_steps, int) or uav_steps < 0:
            raise Rejected(BAD_TYPE, "uav_steps", "must be an int >= 0")
        for task in sorted(self.pool.tasks.values(), key=lambda t: t.task_id):
            if task.state in ACTIVE_STATES or task.state in (TaskState.QUEUED, TaskState.REASSIGNED):
                self.pool.transition(task, TaskState.EXPIRED, now, task.uav, "episode ended")
                if task.task_id in self._assign_info:
                    self._settle(self.registry.uavs[task.uav], task, now, False, False, False)
        tasks = self.pool.all()
        crowd = self.config.mode == "crowd"
        ip = self.config.incentives
        metrics = compute_episode_metrics(
            delivery_steps=[None if t.delivered_at is None else t.delivered_at - self.episode_start
                            for t in tasks] or [None],
            task_values=[t.value for t in tasks] or [0.0],
            collision_events=self.collisions if collision_events is None else int(collision_events),
            uav_steps=uav_steps,
            energy_left=[self.registry.uavs[u].status.energy for u in sorted(self.participants)],
            payments=[self.payments[u] for u in sorted(self.payments)] if crowd else None,
            t_max=self.config.t_max, lambda_col=ip.lambda_col, lambda_pay=ip.lambda_pay,
            eps=ip.eps, rejections=sum(self._episode_rejections.values()))
        return EpisodeReport(metrics, dict(sorted(self.payments.items())),
                             dict(self._episode_rejections), list(self.settlements))

    # ---- internals -------------------------------------------------------------------
    def _authenticated(self, env, kind):
        rec, seq, body = self.registry.authenticate(env)
        if body.get("kind") != kind:
            raise Rejected(BAD_TYPE, "payload.kind", f"expected {kind!r}, got {body.get('kind')!r}")
        return rec, seq, body

    def _heard(self, rec, seq, now):
        self.registry.commit_seq(rec, seq, now)
        if self.monitor.on_heartbeat(rec.uav_id, now):
            rec.status.availability = Availability.IDLE   # back; its old task stays reassigned

    def _drop(self, rec, now):
        rec.status.availability = Availability.DROPPED
        task = self.pool.tasks.get(rec.task_id) if rec.task_id else None
        if task is None:
            if self.config.dropout.penalize_idle_dropout and self.config.mode == "crowd":
                rec.status.rep = reliability_update(rec.status.rep, False, False, True,
                                                    self.config.incentives.eta)
            return
        self._release(rec, task, now)

    def _release(self, rec, task, now) -> Settlement:
        """A dropout on a held task: re-dispatch it once (else fail it) and settle Eq. (2)-(4)."""
        again = task.reassign_count < self.config.dropout.max_reassignments
        if again:
            self.pool.transition(task, TaskState.REASSIGNED, now, rec.uav_id, "dropout")
        else:
            task.excluded.add(rec.uav_id)
            self.pool.transition(task, TaskState.FAILED, now, rec.uav_id, "dropout; re-dispatch used")
        return self._settle(rec, task, now, False, False, True)

    def _hand_back(self, rec, task, now) -> None:
        """The task is open again (the re-dispatch budget untouched), never for this UAV."""
        self.pool.transition(task, TaskState.REASSIGNED, now, rec.uav_id, "handed back: energy",
                             counted=False)
        self._assign_info.pop(task.task_id, None)
        rec.task_id = None
        if rec.status.availability is Availability.BUSY:
            rec.status.availability = Availability.IDLE
        self.handbacks += 1

    def _settle(self, rec, task, now, success, collision, dropout) -> Settlement:
        _, d, b0 = self._assign_info.pop(task.task_id)
        s = settle(rec, task, now, d, max(b0 - rec.status.energy, 0.0), success, collision, dropout,
                   self.config.mode == "crowd", self.config.dispatch, self.config.incentives,
                   self.ledger)
        if self.trail is not None:
            self.trail.update(task.goal, rec.uav_id, success and not collision)
        if s.payment is not None:
            self.payments[rec.uav_id] = self.payments.get(rec.uav_id, 0.0) + s.payment
        rec.task_id = None
        rec.outcomes += 1
        if rec.status.availability is Availability.BUSY:
            rec.status.availability = Availability.IDLE
        self.settlements.append(s)
        return s

    def snapshot(self) -> dict:
        """A deep copy of the mutable state (tests compare it around a rejected input)."""
        return copy.deepcopy({
            "uavs": {u: (r.status, r.last_seq, r.task_id) for u, r in self.registry.uavs.items()},
            "tasks": {t: (x.state, x.uav, x.pheromone, x.reassign_count, sorted(x.excluded),
                          len(x.history)) for t, x in self.pool.tasks.items()},
            "payments": self.payments, "participants": sorted(self.participants),
            "settlements": len(self.settlements), "collisions": self.collisions,
            "handbacks": self.handbacks,
            "ledger": None if self.ledger is None else (self.ledger.count, self.ledger.last_hash),
            "heard": dict(self.monitor.last_heard), "dropped": sorted(self.monitor.dropped),
            "assign": dict(self._assign_info),
        })
