"""The orchestrator's side of one lockstep episode (docs/lockstep.md, per tick step 3). No rclpy.

Messages of a tick are buffered per UAV and applied in the canonical order once the world's
tick and every expected message are in (or the caller's wait ran out), so arrival order never
changes a result: outcome phase (each UAV with an outcome, in index order: its messages up to
and including the outcome), then the remaining messages in index order, then either the end
of the episode or check_deadlines + dispatch_round. Time `now` is the tick number.
"""
from __future__ import annotations

import collections
import dataclasses
import functools
from dataclasses import dataclass, field
from typing import NamedTuple, Optional

from uav_crowd_common.json_fields import json_fields
from uav_crowd_common.names import agent_index
from uav_crowd_common.seeding import rng_for

from .dispatch import DispatchParams
from .incentives import IncentiveParams
from .ops_metrics import OpsMetrics, facade_ops_metrics
from .orchestrator import EpisodeReport, Orchestrator, OrchestratorConfig
from .task_pool import TERMINAL_STATES
from .validation import Rejected


@functools.lru_cache(maxsize=4096)
def uav_order(uav_id: str) -> tuple:
    """Index order: uav_<i> by i, anything else after them by name."""
    i = agent_index(uav_id)
    return (0, i, "") if i is not None else (1, 0, uav_id)


def lockstep_config(grid_size: int, t_max: int, action_set: int, mode: str, gating: bool,
                    redispatch_failed: bool, ledger_path: Optional[str] = None,
                    eta: Optional[float] = None, campaign_id: Optional[str] = None,
                    eta_n0: float = 0.0, **dispatch) -> OrchestratorConfig:
    """THE facade config of a lockstep episode: the facade's defaults, the world's grid, horizon
    and action set, and the method's choices (uav_crowd_eval MethodConfig and the node's
    parameters both come here). eta: Eq. (3)'s rate (None: the default), eta_n0: its averaging
    start (incentives.reliability_rate; 0: none, the paper's); dispatch: further
    DispatchParams fields (a campaign rule's rep_threshold, gamma, rule, pheromone, ...);
    campaign_id: names a campaign's ledger (OrchestratorConfig.campaign_id)."""
    incentives = IncentiveParams(d_max=2.0 * grid_size)
    if eta is not None:
        incentives = dataclasses.replace(incentives, eta=float(eta))
    incentives = dataclasses.replace(incentives, eta_n0=float(eta_n0))
    return OrchestratorConfig(
        grid_size=grid_size, mode=mode, t_max=t_max,
        dispatch=DispatchParams(gating=gating, action_set=action_set, **dispatch),
        incentives=incentives, redispatch_failed=redispatch_failed,
        ledger_path=ledger_path or None, campaign_id=campaign_id or None)


def dispatch_fields(text: str) -> dict:
    """The node's `dispatch` parameter: '' or a JSON object of DispatchParams fields (a campaign
    rule's, as uav_crowd_eval.methods sets them) -> the dict lockstep_config takes."""
    return json_fields("dispatch", text, DispatchParams, exclude=("gating", "action_set"))


def open_episode(config: OrchestratorConfig, authority, seed: int, episode: int) -> "LockstepEpisode":
    """Episode k's fresh facade, seeded rng_for(seed, k, "orchestrator") (docs/lockstep.md)."""
    orch = Orchestrator(config, authority, rng_for(seed, episode, "orchestrator"))
    return LockstepEpisode(orch, episode)


def open_campaign(config: OrchestratorConfig, authority, oracle: Optional[dict] = None) -> Orchestrator:
    """A campaign's one facade: it keeps registry, rep, the ledger and the pheromone trail
    across the K episodes (each opened with `next_episode`, which seeds its draws).
    oracle: see Orchestrator."""
    return Orchestrator(config, authority, rng_for(0, 0, "orchestrator"), oracle=oracle)


def next_episode(orch: Orchestrator, seed: int, episode: int) -> "LockstepEpisode":
    """Episode k of a campaign on its facade: new_episode (tasks and payments fresh, rep kept),
    dispatch draws reseeded rng_for(seed, k, "orchestrator") as a fresh facade's would be."""
    orch.new_episode(0.0)
    orch.rng = rng_for(seed, episode, "orchestrator")
    return LockstepEpisode(orch, episode)


class TickUav(NamedTuple):
    """What the orchestrator needs of one UAV's WorldTick entry."""

    uav_id: str
    in_contact: bool
    ended: bool   # the step that ended at this tick reached the target, crashed or emptied it
    cell: tuple = (0, 0)   # where the world has it, and its energy: a UAV whose task the energy
    energy: float = 1.0    # rule says it cannot finish owes a handback (Orchestrator.owes_handback)


def tick_uav(uav_id: str, view) -> TickUav:
    """A UAV's entry of WorldTick (the message's or the world core's UavView; same fields)."""
    c = view.cell
    cell = (int(c.x), int(c.y)) if hasattr(c, "x") else (int(c[0]), int(c[1]))
    return TickUav(uav_id, bool(view.in_contact), bool(view.reached or view.crashed or view.out_of_energy),
                   cell, float(view.energy))


@dataclass
class TickResult:
    tick: int
    done: bool
    assignments: list = field(default_factory=list)      # core Assignments
    withdrawals: list = field(default_factory=list)      # (uav_id, task_id) taken back
    dropped: list = field(default_factory=list)          # uav ids check_deadlines dropped
    rejected: list = field(default_factory=list)         # (uav_id, kind, reason text)
    lost: dict = field(default_factory=dict)             # uav_id -> (statuses, outcomes) missing
    report: Optional[EpisodeReport] = None
    ops: Optional[OpsMetrics] = None                     # operations mode, at the end


class LockstepEpisode:
    """Buffers one episode's messages by tick and applies them in the canonical order."""

    def __init__(self, orch: Orchestrator, episode: int):
        self.orch, self.episode = orch, int(episode)
        self.tick = 0            # the next tick to apply
        self.done = False
        self._world: dict[int, tuple] = {}
        self._in_contact: dict[int, int] = {}   # tick -> UAVs in contact in its world tick
        self._msgs: dict[int, dict] = collections.defaultdict(lambda: collections.defaultdict(list))
        self.stale = 0           # messages for a tick already applied (never applied late)
        self._operations = False

    @property
    def operations(self) -> bool:
        """Operations mode: tasks keep arriving, the run lasts to t_max, and the task pool lets
        finished tasks go (TaskPool.keep_finished), so its state does not grow with the run."""
        return self._operations

    @operations.setter
    def operations(self, on: bool) -> None:
        self._operations = bool(on)
        self.orch.pool.keep_finished = not on

    @property
    def t_max(self) -> int:
        return int(self.orch.config.t_max)

    def _stale(self, tick: int) -> bool:
        if self.done or int(tick) < self.tick:
            self.stale += 1
            return True
        return False

    def offer_tick(self, tick: int, uavs: list, uav_steps: int, collision_events: int) -> bool:
        """The world's tick; False (counted) when stale."""
        if self._stale(tick) or int(tick) in self._world:
            return False
        self._world[int(tick)] = (list(uavs), int(uav_steps), int(collision_events))
        self._in_contact[int(tick)] = sum(1 for u in uavs if u.in_contact)
        return True

    def offer(self, tick: int, uav_id: str, kind: str, seq: int, envelope) -> bool:
        """A signed status or outcome of a tick; False (counted) when stale."""
        if kind not in ("status", "outcome"):
            raise ValueError(f"kind must be status or outcome, got {kind!r}")
        if self._stale(tick):
            return False
        self._msgs[int(tick)][uav_id].append((int(seq), kind, envelope))
        return True

    def has_world_tick(self) -> bool:
        return self.tick in self._world

    def skip(self) -> None:
        """Drop the pending tick unapplied (the node's last resort when applying it failed)."""
        self._world.pop(self.tick, None)
        self._in_contact.pop(self.tick, None)
        self._msgs.pop(self.tick, None)
        self.tick += 1

    def missing(self) -> dict:
        """uav_id -> (statuses, outcomes) still owed for the pending tick ({} once all are in)."""
        if not self.has_world_tick():
            return {}
        uavs = self._world[self.tick][0]
        owe_outcome = set(self.orch.expected_outcomes([u.uav_id for u in uavs
                                                       if u.in_contact and u.ended]))
        owe_outcome.update(u.uav_id for u in uavs if u.in_contact and not u.ended
                           and self.orch.owes_handback(u.uav_id, u.cell, u.energy))
        got = self._msgs.get(self.tick, {})
        out = {}
        for u in uavs:
            # a UAV dropped for silence (a crash) is not waited for; it is heard again if it talks
            if not u.in_contact or self.orch.monitor.is_dropped(u.uav_id):
                continue
            kinds = [k for _, k, _ in got.get(u.uav_id, [])]
            n_out = int(u.uav_id in owe_outcome)
            lost = (max(1 + n_out - kinds.count("status"), 0), max(n_out - kinds.count("outcome"), 0))
            if any(lost):
                out[u.uav_id] = lost
        return out

    def ready(self) -> bool:
        if self.done or not self.has_world_tick():
            return False
        # Asked once per message: while fewer UAVs have sent than missing() can wait for (each
        # UAV in contact and not dropped owes a status), skip its O(N) walk, which made a tick
        # O(N^2) (a fifth of N = 100's).
        owing_at_least = self._in_contact[self.tick] - len(self.orch.monitor.dropped)
        return len(self._msgs.get(self.tick, ())) >= owing_at_least and not self.missing()

    def apply(self) -> TickResult:
        """Apply the pending tick with what has arrived (whatever is missing is reported lost)."""
        if self.done or not self.has_world_tick():
            raise ValueError(f"tick: no world tick {self.tick} to apply (done {self.done})")
        t, orch = self.tick, self.orch
        lost = self.missing()
        uavs, uav_steps, collisions = self._world.pop(t)
        self._in_contact.pop(t, None)
        per = {u: sorted(m, key=lambda x: x[0]) for u, m in self._msgs.pop(t, {}).items()}
        order = sorted(per, key=uav_order)
        res = TickResult(t, False, lost=lost)
        for u in order:   # outcome phase
            kinds = [k for _, k, _ in per[u]]
            if "outcome" in kinds:
                cut = kinds.index("outcome") + 1
                self._feed(u, per[u][:cut], t, res)
                per[u] = per[u][cut:]
        # the runner checks for the end after a step's outcomes, so never at tick 0
        all_done = not self.operations and t > 0 and all(
            x.state in TERMINAL_STATES for x in orch.pool.tasks.values())
        for u in order:
            self._feed(u, per[u], t, res)
        if all_done or t >= self.t_max:
            res.done, self.done = True, True
            res.report = orch.end_episode(float(t), uav_steps, collisions)
            res.ops = facade_ops_metrics(orch, t) if self.operations else None
            return res
        held = {u: r.task_id for u, r in orch.registry.uavs.items() if r.task_id is not None}
        res.dropped = orch.check_deadlines(float(t))
        res.assignments = orch.dispatch_round(float(t))
        res.withdrawals = [(u, held[u]) for u in sorted(held, key=uav_order)
                           if orch.registry.uavs[u].task_id != held[u]]
        self.tick = t + 1
        return res

    def _feed(self, uav_id, msgs, t, res) -> None:
        for _, kind, env in msgs:
            call = self.orch.report_status if kind == "status" else self.orch.report_outcome
            try:
                call(env, float(t))
            except Rejected as rej:   # counted by the facade
                res.rejected.append((uav_id, kind, str(rej)))
